"""Control laws: what a robot does in one cycle, by policy and role.

Each law is a function ``law(world, robot, t)`` that drains the robot's
buffer, updates its state and heading, and returns the packet to broadcast as
``(kind, payload)``, or ``None`` to stay silent. The equations themselves are
in :mod:`eventswarm.model.equations`. The law of the paper's swarm is compiled, in
:mod:`eventswarm.swarm.cycle`; the baselines here are plain Python.

Policies (scenario key ``policy``):

``self-guided``
    The paper's swarm: beacons and foragers (Section III, Algorithms 1 and 2),
    :func:`eventswarm.swarm.cycle.robot_event`.
``random-walk``
    The paper's baseline: every robot is a forager that turns by
    α_u ~ N(0, ``algorithm.turn_std``²) every cycle; no beacons, no radio.
``static``
    Robots stay where they were placed and broadcast every cycle, for channel
    studies.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from eventswarm.model import equations as alg
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.radio.medium import KIND_BEACON, KIND_FORAGER

if TYPE_CHECKING:
    from eventswarm.swarm.env import SwarmEnv
    from eventswarm.swarm.robot import Robot

__all__ = ["COMPILED", "LAWS", "MUTABLE", "READS", "Packet", "random_walk", "static"]

#: What a law asks the robot to broadcast: (packet kind, payload), or None.
Packet = tuple[int, tuple[float, ...]] | None
Law = Callable[["SwarmEnv", "Robot", float], Packet]


def _beacon_payload(robot: Robot) -> tuple[int, tuple[float, ...]]:
    (u1x, u1y), (u2x, u2y) = robot.u
    return KIND_BEACON, (robot.w[0], robot.w[1], u1x, u1y, u2x, u2y)


def random_walk(world: SwarmEnv, robot: Robot, t: float) -> Packet:
    """One cycle of the random-walk baseline: switch at 𝒮/𝒯, otherwise turn at random."""
    a = world.scenario.algorithm
    i = robot.i
    motion = world.motion
    x, y = motion.pos[i].tolist()
    s = robot.state
    new = alg.transition(s, True, world.in_nest(x, y), world.in_target(x, y))
    alpha = float(motion.heading[i])
    if new != s:
        motion.heading[i] = alg.turnaround(alpha)
        world.switch(robot, new, t)
    else:
        motion.heading[i] = alg.exploration_heading(
            alpha, a.turn_std * world.policy_stream.normal()
        )
    return None


def static(world: SwarmEnv, robot: Robot, t: float) -> Packet:
    """One cycle of a static robot: settle what was heard, broadcast, stay put."""
    world.medium.drain(
        robot.i,
        t,
        KIND_BEACON,
        world.scenario.algorithm.max_signals,
        world.scenario.algorithm.cap_policy,
    )
    return _beacon_payload(robot)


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
