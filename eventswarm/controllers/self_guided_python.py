"""The paper's self-guided swarm (Algorithms 1 and 2), written through the public controller API only.

The proof that the API carries the paper's algorithm: for the same scenario and
seed this controller gives the same metrics as the compiled ``self-guided``
policy (:mod:`eventswarm.swarm.cycle`), bit for bit, apart from the three
``rewards.*`` counts the compiled kernel keeps of its own packets (null here; see
``docs/controllers.md``). It reads the same packets, draws the same random
numbers from the same streams in the same order, and calls the same equations
(:mod:`eventswarm.model.equations`).

Use it as ``policy = "eventswarm.controllers.self_guided_python:SelfGuidedPython"``.
"""

from __future__ import annotations

import math
from typing import Any

from eventswarm.controllers.api import Action, Controller, Inputs, PacketKind
from eventswarm.model import equations
from eventswarm.model.states import BEACON, F1, F2

__all__ = ["BEACON_PACKET", "FORAGER_PACKET", "SelfGuidedPython"]

#: A beacon's packet: ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂} (six scalars, as the paper's).
BEACON_PACKET = PacketKind("beacon", ("w1", "w2", "u1x", "u1y", "u2x", "u2y"))
#: A forager's packet: its state s, its reward Δ^s and its velocity signal ṽ.
FORAGER_PACKET = PacketKind("forager", ("state", "delta", "vx", "vy"))

_ARRIVAL = ("inbound", "none", "outbound")


class _Beacon:
    """A robot's memory: the weights ω and guide vectors u it holds as a beacon."""

    __slots__ = ("u", "w")

    def __init__(self) -> None:
        self.w = [0.0, 0.0]
        self.u = [(0.0, 0.0), (0.0, 0.0)]


class SelfGuidedPython(Controller):
    """The self-guided swarm: beacons learn ω and u from foragers, foragers follow the beacons."""

    packets = (BEACON_PACKET, FORAGER_PACKET)
    reads = {BEACON: "forager", F1: "beacon", F2: "beacon"}
    capped = frozenset({BEACON})  # a beacon processes at most algorithm.max_signals packets
    mutable = frozenset({F1, F2})  # a forager may become a beacon; a beacon stays one
    placement = "nest"
    initial_beacon = True
    shows_weights = True

    def __init__(self, policy_params: dict[str, Any], scenario: Any) -> None:
        super().__init__(policy_params, scenario)
        a = scenario.algorithm
        self._rho, self._lam, self._r, self._eps = a.rho, a.lam, a.r, a.eps
        self._v0, self._w_min, self._turn_std = scenario.motion.v0, a.w_min, a.turn_std
        self._uniform_turn = a.turn == "uniform"
        self._heading_signal = a.velocity_signal == "heading"
        self._arrival = _ARRIVAL.index(a.arrival_velocity)

    def memory(self, robot: int) -> _Beacon:
        """Return a robot's memory: ω = 0 and u = 0."""
        return _Beacon()

    def cycle(self, inputs: Inputs) -> Action:
        """Algorithm 1 for a beacon, Algorithm 2 for a forager."""
        if inputs.role == BEACON:
            return self._beacon(inputs)
        return self._forager(inputs)

    def _beacon(self, inputs: Inputs) -> Action:
        """Update ω^s and u^s from the foragers of each state heard; broadcast them."""
        mem: _Beacon = inputs.memory
        heard = inputs.heard
        for st in (F1, F2):
            deltas: list[float] = []
            velocities: list[tuple[float, float]] = []
            for h in heard:
                p = h.payload
                if p.state == st:
                    deltas.append(p.delta)
                    velocities.append(equations.noisy_velocity((p.vx, p.vy), h.noise))
            if deltas:
                k = st - 1  # ω^s and u^s of state s at index s − 1
                mem.w[k] = equations.weight_update(mem.w[k], deltas, self._rho)
                mem.u[k] = equations.guide_update(mem.u[k], velocities, self._rho)
        (ax, ay), (bx, by) = mem.u
        packet = BEACON_PACKET(mem.w[0], mem.w[1], ax, ay, bx, by)
        if not heard:
            return Action(send=packet)
        return Action(send=packet, weights=(mem.w[0], mem.w[1]), guides=(mem.u[0], mem.u[1]))

    def _forager(self, inputs: Inputs) -> Action:
        """Become a beacon if no beacon was heard; else transition, reward, packet, heading."""
        heard = inputs.heard
        if not heard:
            # eq:statetrans, first case: no beacon in 𝒟_a → a still beacon with ω = 0, u = 0.
            mem: _Beacon = inputs.memory
            mem.w = [0.0, 0.0]
            mem.u = [(0.0, 0.0), (0.0, 0.0)]
            return Action(
                role=BEACON,
                speed=0.0,
                weights=(0.0, 0.0),
                guides=((0.0, 0.0), (0.0, 0.0)),
                send=BEACON_PACKET(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            )
        old, in_nest, in_target = inputs.role, inputs.in_nest, inputs.in_target
        state = equations.transition(old, True, in_nest, in_target)
        k_own, k_opp = state - 1, 2 - state  # the indices of s and s̄
        own = [equations.noisy_weight(h.payload[k_own], h.noise) for h in heard]
        opp = [equations.noisy_weight(h.payload[k_opp], h.noise) for h in heard]
        guides = [(h.payload[2 + 2 * k_opp], h.payload[3 + 2 * k_opp]) for h in heard]
        delta = equations.reward(state, in_nest, in_target, own, self._lam, self._r)
        alpha = inputs.heading
        if self._heading_signal:
            vx, vy = inputs.speed * math.cos(alpha), inputs.speed * math.sin(alpha)
        else:
            vx, vy = inputs.velocity
        if state != old:
            # eq:v2: the state has just changed, so the next velocity is the reverse.
            heading = equations.turnaround(alpha)
            vx, vy = equations.arrival_velocity(vx, vy, self._arrival)
        else:
            gx = math.nan
            draws = inputs.draws
            if draws.uniform() >= self._eps:
                gx, gy = equations.guidance_vector(opp, guides, self._v0, self._w_min)
            if math.isnan(gx):
                # Exploration (probability ε), or no guidance to follow.
                if self._uniform_turn:
                    turn = equations.uniform_turn(draws.uniform())
                else:
                    turn = self._turn_std * draws.normal()
                heading = equations.exploration_heading(alpha, turn)
            else:
                heading = math.atan2(gy, gx)
        return Action(
            heading=heading,
            role=state,
            send=FORAGER_PACKET(float(state), delta, vx, vy),
        )
