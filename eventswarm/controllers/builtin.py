"""The built-in policies, as controllers like any other (``policy = "self-guided"`` etc.).

``self-guided``
    The paper's swarm (Section III, Algorithms 1 and 2). Its Python cycle is
    :class:`~eventswarm.controllers.self_guided_python.SelfGuidedPython`; it
    runs through the compiled kernel :func:`eventswarm.swarm.cycle.self_guided_cycle`
    (``compiled = "self-guided"``, the one fast path), which gives the same results.
``random-walk``
    The paper's baseline: every robot is a forager that turns by
    α_u ~ N(0, ``algorithm.turn_std``²) every cycle (uniform on (−π, π] with
    ``algorithm.turn = "uniform"``) and switches F₁ ↔ F₂ in 𝒯 and 𝒮; no beacons, no radio.
``static``
    Robots scattered over the arena stay where they are and broadcast every
    cycle (a beacon packet of zeros), for channel studies.
"""

from __future__ import annotations

from eventswarm.controllers.api import Action, Controller, Inputs
from eventswarm.controllers.self_guided_python import BEACON_PACKET, SelfGuidedPython
from eventswarm.model import equations
from eventswarm.model.states import BEACON, F1, F2

__all__ = ["RandomWalk", "SelfGuided", "Static"]


class SelfGuided(SelfGuidedPython):
    """The paper's swarm, run by its compiled kernel (the same results as its Python cycle)."""

    compiled = "self-guided"


class RandomWalk(Controller):
    """Foragers that turn at random and switch state in 𝒮 and 𝒯; they send nothing."""

    def __init__(self, policy_params: dict[str, object], scenario: object) -> None:
        super().__init__(policy_params, scenario)  # type: ignore[arg-type]
        a = self.scenario.algorithm
        self._uniform = a.turn == "uniform"
        self._turn_std = a.turn_std

    def cycle(self, inputs: Inputs) -> Action:
        """Switch at 𝒮/𝒯 (turning round), otherwise turn at random."""
        s = inputs.role
        new = equations.transition(s, True, inputs.in_nest, inputs.in_target)
        if new != s:
            return Action(heading=equations.turnaround(inputs.heading), role=new)
        draws = inputs.draws
        turn = (
            equations.uniform_turn(draws.uniform())
            if self._uniform
            else self._turn_std * draws.normal()
        )
        return Action(heading=equations.exploration_heading(inputs.heading, turn))


class Static(Controller):
    """Still robots that settle what they heard and broadcast a beacon packet every cycle."""

    packets = (BEACON_PACKET,)
    reads = {BEACON: "beacon", F1: "beacon", F2: "beacon"}
    capped = frozenset({BEACON, F1, F2})
    mutable = frozenset()
    placement = "scattered"
    initial_role = BEACON

    _PACKET = BEACON_PACKET(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def cycle(self, inputs: Inputs) -> Action:
        """Broadcast; stay put."""
        return Action(send=self._PACKET)
