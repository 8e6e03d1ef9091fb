"""Faults injected into a run: processes scheduled in its SimPy environment.

Each ``[[faults]]`` table of a scenario becomes one process that waits until
the fault's time ``at`` and then acts on the shared state of the run; before
``at`` it changes nothing (it draws from its own random stream
``faults/<i>``, so nothing else shifts either). Kinds:

``kill-beacons``
    At ``at``, a uniformly random subset of ``round(share · |𝓑|)`` beacons,
    or every beacon inside ``polygon``, stops for ever, silently.
``failures``
    From ``at`` to ``until``, each released, working robot fails at rate
    ``rate`` per second (a Poisson process per robot), whatever its role.
``blackout``
    From ``at`` to ``until``, no packet is delivered; with a ``polygon``, no
    packet whose sender or receiver is inside it. Such a reception counts as
    ``radio.lost``.
``move-target``
    At ``at``, the target 𝒯 moves to ``center`` (with a new ``radius`` if
    given): the robots' rules test the new disc from then on.

A stopped robot is what the rest of the code calls a robot that is no
longer alive: its process ends, its body leaves the arena (nobody is within
range of it, nobody collides with it) and what it was receiving is counted as
not received; its state becomes ``INACTIVE``.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence

import numpy as np
import shapely
import simpy
from numpy.typing import NDArray
from shapely.geometry import Polygon

from eventswarm.config.params import FaultParams
from eventswarm.core.state import RunState
from eventswarm.core.streams import Streams
from eventswarm.model.states import BEACON, INACTIVE
from eventswarm.space.motion import Motion

__all__ = ["Blackouts", "Faults"]


class Blackouts:
    """The blackout windows of a run, as the medium asks about them.

    Parameters
    ----------
    faults : sequence of FaultParams
        The ``blackout`` faults.
    pos : ndarray, shape (n, 2)
        The bodies' positions (the motion's array, read at each question).
    """

    def __init__(self, faults: list[FaultParams], pos: NDArray[np.float64]) -> None:
        self._windows = [(f.at, f.until, Polygon(f.polygon) if f.polygon else None) for f in faults]
        for _, _, region in self._windows:
            if region is not None:
                shapely.prepare(region)
        self._pos = pos

    def __call__(self, t0: float, sender: int, receivers: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Which receptions of a packet sent by ``sender`` at ``t0`` the blackouts stop."""
        out = np.zeros(receivers.size, dtype=bool)
        for start, end, region in self._windows:
            if not start <= t0 < end:
                continue
            if region is None:
                out[:] = True
                continue
            x, y = self._pos[sender]
            if shapely.intersects_xy(region, x, y):
                out[:] = True
                continue
            xy = self._pos[receivers]
            out |= shapely.intersects_xy(region, xy[:, 0], xy[:, 1])
        return out


class Faults:
    """The fault processes of one run.

    Parameters
    ----------
    env : simpy.Environment
        The run's environment; one process per fault is started in it.
    faults : sequence of FaultParams
        The ``[[faults]]`` tables of the scenario.
    duration : float
        T, the run's horizon [s].
    streams : Streams
        The run's random streams (each fault draws from ``faults/<i>``).
    state : RunState
        The run's arrays (which robots are beacons, which are working).
    motion : Motion
        The bodies (where the beacons are).
    target_radius : float
        The radius of 𝒯, kept by a ``move-target`` without a ``radius``.
    stop : callable
        ``stop(i, t)`` stops robot ``i`` for ever at time ``t``.
    move_target : callable
        ``move_target(center, radius)`` moves 𝒯.

    Attributes
    ----------
    killed : list of int
        Robots stopped by each fault, in the scenario's order.
    blackouts : Blackouts or None
        What the medium asks about blackouts (None without any).
    """

    def __init__(
        self,
        env: simpy.Environment,
        faults: Sequence[FaultParams],
        duration: float,
        streams: Streams,
        state: RunState,
        motion: Motion,
        target_radius: float,
        stop: Callable[[int, float], None],
        move_target: Callable[[tuple[float, float], float], None],
    ) -> None:
        self.env = env
        self.duration = duration
        self.state = state
        self.motion = motion
        self.target_radius = target_radius
        self.stop = stop
        self.move_target = move_target
        self.killed = [0] * len(faults)
        blackouts = [f for f in faults if f.kind == "blackout"]
        self.blackouts = Blackouts(blackouts, motion.pos) if blackouts else None
        for k, fault in enumerate(faults):
            rng = streams.generator(f"faults/{k}")
            if fault.kind == "kill-beacons":
                env.process(self._kill_beacons(k, fault, rng))
            elif fault.kind == "failures":
                env.process(self._failures(k, fault, rng))
            elif fault.kind == "move-target":
                env.process(self._move_target(fault))

    def _working(self) -> np.ndarray:
        """Robots released and not stopped."""
        return self.state.states() != INACTIVE

    def _kill_beacons(
        self, k: int, fault: FaultParams, rng: np.random.Generator
    ) -> Generator[simpy.Event, None, None]:
        env = self.env
        yield env.timeout(fault.at - env.now)
        beacons = np.flatnonzero(self.state.states() == BEACON).tolist()
        if fault.polygon:
            xy = self.motion.pos[beacons].reshape(-1, 2)
            inside = shapely.intersects_xy(Polygon(fault.polygon), xy[:, 0], xy[:, 1])
            victims = [i for i, hit in zip(beacons, inside.tolist(), strict=True) if hit]
        else:
            m = int(round(fault.share * len(beacons)))
            victims = [
                beacons[j] for j in sorted(rng.choice(len(beacons), m, replace=False).tolist())
            ]
        for i in victims:
            self.stop(i, env.now)
        self.killed[k] += len(victims)

    def _failures(
        self, k: int, fault: FaultParams, rng: np.random.Generator
    ) -> Generator[simpy.Event, None, None]:
        env = self.env
        n = self.state.role.shape[0]
        yield env.timeout(fault.at - env.now)
        # Thinning: candidate failures at rate n·rate, each of a uniformly
        # drawn robot, which fails if it is working then. Each working robot
        # thus fails at exactly ``rate``, however many are working.
        end = min(fault.until, self.duration)
        while True:
            wait = float(rng.exponential(1.0 / (fault.rate * n)))
            j = int(rng.integers(n))
            if env.now + wait >= end:
                return
            yield env.timeout(wait)
            if self._working()[j]:
                self.stop(j, env.now)
                self.killed[k] += 1

    def _move_target(self, fault: FaultParams) -> Generator[simpy.Event, None, None]:
        env = self.env
        yield env.timeout(fault.at - env.now)
        radius = fault.radius or self.target_radius
        self.move_target((fault.center[0], fault.center[1]), radius)
