"""The robot: one SimPy process with its own clock.

Every robot runs the same cycle at its own times ``t_k``:

1. drain what it heard during the window that just ended;
2. apply the control law of its role (:mod:`eventswarm.policies`);
3. broadcast its values (beacon: ω and u of both states; forager: Δ and ṽ);
4. listen until the next cycle.

Its clock has a period ``τ_i = τ(1 + d_i)`` with a drift ``d_i`` drawn once
and, in ``async`` mode, a phase drawn uniformly in [0, τ) at release. Cycle
``k`` happens at ``t_0 + k τ_i + j_k`` with an optional jitter ``j_k`` that does
not accumulate. In ``sync`` mode every clock is the same grid ``k τ``, as in
the paper's lock-step simulator.

The hot path is one ``timeout`` per robot per cycle; receptions are pushed into
the robot's buffer by the medium, so the robot never waits on another event.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import TYPE_CHECKING

import simpy

from .states import INACTIVE

if TYPE_CHECKING:
    from .world import SwarmEnv

__all__ = ["Robot"]


class Robot:
    """State and process of one robot.

    Parameters
    ----------
    world : SwarmEnv
        The simulation the robot lives in.
    i : int
        Robot id (its index in every array of the run).

    Attributes
    ----------
    state : int
        s_i, a code of :mod:`eventswarm.states`.
    w : list of float
        (ω^{F₁}, ω^{F₂}), the weights stored as a beacon (zero otherwise).
    u : list of (float, float)
        (u^{F₁}, u^{F₂}), the guide vectors stored as a beacon.
    period : float
        τ_i [s].
    """

    __slots__ = ("world", "i", "state", "w", "u", "period", "t0", "last_xy", "last_t", "alive")

    def __init__(self, world: SwarmEnv, i: int) -> None:
        self.world = world
        self.i = i
        self.state = INACTIVE
        self.w = [0.0, 0.0]
        self.u: list[tuple[float, float]] = [(0.0, 0.0), (0.0, 0.0)]
        self.period = world.scenario.clock.tau
        self.t0 = 0.0
        self.last_xy = (0.0, 0.0)
        self.last_t = 0.0
        self.alive = False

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
        cycle = world.cycle
        csma = world.scenario.radio.csma
        listen = clock.listen
        # Cycle times are computed from the start, never accumulated. On the
        # sync grid they are whole multiples k·τ, so that equal clocks stay
        # equal to the last bit.
        if clock.mode == "sync":
            origin, first = 0.0, round(self.t0 / self.period)
        else:
            origin, first = self.t0, 0

        def instant(k: int) -> float:
            t = origin + (first + k) * self.period
            if jitter_rng is not None:
                bound = 0.45 * self.period
                t += min(bound, max(-bound, clock.jitter * jitter_rng.normal()))
            return t

        medium = world.medium
        medium.next_cycle[self.i] = self.t0
        yield world.timeout(self.t0 - world.now)
        k = 1
        nxt = instant(k)
        while self.alive:
            now = world.now
            medium.next_cycle[self.i] = nxt
            if listen < 1.0:
                # Duty cycling: this cycle's window closes after listen·τ_i.
                medium.set_listen_window(self.i, now, listen * self.period)
            packet = cycle(world, self, now)
            world.cycles += 1
            if packet is not None and csma:
                yield from world.send_csma(self, packet)
            elif packet is not None:
                medium.broadcast(self.i, now, packet[0], packet[1])
            # A backoff longer than the period misses the cycles it overran:
            # the clock goes on at its next instant, it does not catch up.
            while nxt < world.now:
                k += 1
                nxt = instant(k)
                medium.next_cycle[self.i] = nxt
            yield world.timeout(nxt - world.now)
            k += 1
            nxt = instant(k)
