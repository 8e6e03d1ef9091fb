"""The robot: one SimPy process with its own clock.

Every robot runs the same cycle at its own times ``t_k``:

1. drain what it heard during the window that just ended;
2. apply the control law of its role (:mod:`eventswarm.swarm.policies`);
3. broadcast its values (beacon: ω and u of both states; forager: Δ and ṽ);
4. listen until the next cycle.

Its clock has a period ``τ_i = τ(1 + d_i)`` with a drift ``d_i`` drawn once
and, in ``async`` mode, a phase drawn uniformly in [0, τ) at release. Cycle
``k`` happens at ``t_0 + k τ_i + j_k`` with an optional jitter ``j_k`` that does
not accumulate. In ``sync`` mode every clock is the same grid ``k τ``, as in
the paper's lock-step simulator.

The hot path is one ``timeout`` per robot per cycle and one call of the
compiled event (:mod:`eventswarm.swarm.cycle`); receptions are pushed into the
robot's buffer by the medium, so the robot never waits on another event.
The robot's values live in the run's arrays (:mod:`eventswarm.core.state`); the
attributes below read and write them.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import TYPE_CHECKING

import simpy

from eventswarm.core import state as st

if TYPE_CHECKING:
    from eventswarm.swarm.env import SwarmEnv

__all__ = ["Robot"]


class Robot:
    """Process of one robot, and a view of its values in the run's arrays.

    Parameters
    ----------
    world : SwarmEnv
        The simulation the robot lives in.
    i : int
        Robot id (its index in every array of the run).

    Attributes
    ----------
    alive : bool
        Whether its process runs (False before its release and after a failure).
    """

    __slots__ = ("world", "i", "t0", "alive")

    def __init__(self, world: SwarmEnv, i: int) -> None:
        self.world = world
        self.i = i
        self.t0 = 0.0
        self.alive = False

    @property
    def state(self) -> int:
        """s_i, a code of :mod:`eventswarm.model.states`."""
        return int(self.world.medium.store.ri[self.i, st.STATE])

    @property
    def w(self) -> list[float]:
        """(ω^{F₁}, ω^{F₂}), the weights stored as a beacon (zero otherwise)."""
        return self.world.medium.store.rf[self.i, st.W1 : st.W1 + 2].tolist()

    @w.setter
    def w(self, value: list[float]) -> None:
        self.world.medium.store.rf[self.i, st.W1 : st.W1 + 2] = value

    @property
    def u(self) -> list[tuple[float, float]]:
        """(u^{F₁}, u^{F₂}), the guide vectors stored as a beacon."""
        v = self.world.medium.store.rf[self.i, st.U1X : st.U1X + 4].tolist()
        return [(v[0], v[1]), (v[2], v[3])]

    @u.setter
    def u(self, value: list[tuple[float, float]]) -> None:
        (ax, ay), (bx, by) = value
        self.world.medium.store.rf[self.i, st.U1X : st.U1X + 4] = (ax, ay, bx, by)

    @property
    def period(self) -> float:
        """τ_i, the period of the robot's clock [s]."""
        return float(self.world.medium.store.rf[self.i, st.PERIOD])

    @period.setter
    def period(self, value: float) -> None:
        self.world.medium.store.rf[self.i, st.PERIOD] = value

    @property
    def last_xy(self) -> tuple[float, float]:
        """Position at the robot's previous cycle (the start of its velocity signal)."""
        x, y = self.world.medium.store.rf[self.i, st.LAST_X : st.LAST_Y + 1].tolist()
        return x, y

    @last_xy.setter
    def last_xy(self, xy: tuple[float, float]) -> None:
        self.world.medium.store.rf[self.i, st.LAST_X : st.LAST_Y + 1] = xy

    @property
    def last_t(self) -> float:
        """Time :attr:`last_xy` is from [s]."""
        return float(self.world.medium.store.rf[self.i, st.LAST_T])

    @last_t.setter
    def last_t(self, t: float) -> None:
        self.world.medium.store.rf[self.i, st.LAST_T] = t

    def start(self, first: float) -> None:
        """Start the robot's process; its first cycle is at time ``first``."""
        self.alive = True
        self.t0 = first
        x, y = self.world.motion.pos[self.i]
        self.last_xy = (float(x), float(y))
        self.last_t = self.world.motion.t_pos
        self.world.process(self._run())

    def _run(self) -> Generator[simpy.Event, None, None]:
        world = self.world
        clock = world.scenario.clock
        jitter_rng = world.jitter_stream if clock.jitter > 0.0 else None
        csma = world.scenario.radio.csma
        period = self.period
        # Cycle times are computed from the start, never accumulated. On the
        # sync grid they are whole multiples k·τ, so that equal clocks stay
        # equal to the last bit.
        if clock.mode == "sync":
            origin, first = 0.0, round(self.t0 / period)
        else:
            origin, first = self.t0, 0

        def instant(k: int) -> float:
            t = origin + (first + k) * period
            if jitter_rng is not None:
                bound = 0.45 * period
                t += min(bound, max(-bound, clock.jitter * jitter_rng.normal()))
            return t

        medium = world.medium
        cycle = world.robot_cycle
        timeout = world.timeout
        medium.next_cycle[self.i] = self.t0
        yield timeout(self.t0 - world.now)
        k = 1
        nxt = instant(k)
        while self.alive:
            now = world.now
            packet = cycle(self, now, nxt)
            world.cycles += 1
            if packet is not None:
                if csma:
                    yield from world.send_csma(self, packet)
                    now = world.now
                    # A backoff longer than the period misses the cycles it
                    # overran: the clock goes on at its next instant, it does
                    # not catch up.
                    while nxt < now:
                        k += 1
                        nxt = instant(k)
                        medium.next_cycle[self.i] = nxt
                else:
                    medium.broadcast(self.i, now, packet[0], packet[1])
            yield timeout(nxt - now)
            k += 1
            # The instant without jitter, computed here: this loop runs once
            # per cycle of every robot.
            nxt = origin + (first + k) * period if jitter_rng is None else instant(k)
