"""Control laws: what a robot does in one cycle, by policy and role.

Each law is a function ``law(world, robot, t)`` that drains the robot's
buffer, updates its state and heading, and returns the packet to broadcast as
``(kind, payload)``, or ``None`` to stay silent. The equations themselves are
in :mod:`eventswarm.algorithm`; this module wires them to the robot's
sensing (is it in 𝒮 or 𝒯?), its radio and its body.

Policies (scenario key ``policy``):

``self-guided``
    The paper's swarm: beacons and foragers (Section III, Algorithms 1 and 2).
``random-walk``
    The paper's baseline: every robot is a forager that turns by
    α_u ~ N(0, ``algorithm.turn_std``²) every cycle; no beacons, no radio.
``static``
    Robots stay where they were placed and broadcast every cycle, for channel
    studies.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from . import algorithm as alg
from .medium import KIND_BEACON, KIND_FORAGER
from .states import BEACON, F1, F2, INACTIVE

if TYPE_CHECKING:
    from .robot import Robot
    from .world import SwarmEnv

__all__ = ["LAWS", "MUTABLE", "READS", "Packet", "random_walk", "self_guided", "static"]

#: What a law asks the robot to broadcast: (packet kind, payload), or None.
Packet = tuple[int, tuple[float, ...]] | None
Law = Callable[["SwarmEnv", "Robot", float], Packet]


def _beacon_payload(robot: Robot) -> tuple[int, tuple[float, ...]]:
    (u1x, u1y), (u2x, u2y) = robot.u
    return KIND_BEACON, (robot.w[0], robot.w[1], u1x, u1y, u2x, u2y)


def self_guided(world: SwarmEnv, robot: Robot, t: float) -> Packet:
    """One cycle of the self-guided swarm (Algorithms 1 and 2 of the paper)."""
    if robot.state == BEACON:
        return _beacon_cycle(world, robot, t)
    return _forager_cycle(world, robot, t)


def _beacon_cycle(world: SwarmEnv, robot: Robot, t: float) -> Packet:
    """Algorithm 1: update ω^s and u^s from the foragers heard, then broadcast them."""
    a = world.scenario.algorithm
    heard = world.medium.drain(robot.i, t, KIND_FORAGER, a.max_signals, a.cap_policy)
    if heard:
        for s in (F1, F2):
            deltas = []
            velocities = []
            for rec in heard:
                payload = rec.packet.payload
                if payload[0] == s:
                    deltas.append(payload[1])
                    velocities.append(alg.noisy_velocity((payload[2], payload[3]), rec.mu))
            if deltas:
                robot.w[s - 1] = alg.weight_update(robot.w[s - 1], deltas, a.rho)
                robot.u[s - 1] = alg.guide_update(robot.u[s - 1], velocities, a.rho)
    if world.extensions is not None and world.extensions.beacon_cycle(robot, t, bool(heard)):
        return None
    return _beacon_payload(robot)


def _forager_cycle(world: SwarmEnv, robot: Robot, t: float) -> Packet:
    """Algorithm 2: reward, transition and velocity of a forager."""
    a = world.scenario.algorithm
    v0 = world.scenario.motion.v0
    i = robot.i
    heard = world.medium.drain(i, t, KIND_BEACON)
    motion = world.motion
    x, y = motion.pos[i].tolist()
    s = robot.state

    if not heard:
        # eq:statetrans, first case: no beacon in 𝒟_a → become a beacon.
        world.become_beacon(robot, t)
        return _beacon_payload(robot)

    in_nest, in_target = world.in_nest(x, y), world.in_target(x, y)
    k_own, k_opp = s - 1, 2 - s  # payload slots of ω^s and ω^{s̄}
    own = []
    opp = []
    guides = []
    for rec in heard:
        p = rec.packet.payload
        own.append(alg.noisy_weight(p[k_own], rec.mu))
        opp.append(alg.noisy_weight(p[k_opp], rec.mu))
        guides.append((p[2 + 2 * k_opp], p[3 + 2 * k_opp]))
    delta = alg.reward(s, in_nest, in_target, own, a.lam, a.r)

    alpha = float(motion.heading[i])
    if a.velocity_signal == "heading":
        speed = float(motion.speed[i])
        vx, vy = speed * math.cos(alpha), speed * math.sin(alpha)
    else:
        # The average velocity since the previous cycle (or the release),
        # over the time between the motion steps the two positions come from.
        elapsed = motion.t_pos - robot.last_t
        if elapsed > 0.0:
            vx, vy = (x - robot.last_xy[0]) / elapsed, (y - robot.last_xy[1]) / elapsed
        else:
            vx = vy = 0.0
    robot.last_xy = (x, y)
    robot.last_t = motion.t_pos

    new = alg.transition(s, True, in_nest, in_target)
    if new != s:
        motion.heading[i] = alg.turnaround(alpha)
        world.switch(robot, new, t)
    else:
        rng = world.policy_stream
        guide = None if rng.uniform() < a.eps else alg.guidance(opp, guides, v0, a.w_min)
        if guide is None:
            motion.heading[i] = alg.exploration_heading(alpha, a.turn_std * rng.normal())
        else:
            motion.heading[i] = math.atan2(guide[1], guide[0])
    return KIND_FORAGER, (float(s), delta, vx, vy)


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


#: The law of each policy.
LAWS: dict[str, Law] = {"self-guided": self_guided, "random-walk": random_walk, "static": static}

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
