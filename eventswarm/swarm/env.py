"""The simulation of one run: a SimPy environment that carries the whole swarm.

:class:`SwarmEnv` builds the arena, the motion process, the medium and one
:class:`~eventswarm.swarm.robot.Robot` per robot from a scenario and a seed,
releases the robots from the nest, and owns the few operations that touch
several subsystems at once (a forager becoming a beacon, a state switch).
Recording goes through :class:`~eventswarm.swarm.recorder.Recorder`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator

import numpy as np
import simpy

from eventswarm.config.params import Scenario
from eventswarm.core import jit
from eventswarm.core import state as st
from eventswarm.core.streams import PoolStream, Streams
from eventswarm.model.states import BEACON, F1, INACTIVE
from eventswarm.radio.medium import KIND_BEACON, Medium
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion
from eventswarm.space.placement import NestSpots
from eventswarm.swarm.cycle import robot_event
from eventswarm.swarm.extensions import Extensions
from eventswarm.swarm.faults import Faults
from eventswarm.swarm.policies import COMPILED, LAWS, MUTABLE, READS, Packet
from eventswarm.swarm.recorder import Recorder
from eventswarm.swarm.robot import Robot

__all__ = ["PlacementError", "SwarmEnv"]


class PlacementError(ValueError):
    """The robots of a scenario do not fit where they must be placed."""


#: Attempts to find a free spot in the nest for one robot before the release
#: of the rest of its batch is put off to the next release time.
_PLACEMENT_TRIES = 64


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
        The same, by cause (see :func:`eventswarm.swarm.cycle._become_beacon`);
        they add up to ``spurious``.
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
        pools = self.medium.pools
        pools.attach(st.POOL_UNIFORM, self.streams.generator("policy").random)
        pools.attach(st.POOL_NORMAL, self.streams.generator("policy/normal").standard_normal)
        self.policy_stream = PoolStream(pools, st.POOL_UNIFORM, st.POOL_NORMAL)
        self.jitter_stream = self.streams.buffered("jitter")
        self._csma_stream = self.streams.buffered("csma")
        self.cycle = LAWS.get(scenario.policy)
        self._compiled = scenario.policy in COMPILED
        #: The packet kind a robot reads in each state, under this policy.
        self._reads = READS[scenario.policy]
        self._mutable = MUTABLE[scenario.policy]
        self.robots = [Robot(self, i) for i in range(n)]
        self._draw_clocks()
        self.recorder = Recorder(self)
        self.cycles = 0
        self._nest = _disc(self.arena.nest_center, self.arena.nest_radius)
        self._target = _disc(self.arena.target_center, self.arena.target_radius)
        self.extensions = Extensions(self) if Extensions.wanted(scenario.extensions) else None
        self._set_parameters()
        #: Run the cycle of a robot at time t (its next one at nxt): robot_cycle(robot, t, nxt).
        #: Returns the packet still to be sent from Python, or None: under the
        #: ``self-guided`` policy the compiled event (:mod:`eventswarm.swarm.cycle`)
        #: sends its packet itself unless it must go through CSMA, a loss model
        #: or fault decided in Python, or the beacon extensions.
        self.robot_cycle = self._cycle_function()
        self.process(self._release())
        self.faults = Faults(self) if scenario.faults else None

    # -- set-up -----------------------------------------------------------------

    def _set_parameters(self) -> None:
        """Write what the compiled event needs to know of the scenario into the run's arrays."""
        sc = self.scenario
        a = sc.algorithm
        s = self.medium.store
        pf, pi = s.pf, s.pi
        pf[st.RHO], pf[st.LAM], pf[st.REWARD], pf[st.EPSILON] = a.rho, a.lam, a.r, a.eps
        pf[st.V0], pf[st.W_MIN], pf[st.TURN_STD] = sc.motion.v0, a.w_min, a.turn_std
        pf[st.NEST : st.NEST + 3] = self._nest
        pf[st.TARGET : st.TARGET + 3] = self._target
        pf[st.LISTEN] = sc.clock.listen
        pi[st.MAX_SIGNALS] = a.max_signals
        pi[st.CAP_FIRST] = a.cap_policy == "first"
        pi[st.HEADING_SIGNAL] = a.velocity_signal == "heading"
        pi[st.BEACON_HOOK] = self.extensions is not None
        pi[st.SEND_IN_PYTHON] = sc.radio.csma or self.medium.sends_in_python()
        for state in (INACTIVE, BEACON, F1, F1 + 1):
            pi[st.READS + state + 1] = self._reads[state]
            pi[st.MUTABLE + state + 1] = state in self._mutable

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
        self.medium.store.rf[:, st.PERIOD] = clock.tau * (1.0 + drift)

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
        i = robot.i
        old = robot.state
        ri = self.medium.store.ri
        ri[i, st.STATE] = new
        ri[i, st.WANTS] = self._reads[new]
        ri[i, st.KEEP_ALL] = new in self._mutable
        self._log_switch(t, i, old, new)

    def _log_switch(self, t: float, i: int, old: int, new: int) -> None:
        self.recorder.switch(t, i, old, new)
        # The recorder logs the new beacon in the beacon record.
        if new == BEACON and self.extensions is not None:
            self.extensions.became_beacon(i, t)

    def move_target(self, center: tuple[float, float], radius: float) -> None:
        """Move the target 𝒯 to the disc of ``center`` and ``radius``: the robots test it from now on."""
        self._target = (float(center[0]), float(center[1]), float(radius) ** 2)
        self.medium.store.pf[st.TARGET : st.TARGET + 3] = self._target

    def _cycle_function(self) -> Callable[[Robot, float, float], Packet]:
        """Return :attr:`robot_cycle`, with what it uses bound once (it runs at every cycle of every robot)."""
        medium, motion = self.medium, self.motion
        if not self._compiled:
            law = self.cycle
            assert law is not None
            listen = self.scenario.clock.listen

            def python_cycle(robot: Robot, t: float, nxt: float) -> Packet:
                medium.next_cycle[robot.i] = nxt
                if listen < 1.0:
                    # Duty cycling: this cycle's window closes after listen·τ_i.
                    medium.set_listen_window(robot.i, t, listen * robot.period)
                return law(self, robot, t)

            return python_cycle
        after = self._after
        # One call per robot cycle: skip numba's dispatch (the store's type
        # is fixed).
        event = jit.direct(robot_event)

        def compiled_cycle(robot: Robot, t: float, nxt: float) -> Packet:
            if motion.version != medium.grid_version:
                medium.ready()
            code = event(medium.kernel_store, robot.i, t, nxt)
            if code == st.NOT_RUN:
                medium.ready()
                code = event(medium.kernel_store, robot.i, t, nxt)
            return after(robot, code, t) if code else None

        return compiled_cycle

    def _after(self, robot: Robot, code: int, t: float) -> Packet:
        """Do, in Python, what a compiled event left to do (its ``code``)."""
        i = robot.i
        s = self.medium.store
        old = (code >> st.OLD_STATE_SHIFT) - 1
        if code & st.BECAME_BEACON:
            self._log_switch(t, i, old, BEACON)
        elif code & st.SWITCHED:
            self._log_switch(t, i, old, robot.state)
        if code & st.BEACON_HOOK_DUE:
            assert self.extensions is not None
            if self.extensions.beacon_cycle(robot, t, bool(code & st.UPDATED)):
                return None
            return KIND_BEACON, tuple(s.rf[i, st.W1 : st.W1 + 6].tolist())
        if code & st.SEND_DUE:
            kind = int(s.out[0])
            return kind, tuple(s.out[1 : 1 + (6 if kind == KIND_BEACON else 4)].tolist())
        return None

    @property
    def spurious_channel(self) -> int:
        """Spurious beacons that lost, on the channel, a beacon packet of their window."""
        return int(self.medium.store.pi[st.SPURIOUS])

    @property
    def spurious_motion(self) -> int:
        """Spurious beacons that were out of range of the beacons in range now when those sent."""
        return int(self.medium.store.pi[st.SPURIOUS + 1])

    @property
    def spurious_other(self) -> int:
        """Spurious beacons with no beacon in range now that sent in their window."""
        return int(self.medium.store.pi[st.SPURIOUS + 2])

    @property
    def spurious(self) -> int:
        """Foragers that became beacons although a beacon was within range δ when they decided."""
        return self.spurious_channel + self.spurious_motion + self.spurious_other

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
        return self.medium.store.ri[:, st.STATE].astype(np.int8)

    def weights(self) -> np.ndarray:
        """Return (ω^{F₁}, ω^{F₂}) of every robot, shape (n, 2)."""
        return self.medium.store.rf[:, st.W1 : st.W1 + 2].copy()

    def guides(self) -> np.ndarray:
        """Return (u^{F₁}, u^{F₂}) of every robot, shape (n, 2, 2)."""
        return self.medium.store.rf[:, st.U1X : st.U1X + 4].reshape(-1, 2, 2).copy()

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
