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

from collections.abc import Generator
from typing import TYPE_CHECKING

import numpy as np
import shapely
import simpy
from numpy.typing import NDArray
from shapely.geometry import Polygon

from eventswarm.config.params import FaultParams
from eventswarm.model.states import BEACON, INACTIVE

if TYPE_CHECKING:
    from eventswarm.swarm.env import SwarmEnv
    from eventswarm.swarm.robot import Robot

__all__ = ["Blackouts", "Faults", "kill"]


def kill(world: SwarmEnv, robot: Robot, t: float) -> None:
    """Stop ``robot`` for ever at time ``t``, recording it in the beacon record if it was a beacon."""
    i = robot.i
    robot.alive = False
    x, y = world.motion.pos[i].tolist()
    world.motion.remove(i)
    world.medium.retire(i)
    if robot.state == BEACON:
        world.recorder.beacon_event(t, i, "killed", x, y)
    world.switch(robot, INACTIVE, t)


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
    world : SwarmEnv
        The run; one process per ``[[faults]]`` table is started in it.

    Attributes
    ----------
    killed : list of int
        Robots stopped by each fault, in the scenario's order.
    """

    def __init__(self, world: SwarmEnv) -> None:
        self.world = world
        faults = world.scenario.faults
        self.killed = [0] * len(faults)
        blackouts = [f for f in faults if f.kind == "blackout"]
        if blackouts:
            world.medium.blackout = Blackouts(blackouts, world.motion.pos)
        for k, fault in enumerate(faults):
            rng = world.streams.generator(f"faults/{k}")
            if fault.kind == "kill-beacons":
                world.process(self._kill_beacons(k, fault, rng))
            elif fault.kind == "failures":
                world.process(self._failures(k, fault, rng))
            elif fault.kind == "move-target":
                world.process(self._move_target(fault))

    def _kill_beacons(
        self, k: int, fault: FaultParams, rng: np.random.Generator
    ) -> Generator[simpy.Event, None, None]:
        world = self.world
        yield world.timeout(fault.at - world.now)
        beacons = [r for r in world.robots if r.alive and r.state == BEACON]
        if fault.polygon:
            xy = world.motion.pos[[r.i for r in beacons]].reshape(-1, 2)
            inside = shapely.intersects_xy(Polygon(fault.polygon), xy[:, 0], xy[:, 1])
            victims = [r for r, hit in zip(beacons, inside.tolist(), strict=True) if hit]
        else:
            m = int(round(fault.share * len(beacons)))
            victims = [
                beacons[j] for j in sorted(rng.choice(len(beacons), m, replace=False).tolist())
            ]
        for robot in victims:
            kill(world, robot, world.now)
        self.killed[k] += len(victims)

    def _failures(
        self, k: int, fault: FaultParams, rng: np.random.Generator
    ) -> Generator[simpy.Event, None, None]:
        world = self.world
        robots = world.robots
        n = len(robots)
        yield world.timeout(fault.at - world.now)
        # Thinning: candidate failures at rate n·rate, each of a uniformly
        # drawn robot, which fails if it is working then. Each working robot
        # thus fails at exactly ``rate``, however many are working.
        end = min(fault.until, world.scenario.run.duration)
        while True:
            wait = float(rng.exponential(1.0 / (fault.rate * n)))
            j = int(rng.integers(n))
            if world.now + wait >= end:
                return
            yield world.timeout(wait)
            robot = robots[j]
            if robot.alive:
                kill(world, robot, world.now)
                self.killed[k] += 1

    def _move_target(self, fault: FaultParams) -> Generator[simpy.Event, None, None]:
        world = self.world
        yield world.timeout(fault.at - world.now)
        radius = fault.radius or world.arena.target_radius
        world.move_target((fault.center[0], fault.center[1]), radius)
