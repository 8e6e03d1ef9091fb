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
compiled cycle (:mod:`eventswarm.swarm.cycle`); receptions are pushed into the
robot's buffer by the medium, so the robot never waits on another event.
The robot's values live in the run's arrays (:mod:`eventswarm.core.state`);
the attributes of :class:`Robot` read and write them.
"""

from __future__ import annotations

from collections.abc import Callable, Generator

import numpy as np
import simpy
from numpy.typing import NDArray

from eventswarm.config.params import ClockParams, RadioParams
from eventswarm.core.state import RunState
from eventswarm.core.streams import BufferedStream
from eventswarm.radio.medium import Medium

__all__ = ["Cycle", "Robot", "run_clock"]

#: What a robot's cycle at time t, with its next cycle at nxt, leaves to
#: broadcast: (packet kind, payload), or None.
Cycle = Callable[["Robot", float, float], "tuple[int, tuple[float, ...]] | None"]


class Robot:
    """One robot: a view of its values in the run's arrays.

    Parameters
    ----------
    i : int
        Robot id (its index in every array of the run).
    state : RunState
        The run's arrays.

    Attributes
    ----------
    alive : bool
        Whether its process runs (False before its release and after a failure).
    t0 : float
        The time of its first cycle [s].
    """

    __slots__ = ("_s", "alive", "i", "t0")

    def __init__(self, i: int, state: RunState) -> None:
        self._s = state
        self.i = i
        self.t0 = 0.0
        self.alive = False

    @property
    def next_cycles(self) -> NDArray[np.float64]:
        """The time of every robot's next cycle (the state's array, which the clocks keep up to date)."""
        return self._s.next_cycle

    @property
    def state(self) -> int:
        """s_i, a code of :mod:`eventswarm.model.states`."""
        return int(self._s.role[self.i])

    @property
    def w(self) -> list[float]:
        """(ω^{F₁}, ω^{F₂}), the weights stored as a beacon (zero otherwise)."""
        return self._s.w[self.i].tolist()

    @w.setter
    def w(self, value: list[float]) -> None:
        self._s.w[self.i] = value

    @property
    def u(self) -> list[tuple[float, float]]:
        """(u^{F₁}, u^{F₂}), the guide vectors stored as a beacon."""
        (ax, ay), (bx, by) = self._s.u[self.i].tolist()
        return [(ax, ay), (bx, by)]

    @u.setter
    def u(self, value: list[tuple[float, float]]) -> None:
        (ax, ay), (bx, by) = value
        self._s.u[self.i] = ((ax, ay), (bx, by))

    @property
    def period(self) -> float:
        """τ_i, the period of the robot's clock [s]."""
        return float(self._s.period[self.i])

    @period.setter
    def period(self, value: float) -> None:
        self._s.period[self.i] = value

    @property
    def last_xy(self) -> tuple[float, float]:
        """Position at the robot's previous cycle (the start of its velocity signal)."""
        x, y = self._s.last_xy[self.i].tolist()
        return x, y

    @last_xy.setter
    def last_xy(self, xy: tuple[float, float]) -> None:
        self._s.last_xy[self.i] = xy

    @property
    def last_t(self) -> float:
        """Time :attr:`last_xy` is from [s]."""
        return float(self._s.last_t[self.i])

    @last_t.setter
    def last_t(self, t: float) -> None:
        self._s.last_t[self.i] = t

    def start(self, first: float, xy: tuple[float, float], t_pos: float) -> None:
        """Mark the robot released: its first cycle is at ``first``, from ``xy`` at ``t_pos``."""
        self.alive = True
        self.t0 = first
        self.last_xy = xy
        self.last_t = t_pos


def run_clock(
    env: simpy.Environment,
    robot: Robot,
    clock: ClockParams,
    cycle: Cycle,
    medium: Medium,
    jitter: BufferedStream | None,
    csma: BufferedStream | None,
    radio: RadioParams,
) -> Generator[simpy.Event, None, None]:
    """Run one robot as a SimPy process: its cycles at the instants of its clock, until it stops.

    Parameters
    ----------
    env : simpy.Environment
        The run's environment.
    robot : Robot
        The robot, released (:meth:`Robot.start`).
    clock : ClockParams
        ``clock.*`` of the scenario.
    cycle : callable
        ``cycle(robot, t, nxt)``: the robot's cycle at ``t`` with its next at
        ``nxt``; returns the packet still to send, or None.
    medium : Medium
        The channel its packets go on.
    jitter : BufferedStream or None
        The ``jitter`` stream when ``clock.jitter`` > 0.
    csma : BufferedStream or None
        The ``csma`` stream when ``radio.csma`` is on: packets then go
        through :meth:`Medium.send_csma <eventswarm.radio.medium.Medium.send_csma>`.
    radio : RadioParams
        ``radio.*`` of the scenario (the CSMA parameters).
    """
    i = robot.i
    period = robot.period
    # Cycle times are computed from the start, never accumulated. On the
    # sync grid they are whole multiples k·τ, so that equal clocks stay
    # equal to the last bit.
    if clock.mode == "sync":
        origin, first = 0.0, round(robot.t0 / period)
    else:
        origin, first = robot.t0, 0

    def instant(k: int) -> float:
        t = origin + (first + k) * period
        if jitter is not None:
            bound = 0.45 * period
            t += min(bound, max(-bound, clock.jitter * jitter.normal()))
        return t

    next_cycle = robot.next_cycles
    timeout = env.timeout
    next_cycle[i] = robot.t0
    yield timeout(robot.t0 - env.now)
    k = 1
    nxt = instant(k)
    while robot.alive:
        now = env.now
        packet = cycle(robot, now, nxt)
        if packet is not None:
            if csma is not None:
                yield from medium.send_csma(env, i, packet, csma, radio, lambda: robot.alive)
                now = env.now
                # A backoff longer than the period misses the cycles it
                # overran: the clock goes on at its next instant, it does
                # not catch up.
                while nxt < now:
                    k += 1
                    nxt = instant(k)
                    next_cycle[i] = nxt
            else:
                medium.broadcast(i, now, packet[0], packet[1])
        yield timeout(nxt - now)
        k += 1
        # The instant without jitter, computed here: this loop runs once
        # per cycle of every robot.
        nxt = origin + (first + k) * period if jitter is None else instant(k)
