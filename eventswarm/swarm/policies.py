"""Control laws: what a robot does in one cycle, by policy and role.

Each law is a function ``law(context, robot, t)`` that drains the robot's
buffer, sets its heading, and returns what the cycle did: the packet to
broadcast as ``(kind, payload)`` (or ``None`` to stay silent) and the
robot's state after the cycle, which the environment records if it changed.
The :class:`PolicyContext` hands a law what it may read and write. The equations themselves are
in :mod:`eventswarm.model.equations`. The law of the paper's swarm is compiled, in
:mod:`eventswarm.swarm.cycle`; the baselines here are plain Python.

Policies (scenario key ``policy``):

``self-guided``
    The paper's swarm: beacons and foragers (Section III, Algorithms 1 and 2),
    :func:`eventswarm.swarm.cycle.self_guided_cycle`.
``random-walk``
    The paper's baseline: every robot is a forager that turns by
    α_u ~ N(0, ``algorithm.turn_std``²) every cycle (uniform on (−π, π] with
    ``algorithm.turn = "uniform"``); no beacons, no radio.
``static``
    Robots stay where they were placed and broadcast every cycle, for channel
    studies.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from eventswarm.config.params import AlgorithmParams
from eventswarm.core.state import PF, RunState
from eventswarm.core.streams import PoolStream
from eventswarm.model import equations
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.radio.medium import Medium
from eventswarm.radio.packets import KIND_BEACON, KIND_FORAGER, beacon_payload
from eventswarm.space.motion import Motion
from eventswarm.swarm.robot import Robot

__all__ = [
    "COMPILED",
    "LAWS",
    "MUTABLE",
    "READS",
    "Packet",
    "PolicyContext",
    "random_walk",
    "static",
]

#: What a law asks the robot to broadcast: (packet kind, payload), or None.
Packet = tuple[int, tuple[float, ...]] | None


@dataclass(frozen=True, slots=True)
class PolicyContext:
    """What the Python laws read and write: parameters, bodies, channel, state, draws."""

    algorithm: AlgorithmParams
    motion: Motion
    medium: Medium
    state: RunState
    rng: PoolStream

    def in_nest(self, x: float, y: float) -> bool:
        """Tell whether (x, y) is in the nest 𝒮."""
        pf = self.state.pf
        return bool(equations.in_disc(x, y, pf[PF.NEST], pf[PF.NEST + 1], pf[PF.NEST + 2]))

    def in_target(self, x: float, y: float) -> bool:
        """Tell whether (x, y) is in the target 𝒯 (where it is now: a fault may move it)."""
        pf = self.state.pf
        return bool(equations.in_disc(x, y, pf[PF.TARGET], pf[PF.TARGET + 1], pf[PF.TARGET + 2]))


Law = Callable[[PolicyContext, Robot, float], tuple[Packet, int]]


def _beacon_payload(robot: Robot) -> tuple[int, tuple[float, ...]]:
    return KIND_BEACON, beacon_payload(robot.w, robot.u)


def random_walk(ctx: PolicyContext, robot: Robot, t: float) -> tuple[Packet, int]:
    """One cycle of the random-walk baseline: switch at 𝒮/𝒯, otherwise turn at random."""
    i = robot.i
    motion = ctx.motion
    x, y = motion.pos[i].tolist()
    s = robot.state
    new = equations.transition(s, True, ctx.in_nest(x, y), ctx.in_target(x, y))
    alpha = float(motion.heading[i])
    if new != s:
        motion.heading[i] = equations.turnaround(alpha)
    else:
        a = ctx.algorithm
        turn = (
            equations.uniform_turn(ctx.rng.uniform())
            if a.turn == "uniform"
            else a.turn_std * ctx.rng.normal()
        )
        motion.heading[i] = equations.exploration_heading(alpha, turn)
    return None, new


def static(ctx: PolicyContext, robot: Robot, t: float) -> tuple[Packet, int]:
    """One cycle of a static robot: settle what was heard, broadcast, stay put."""
    a = ctx.algorithm
    ctx.medium.drain(robot.i, t, KIND_BEACON, a.max_signals, a.cap_policy)
    return _beacon_payload(robot), robot.state


#: The law of each policy run in Python.
LAWS: dict[str, Law] = {"random-walk": random_walk, "static": static}
#: Policies whose robots run the compiled event.
COMPILED = frozenset({"self-guided"})

#: The packet kind a robot reads in each state, by policy (−1: none). The
#: medium uses it to settle at once the receptions nobody will read.
READS: dict[str, dict[int, int]] = {
    "self-guided": {BEACON: KIND_FORAGER, F1: KIND_BEACON, F2: KIND_BEACON, INACTIVE: -1},
    "random-walk": {BEACON: -1, F1: -1, F2: -1, INACTIVE: -1},
    "static": {BEACON: KIND_BEACON, F1: KIND_BEACON, F2: KIND_BEACON, INACTIVE: -1},
}

#: States a robot can still leave for one that reads other packets, by policy:
#: a self-guided forager may become a beacon before it drains what it heard.
MUTABLE: dict[str, frozenset[int]] = {
    "self-guided": frozenset({F1, F2}),
    "random-walk": frozenset(),
    "static": frozenset(),
}
