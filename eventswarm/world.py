"""The simulation of one run: a SimPy environment that carries the whole swarm.

:class:`SwarmEnv` builds the arena, the motion process, the medium and one
:class:`~eventswarm.robot.Robot` per robot from a scenario and a seed,
releases the robots from the nest, and owns the few operations that touch
several subsystems at once (a forager becoming a beacon, a state switch).
Recording goes through :class:`~eventswarm.recorder.Recorder`.
"""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np
import simpy

from .arena import Arena
from .extensions import Extensions
from .faults import Faults
from .medium import Medium
from .motion import Motion
from .params import Scenario
from .placement import NestSpots
from .policies import LAWS, MUTABLE, READS, Packet
from .randomness import Streams
from .recorder import Recorder
from .robot import Robot
from .states import BEACON, F1

__all__ = ["PlacementError", "SwarmEnv"]


class PlacementError(ValueError):
    """The robots of a scenario do not fit where they must be placed."""


#: Attempts to find a free spot in the nest for one robot before the release
#: of the rest of its batch is put off to the next release time.
_PLACEMENT_TRIES = 64
#: Slack on the start of a forager's window: on the sync grid the previous
#: cycle is at exactly t − τ, up to rounding.
_WINDOW_EPS = 1e-9


class SwarmEnv(simpy.Environment):
    """A SimPy environment holding one run of the swarm.

    Parameters
    ----------
    scenario : Scenario
        What to simulate.
    seed : int
        Seed of every random stream of the run.

    Attributes
    ----------
    arena, motion, medium, recorder
        The subsystems.
    robots : list of Robot
        One per robot, indexed by id.
    spurious : int
        Foragers that became beacons although a beacon was within range δ
        when they decided, because they heard none in their last window.
    spurious_channel, spurious_motion, spurious_other : int
        The same, by cause (see :meth:`_count_spurious`); they add up to
        ``spurious``.
    """

    def __init__(self, scenario: Scenario, seed: int) -> None:
        super().__init__()
        self.scenario = scenario
        self.streams = Streams(seed)
        n = scenario.swarm.n
        self.arena = Arena.from_scenario(scenario)
        self.motion = Motion(self, scenario.motion, self.arena, n)
        self.medium = Medium(
            scenario.radio,
            self.motion,
            n,
            self.streams.generator("radio"),
            self.streams.generator("noise"),
            scenario.algorithm.sigma2,
            scenario.run.log_links,
        )
        self.policy_stream = self.streams.buffered("policy")
        self.jitter_stream = self.streams.buffered("jitter")
        self._csma_stream = self.streams.buffered("csma")
        self.cycle = LAWS[scenario.policy]
        #: The packet kind a robot reads in each state, under this policy.
        self._reads = READS[scenario.policy]
        self._mutable = MUTABLE[scenario.policy]
        self.robots = [Robot(self, i) for i in range(n)]
        self._draw_clocks()
        self.recorder = Recorder(self)
        self.spurious = 0
        self.spurious_channel = 0
        self.spurious_motion = 0
        self.spurious_other = 0
        self.cycles = 0
        self._nest = _disc(self.arena.nest_center, self.arena.nest_radius)
        self._target = _disc(self.arena.target_center, self.arena.target_radius)
        self.extensions = Extensions(self) if Extensions.wanted(scenario.extensions) else None
        self.process(self._release())
        self.faults = Faults(self) if scenario.faults else None

    # -- set-up -----------------------------------------------------------------

    def _draw_clocks(self) -> None:
        clock = self.scenario.clock
        rng = self.streams.generator("clock")
        n = len(self.robots)
        if clock.mode == "async":
            drift = rng.uniform(-clock.drift, clock.drift, n) if clock.drift > 0.0 else np.zeros(n)
            self._phase = rng.uniform(0.0, clock.tau, n)
        else:
            drift = np.zeros(n)
            self._phase = np.zeros(n)
        for robot, d in zip(self.robots, drift.tolist(), strict=True):
            robot.period = clock.tau * (1.0 + d)

    def _first_cycle(self, i: int, t: float) -> float:
        """Time of the first cycle of a robot released at ``t``.

        A released forager listens for at least one full period before its
        first cycle, so that its first decision (is a beacon in range?) rests
        on a complete window, as every later one does. A robot released as a
        beacon starts at once (plus its phase in ``async`` mode).
        """
        tau = self.scenario.clock.tau
        # A robot released as a beacon has nothing to decide: it starts
        # broadcasting at once, so that the first foragers hear the initial
        # beacon in their first window.
        wait = 0.0 if self.robots[i].state == BEACON else tau
        if self.scenario.clock.mode == "sync":
            # Sync clocks tick on the common grid k·τ.
            return math.ceil((t + wait) / tau - 1e-9) * tau
        return t + (self.robots[i].period if wait else 0.0) + float(self._phase[i])

    def _release(self) -> Generator[simpy.Event, None, None]:
        sc = self.scenario
        rng = self.streams.generator("placement")
        n = sc.swarm.n
        if sc.policy == "static":
            pts = self._scatter(rng, n)
            for i in range(n):
                self._activate(i, pts[i], float(rng.uniform(-math.pi, math.pi)), BEACON, speed=0.0)
            return
        pending = list(range(n))
        if sc.policy == "self-guided":
            # The first robot is the initial beacon, as close to the centre
            # of the nest as it fits (|𝓑(0)| = 1).
            self._activate(0, self.arena.nest_center.copy(), 0.0, BEACON, speed=0.0)
            pending = pending[1:]
        batch = sc.swarm.release_batch or n
        spots = NestSpots(self.arena, self.motion, rng, _PLACEMENT_TRIES)
        while pending:
            placed = 0
            for i in pending[:batch]:
                drawn = spots.draw(min(batch, len(pending)) - placed)
                if drawn is None:
                    break
                self._activate(i, drawn[0], drawn[1], F1, speed=sc.motion.v0)
                placed += 1
            pending = pending[placed:]
            if pending:
                yield self.timeout(sc.swarm.release_every)

    def _scatter(self, rng: np.random.Generator, n: int) -> np.ndarray:
        pts = np.empty((n, 2))
        for i in range(n):
            for _ in range(_PLACEMENT_TRIES * 16):
                xy = self.arena.sample_free(rng, 1, self.motion.radius)[0]
                if not self.motion.disc or np.all(
                    np.hypot(*(pts[:i] - xy).T) >= self.scenario.motion.diameter
                ):
                    break
            else:
                raise PlacementError(
                    f"no room for robot {i} of {n}: the arena is too crowded for swarm.n = {n} bodies"
                )
            pts[i] = xy
        return pts

    def _activate(self, i: int, xy: np.ndarray, heading: float, state: int, speed: float) -> None:
        robot = self.robots[i]
        self.motion.place(i, xy, heading, speed)
        self.switch(robot, state, self.now)
        robot.start(self._first_cycle(i, self.now))

    # -- what several subsystems share ------------------------------------------------

    def in_nest(self, x: float, y: float) -> bool:
        """Tell whether the point (x, y) is in the nest 𝒮."""
        return _in_disc(x, y, self._nest)

    def in_target(self, x: float, y: float) -> bool:
        """Tell whether the point (x, y) is in the target 𝒯."""
        return _in_disc(x, y, self._target)

    def switch(self, robot: Robot, new: int, t: float) -> None:
        """Change the state of ``robot`` to ``new`` and record it."""
        self.recorder.switch(t, robot.i, robot.state, new)
        # The recorder logs the new beacon in the beacon record.
        if new == BEACON and self.extensions is not None:
            self.extensions.became_beacon(robot.i, t)
        robot.state = new
        self.medium.wants[robot.i] = self._reads[new]
        self.medium.keep_all[robot.i] = new in self._mutable

    def move_target(self, center: tuple[float, float], radius: float) -> None:
        """Move the target 𝒯 to the disc of ``center`` and ``radius``: the robots test it from now on."""
        self._target = (float(center[0]), float(center[1]), float(radius) ** 2)

    def become_beacon(self, robot: Robot, t: float) -> None:
        """Turn a forager into a static beacon with ω = 0 and u = 0 (``eq:statetrans``, ``eq:dynbeac``)."""
        ids, _ = self.motion.neighbours(robot.i, self.scenario.radio.range)
        beacons = [j for j in ids.tolist() if self.robots[j].state == BEACON]
        if beacons:
            self._count_spurious(robot, beacons, t)
        self.motion.speed[robot.i] = 0.0
        robot.w = [0.0, 0.0]
        robot.u = [(0.0, 0.0), (0.0, 0.0)]
        self.switch(robot, BEACON, t)

    def _count_spurious(self, robot: Robot, beacons: list[int], t: float) -> None:
        """Count a spurious beacon under its cause.

        The window is the forager's last period (t − τ_i, t). ``channel``: it
        was within range of a beacon packet sent in the window, and lost it
        (lost, collided, capped, not listening, still on the air). ``motion``:
        a beacon in range now sent in the window while the forager was out
        of its range. ``other``: no beacon in range now sent in the window
        (e.g. it has only just become one).
        """
        self.spurious += 1
        medium = self.medium
        start = t - robot.period - _WINDOW_EPS
        if medium.beacon_near_before(robot.i, t) >= start:
            self.spurious_channel += 1
        elif any(medium.beacon_sent_before(j, t) >= start for j in beacons):
            self.spurious_motion += 1
        else:
            self.spurious_other += 1

    def send_csma(self, robot: Robot, packet: Packet) -> Generator[simpy.Event, None, None]:
        """Listen before talk: back off while the channel is busy, then send or drop.

        Up to ``radio.max_retries`` backoffs of U(0, ``radio.backoff``) seconds
        each; if the channel is still busy, ``radio.csma_fallback`` decides
        between sending anyway and dropping the packet (counted in
        ``radio.csma_dropped``).
        """
        assert packet is not None
        radio = self.scenario.radio
        medium = self.medium
        for _ in range(radio.max_retries):
            if not medium.channel_busy(robot.i, self.now):
                break
            medium.backoffs += 1
            yield self.timeout(radio.backoff * self._csma_stream.uniform())
        else:
            if medium.channel_busy(robot.i, self.now) and radio.csma_fallback == "drop":
                medium.csma_dropped += 1
                return
        if robot.alive:
            medium.broadcast(robot.i, self.now, packet[0], packet[1])

    # -- running ----------------------------------------------------------------------

    def states(self) -> np.ndarray:
        """Return the current state code of every robot."""
        return np.fromiter((r.state for r in self.robots), dtype=np.int8, count=len(self.robots))

    def finish(self) -> None:
        """Settle the radio's books and log the beacons' last moves at the end of the run."""
        self.medium.flush()
        if self.extensions is not None:
            self.extensions.finish(self.now)


def _disc(center: np.ndarray, radius: float) -> tuple[float, float, float]:
    return float(center[0]), float(center[1]), float(radius) ** 2


def _in_disc(x: float, y: float, disc: tuple[float, float, float]) -> bool:
    # The per-point twin of the arena's vectorised disc test, on plain floats
    # for the robot cycle (a numpy call per point would cost more than the test).
    dx, dy = x - disc[0], y - disc[1]
    return dx * dx + dy * dy <= disc[2]
