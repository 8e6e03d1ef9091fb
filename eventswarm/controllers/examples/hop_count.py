"""A hop-count gradient swarm in the spirit of pheromone robotics (Payton et al., 2001).

Every robot relays how many hops it is from the nest 𝒮 and from the target 𝒯,
as Payton's robots relay their virtual pheromone: a robot in 𝒮 counts 0 to 𝒮,
any other counts 1 + the smallest count to 𝒮 it heard in its last window (the
same for 𝒯), and broadcasts its counts at every cycle. Foragers relay too:
beacons become beacons where no beacon is heard, so two beacons are mostly
just out of each other's range, and the foragers between them carry the
counts across. The counts cascade through the network, which the paper's
swarm deliberately does not do: there, the weights ω are carried one hop at
a time by foragers that pass.

The robots have no position and no direction of arrival of a signal, so a
forager cannot head "towards" the robot with the lowest count. As in the
paper, each beacon learns two guide vectors from the velocities of the
foragers that pass it (``eq:nupdate``): u^𝒮, from the outbound foragers (F₁),
points back to 𝒮; u^𝒯, from the inbound ones (F₂), points back to 𝒯. A
forager looking for 𝒯 follows the sum of the u^𝒯 of the beacons it hears,
each weighted by ``discount`` to the power of its count to 𝒯 minus the
smallest count to 𝒯 of those beacons (``discount = 0``: the lowest-count
beacons only); looking for 𝒮, the same with u^𝒮 and the counts to 𝒮. The hop
count thus takes the place of the learnt weight ω of the paper's guidance
vector; the rest (becoming a beacon where none is heard, turning round on
arrival, exploring with probability ε, the velocity signal) is the paper's.

Use it as ``policy = "eventswarm.controllers.examples.hop_count:HopCount"``;
see ``docs/controllers.md`` and ``scenarios/hop-count.toml``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from eventswarm.config.params import Scenario
from eventswarm.controllers import BEACON, F1, F2, Action, Controller, Inputs, PacketKind, Param
from eventswarm.model import equations

__all__ = ["HOP", "UNKNOWN", "HopCount", "pack_counts", "unpack_counts"]

#: A count not known yet (no path heard): the largest value of its byte on the air.
UNKNOWN = 255

#: The one packet kind, sent by beacons and foragers alike (a role reads one kind, and a
#: beacon must hear both the counts and the foragers' velocities). ``role`` is the sender's
#: role; ``counts`` packs its counts to 𝒮 and 𝒯 in two bytes (:func:`pack_counts`); a beacon
#: sends its u^𝒮 in (``ax``, ``ay``) and its u^𝒯 in (``bx``, ``by``), a forager its velocity
#: signal ṽ in (``ax``, ``ay``) and zeros in (``bx``, ``by``). On the air: 1 byte of role,
#: 2 of counts, 4 × 2 of 16-bit fixed-point components.
HOP = PacketKind("hop", ("role", "counts", "ax", "ay", "bx", "by"), size_bytes=11)

_ARRIVAL = ("inbound", "none", "outbound")


def pack_counts(to_nest: int, to_target: int) -> float:
    """Return the two hop counts as the one ``counts`` field: to_nest + 256 · to_target."""
    return float(to_nest + 256 * to_target)


def unpack_counts(counts: float) -> tuple[int, int]:
    """Return (to_nest, to_target) from a ``counts`` field made by :func:`pack_counts`."""
    value = int(counts)
    return value % 256, value // 256


def _relayed(own: int, heard: list[int], at_goal: bool, max_hops: int) -> int:
    """Return a beacon's new count to one goal: 0 at it, else 1 + the smallest count heard.

    A window in which no neighbour's count is known keeps the beacon's own
    (a lost window does not erase the gradient); a count above ``max_hops``
    is unknown (which bounds the count-to-infinity of a vanished goal).
    """
    if at_goal:
        return 0
    known = [h for h in heard if h != UNKNOWN]
    if not known:
        return own
    h = 1 + min(known)
    return h if h <= max_hops else UNKNOWN


class _HopMemory:
    """A robot's memory: its two counts, and its two guide vectors as a beacon."""

    __slots__ = ("to_nest", "to_target", "u_nest", "u_target")

    def __init__(self) -> None:
        self.to_nest = UNKNOWN
        self.to_target = UNKNOWN
        self.u_nest: tuple[float, float] = (0.0, 0.0)
        self.u_target: tuple[float, float] = (0.0, 0.0)


class HopCount(Controller):
    """Robots relay hop counts to 𝒮 and 𝒯; foragers follow the guides of the lowest-count beacons.

    Parameters
    ----------
    policy_params : mapping
        ``discount`` and ``max_hops`` (see :attr:`params`).
    scenario : Scenario
        Its ``algorithm.rho`` (the guides' learning rate), ``algorithm.eps``,
        ``algorithm.turn``/``turn_std`` (exploration), ``algorithm.max_signals``
        (foragers' packets a beacon learns from per window),
        ``algorithm.velocity_signal``, ``algorithm.arrival_velocity`` and
        ``motion.v0`` are used as the paper's swarm uses them.
    """

    packets = (HOP,)
    params = (
        Param(
            "discount",
            float,
            0.5,
            low=0.0,
            high=1.0,
            doc="weight of a beacon one hop further from the goal than the closest heard "
            "(per hop; 0 = follow only the lowest-count beacons)",
        ),
        Param(
            "max_hops",
            int,
            254,
            low=1,
            high=254,
            doc="counts above this are unknown (bounds a count's growth once its goal is gone)",
        ),
    )
    reads = {BEACON: "hop", F1: "hop", F2: "hop"}
    mutable = frozenset({F1, F2})  # a forager may become a beacon; a beacon stays one
    placement = "nest"
    initial_beacon = True

    def __init__(self, policy_params: Mapping[str, Any], scenario: Scenario) -> None:
        super().__init__(policy_params, scenario)
        a = scenario.algorithm
        self._discount = float(self.policy_params["discount"])
        self._max_hops = int(self.policy_params["max_hops"])
        self._rho, self._eps, self._cap = a.rho, a.eps, a.max_signals
        self._v0, self._turn_std = scenario.motion.v0, a.turn_std
        self._uniform_turn = a.turn == "uniform"
        self._heading_signal = a.velocity_signal == "heading"
        self._arrival = _ARRIVAL.index(a.arrival_velocity)

    def memory(self, robot: int) -> _HopMemory:
        """Return a robot's memory: both counts unknown, both guides zero."""
        return _HopMemory()

    def cycle(self, inputs: Inputs) -> Action:
        """Relay the counts and learn the guides as a beacon; follow them as a forager."""
        if inputs.role == BEACON:
            return self._beacon(inputs)
        return self._forager(inputs)

    def _beacon_packet(self, mem: _HopMemory) -> Any:
        """Return the packet a beacon broadcasts: its counts and its two guides."""
        (ax, ay), (bx, by) = mem.u_nest, mem.u_target
        return HOP(float(BEACON), pack_counts(mem.to_nest, mem.to_target), ax, ay, bx, by)

    def _relay(self, inputs: Inputs) -> None:
        """Set the robot's counts from the counts heard (every sender's, beacon or forager)."""
        mem: _HopMemory = inputs.memory
        heard = [unpack_counts(h.payload.counts) for h in inputs.heard]
        nest = [n for n, _ in heard]
        mem.to_nest = _relayed(mem.to_nest, nest, inputs.in_nest, self._max_hops)
        target = [m for _, m in heard]
        mem.to_target = _relayed(mem.to_target, target, inputs.in_target, self._max_hops)

    def _beacon(self, inputs: Inputs) -> Action:
        """Relay the hop counts heard; learn u^𝒮 and u^𝒯 from the foragers heard."""
        mem: _HopMemory = inputs.memory
        self._relay(inputs)
        outbound: list[tuple[float, float]] = []
        inbound: list[tuple[float, float]] = []
        for h in inputs.heard:
            p = h.payload
            if p.role != BEACON and (self._cap <= 0 or len(outbound) + len(inbound) < self._cap):
                # The paper's beacon learns from at most algorithm.max_signals foragers.
                v = equations.noisy_velocity((p.ax, p.ay), h.noise)
                (outbound if p.role == F1 else inbound).append(v)
        # eq:nupdate: −ṽ of the outbound foragers points to 𝒮, of the inbound ones to 𝒯.
        mem.u_nest = equations.guide_update(mem.u_nest, outbound, self._rho)
        mem.u_target = equations.guide_update(mem.u_target, inbound, self._rho)
        return Action(send=self._beacon_packet(mem))

    def _guidance(self, state: int, beacons: list[Any]) -> tuple[float, float]:
        """Return the guidance towards the goal of ``state`` (NaN if none is known)."""
        goal = 1 if state == F1 else 0  # F₁ looks for 𝒯, F₂ for 𝒮
        counts = [unpack_counts(p.counts)[goal] for p in beacons]
        known = [k for k, h in enumerate(counts) if h != UNKNOWN]
        if not known:
            return (math.nan, math.nan)
        low = min(counts[k] for k in known)
        weights = [self._discount ** (counts[k] - low) for k in known]
        if state == F1:
            guides = [(beacons[k].bx, beacons[k].by) for k in known]
        else:
            guides = [(beacons[k].ax, beacons[k].ay) for k in known]
        # The weights are relative to the largest (1), so no w_min applies.
        return equations.guidance_vector(weights, guides, self._v0, 0.0)

    def _forager(self, inputs: Inputs) -> Action:
        """Relay the counts; become a beacon if none was heard; else transition, heading, packet."""
        mem: _HopMemory = inputs.memory
        self._relay(inputs)
        beacons = [h.payload for h in inputs.heard if h.payload.role == BEACON]
        if not beacons:
            # eq:statetrans, first case: no beacon heard → a still beacon with u = 0.
            mem.u_nest = mem.u_target = (0.0, 0.0)
            return Action(role=BEACON, speed=0.0, send=self._beacon_packet(mem))
        old = inputs.role
        state = equations.transition(old, True, inputs.in_nest, inputs.in_target)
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
            gx = gy = math.nan
            draws = inputs.draws
            if draws.uniform() >= self._eps:
                gx, gy = self._guidance(state, beacons)
            if math.isnan(gx):
                # Exploration (probability ε), or no count to the goal heard yet.
                if self._uniform_turn:
                    turn = equations.uniform_turn(draws.uniform())
                else:
                    turn = self._turn_std * draws.normal()
                heading = equations.exploration_heading(alpha, turn)
            else:
                heading = math.atan2(gy, gx)
        counts = pack_counts(mem.to_nest, mem.to_target)
        return Action(heading=heading, role=state, send=HOP(float(state), counts, vx, vy, 0.0, 0.0))
