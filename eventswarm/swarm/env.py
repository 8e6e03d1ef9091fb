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
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import PF, PI, POOL, Outcome, new_state, outcome_of, set_role
from eventswarm.core.streams import PoolStream, Streams
from eventswarm.core.view import StateView
from eventswarm.model.states import BEACON, F1, INACTIVE
from eventswarm.radio.medium import Medium
from eventswarm.radio.packets import KIND_BEACON, SCALARS, beacon_payload
from eventswarm.radio.rules import open_listen_window
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion
from eventswarm.space.placement import NestSpots, PlacementError
from eventswarm.swarm.controlled import (
    ControllerLaw,
    make_controller,
    mutable_roles,
    own_series,
    packet_bits,
    reads_table,
)
from eventswarm.swarm.cycle import self_guided_cycle
from eventswarm.swarm.extensions import Extensions
from eventswarm.swarm.faults import Faults
from eventswarm.swarm.policies import Packet, PolicyContext
from eventswarm.swarm.recorder import Recorder
from eventswarm.swarm.robot import Robot, run_clock

__all__ = ["PlacementError", "SwarmEnv"]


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
    state : RunState
        The run's arrays, owned by the environment and handed to the
        subsystems that read or write them.
    view : StateView
        The state as the kernels take it, kept ready (random pools topped
        up, rows grown, the range-query grid of the motion step).
    spurious : int
        Foragers that became beacons although a beacon was within range δ
        when they decided, because they heard none in their last window
        (by cause: :meth:`RunState.spurious <eventswarm.core.state.RunState.spurious>`).
    """

    def __init__(self, scenario: Scenario, seed: int) -> None:
        super().__init__()
        self.scenario = scenario
        self.streams = Streams(seed)
        n = scenario.swarm.n
        self.arena = Arena.from_scenario(scenario)
        #: The run's state: every array the robots' cycles, the radio and the motion work on.
        self.state = new_state(n)
        self.view = StateView(self.state)
        self.motion = Motion(self, scenario.motion, self.arena, self.view)
        self.medium = Medium(
            scenario.radio,
            self.view,
            self.streams.generator("radio"),
            self.streams.generator("noise"),
            scenario.algorithm.sigma2,
            scenario.run.log_links,
        )
        pools = self.view.pools
        pools.attach(POOL.UNIFORM, self.streams.generator("policy").random)
        pools.attach(POOL.NORMAL, self.streams.generator("policy/normal").standard_normal)
        self.policy_stream = PoolStream(pools, POOL.UNIFORM, POOL.NORMAL)
        self._jitter_stream = self.streams.buffered("jitter")
        self._csma_stream = self.streams.buffered("csma")
        #: The run's controller (eventswarm.controllers), from the scenario's policy.
        self.controller = make_controller(scenario)
        self.medium.declare_payloads(packet_bits(self.controller, scenario.radio.scalar_bits))
        self._compiled = self.controller.compiled == "self-guided"
        #: The packet kind a robot reads in each state, under this policy.
        self._reads = reads_table(self.controller)
        self._mutable = mutable_roles(self.controller)
        self.robots = [Robot(i, self.state) for i in range(n)]
        self._draw_clocks()
        self.recorder = Recorder(
            self, scenario, self.arena, self.streams, self.state, self.motion, self.medium
        )
        self.recorder.series = lambda: own_series(self.controller)
        self.cycles = 0
        self.extensions = (
            Extensions(
                scenario.extensions,
                scenario.motion.v0,
                self.state,
                self.motion,
                self.recorder,
                self.streams.buffered("extensions"),
            )
            if Extensions.wanted(scenario.extensions)
            else None
        )
        self._set_parameters()
        #: What the Python laws read and write (and where 𝒮 and 𝒯 are now).
        self.context = PolicyContext(
            scenario.algorithm, self.motion, self.medium, self.state, self.policy_stream
        )
        self._law = None if self._compiled else ControllerLaw(self.controller, self.context)
        #: Run the cycle of a robot at time t (its next one at nxt): robot_cycle(robot, t, nxt).
        #: Returns the packet still to be sent from Python, or None: under the
        #: ``self-guided`` policy the compiled cycle (:mod:`eventswarm.swarm.cycle`)
        #: sends its packet itself unless it must go through CSMA, a loss model
        #: or fault decided in Python, or the beacon extensions.
        self.robot_cycle = self._cycle_function()
        self.process(self._release())
        self.faults = (
            Faults(
                self,
                scenario.faults,
                scenario.run.duration,
                self.streams,
                self.state,
                self.motion,
                self.arena.target_radius,
                stop=self.stop,
                move_target=self.move_target,
            )
            if scenario.faults
            else None
        )
        if self.faults is not None and self.faults.blackouts is not None:
            self.medium.blackout = self.faults.blackouts

    # -- set-up -----------------------------------------------------------------

    def _set_parameters(self) -> None:
        """Write what the compiled event needs to know of the scenario into the run's arrays."""
        sc = self.scenario
        a = sc.algorithm
        s = self.state
        pf, pi = s.pf, s.pi
        pf[PF.RHO], pf[PF.LAM], pf[PF.REWARD], pf[PF.EPSILON] = a.rho, a.lam, a.r, a.eps
        pf[PF.V0], pf[PF.W_MIN], pf[PF.TURN_STD] = sc.motion.v0, a.w_min, a.turn_std
        pf[PF.NEST : PF.NEST + 3] = _disc(self.arena.nest_center, self.arena.nest_radius)
        pf[PF.TARGET : PF.TARGET + 3] = _disc(self.arena.target_center, self.arena.target_radius)
        pf[PF.LISTEN] = sc.clock.listen
        pi[PI.MAX_SIGNALS] = a.max_signals
        pi[PI.CAP_FIRST] = a.cap_policy == "first"
        pi[PI.HEADING_SIGNAL] = a.velocity_signal == "heading"
        pi[PI.TURN_UNIFORM] = a.turn == "uniform"
        pi[PI.ARRIVAL_VELOCITY] = ("inbound", "none", "outbound").index(a.arrival_velocity)
        pi[PI.BEACON_HOOK] = self.extensions is not None
        pi[PI.SEND_IN_PYTHON] = sc.radio.csma or self.medium.sends_in_python()
        for state in (INACTIVE, BEACON, F1, F1 + 1):
            pi[PI.READS + state + 1] = self._reads[state]
            pi[PI.MUTABLE + state + 1] = state in self._mutable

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
        self.state.period[:] = clock.tau * (1.0 + drift)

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
            return math.ceil((t + wait) / tau - SLACK) * tau
        return t + (self.robots[i].period if wait else 0.0) + float(self._phase[i])

    def _release(self) -> Generator[simpy.Event, None, None]:
        sc = self.scenario
        rng = self.streams.generator("placement")
        n = sc.swarm.n
        ctl = self.controller
        first = ctl.initial_role
        speed = 0.0 if first == BEACON else sc.motion.v0
        if ctl.placement == "scattered":
            pts = self._scatter(rng, n)
            for i in range(n):
                self._activate(i, pts[i], float(rng.uniform(-math.pi, math.pi)), first, speed)
            return
        pending = list(range(n))
        if ctl.initial_beacon:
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
                self._activate(i, drawn[0], drawn[1], first, speed)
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
        first = self._first_cycle(i, self.now)
        x, y = self.motion.pos[i]
        robot.start(first, (float(x), float(y)), self.motion.t_pos)
        self.process(
            run_clock(
                self,
                robot,
                self.scenario.clock,
                self.robot_cycle,
                self.medium,
                self._jitter_stream if self.scenario.clock.jitter > 0.0 else None,
                self._csma_stream if self.scenario.radio.csma else None,
                self.scenario.radio,
            )
        )

    # -- what several subsystems share ------------------------------------------------

    def in_nest(self, x: float, y: float) -> bool:
        """Tell whether the point (x, y) is in the nest 𝒮."""
        return self.context.in_nest(x, y)

    def in_target(self, x: float, y: float) -> bool:
        """Tell whether the point (x, y) is in the target 𝒯, where it is now."""
        return self.context.in_target(x, y)

    def switch(self, robot: Robot, new: int, t: float) -> None:
        """Change the state of ``robot`` to ``new`` and record it."""
        old = robot.state
        set_role(self.state, robot.i, new)
        self._log_switch(t, robot.i, old, new)

    def stop(self, i: int, t: float) -> None:
        """Stop robot ``i`` for ever at time ``t`` (a fault), recording it in the beacon record if it was a beacon."""
        robot = self.robots[i]
        robot.alive = False
        x, y = self.motion.pos[i].tolist()
        self.motion.remove(i)
        self.medium.retire(i)
        if robot.state == BEACON:
            self.recorder.beacon_event(t, i, "killed", x, y)
        self.switch(robot, INACTIVE, t)

    def _log_switch(self, t: float, i: int, old: int, new: int) -> None:
        self.recorder.switch(t, i, old, new)
        # The recorder logs the new beacon in the beacon record.
        if new == BEACON and self.extensions is not None:
            self.extensions.became_beacon(i, t)

    def move_target(self, center: tuple[float, float], radius: float) -> None:
        """Move the target 𝒯 to the disc of ``center`` and ``radius``: the robots test it from now on."""
        self.state.pf[PF.TARGET : PF.TARGET + 3] = (
            float(center[0]),
            float(center[1]),
            float(radius) ** 2,
        )

    def _cycle_function(self) -> Callable[[Robot, float, float], Packet]:
        """Return :attr:`robot_cycle`, with what it uses bound once (it runs at every cycle of every robot)."""
        view, motion, state = self.view, self.motion, self.state
        context = self.context
        if not self._compiled:
            law = self._law
            assert law is not None

            def python_cycle(robot: Robot, t: float, nxt: float) -> Packet:
                self.cycles += 1
                state.next_cycle[robot.i] = nxt
                open_listen_window(state, robot.i, t)
                packet, new = law(context, robot, t)
                if new != robot.state:
                    self.switch(robot, new, t)
                return packet

            return python_cycle
        after = self._after
        # One call per robot cycle: skip numba's dispatch (the state's type
        # is fixed).
        event = jit.direct(self_guided_cycle)
        not_run = int(Outcome.NOT_RUN)

        def compiled_cycle(robot: Robot, t: float, nxt: float) -> Packet:
            self.cycles += 1
            if motion.version != view.grid_version:
                view.ready()
            code = event(view.compiled, robot.i, t, nxt)
            if code == not_run:
                view.ready()
                code = event(view.compiled, robot.i, t, nxt)
            return after(robot, code, t) if code else None

        return compiled_cycle

    def _after(self, robot: Robot, code: int, t: float) -> Packet:
        """Do, in Python, what a compiled event left to do (its ``code``, see :func:`~eventswarm.core.state.outcome_of`)."""
        i = robot.i
        s = self.state
        done = outcome_of(code)
        if done.became_beacon:
            self._log_switch(t, i, done.old_state, BEACON)
        elif done.switched:
            self._log_switch(t, i, done.old_state, robot.state)
        if done.hook_due:
            assert self.extensions is not None
            if self.extensions.beacon_cycle(robot, t, done.updated):
                # It retired: a forager again, silent in this cycle.
                self.switch(robot, F1, t)
                return None
            return KIND_BEACON, beacon_payload(s.w[i], s.u[i])
        if done.send_due:
            kind = int(s.out[0])
            return kind, tuple(s.out[1 : 1 + SCALARS[kind]].tolist())
        return None

    @property
    def spurious(self) -> int:
        """Foragers that became beacons although a beacon was within range δ when they decided."""
        return sum(self.state.spurious())

    def states(self) -> np.ndarray:
        """Return the current state code of every robot."""
        return self.state.states()

    def finish(self) -> None:
        """Settle the radio's books and log the beacons' last moves at the end of the run."""
        self.medium.flush()
        if self.extensions is not None:
            beacons = [r.i for r in self.robots if r.alive and r.state == BEACON]
            self.extensions.finish(self.now, beacons)


def _disc(center: np.ndarray, radius: float) -> tuple[float, float, float]:
    return float(center[0]), float(center[1]), float(radius) ** 2
