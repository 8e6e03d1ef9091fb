"""A random walker that turns away from walls and counts what it hears (the docs' minimal controller)."""

from __future__ import annotations

import math

from eventswarm.controllers import F1, Action, Controller, Inputs, PacketKind, Param

#: One field, two bytes on the air: how many pings the sender has heard so far.
PING = PacketKind("ping", ("count",), size_bytes=2)


class WallWalker(Controller):
    """Foragers that wander, turn away from walls, and ping every cycle."""

    packets = (PING,)
    reads = {F1: "ping"}  # robots stay F1 (outbound) and read pings
    params = (Param("turn_std", float, 0.5, low=0.0, high=math.pi, doc="turn per cycle [rad]"),)

    def __init__(self, policy_params: dict[str, float], scenario: object) -> None:
        super().__init__(policy_params, scenario)  # type: ignore[arg-type]
        self.heard: list[dict[str, int]] = []  # every robot's memory, for the run's metrics

    def memory(self, robot: int) -> dict[str, int]:
        """Return a robot's memory: how many pings it has heard."""
        mem = {"heard": 0}
        self.heard.append(mem)
        return mem

    def cycle(self, inputs: Inputs) -> Action:
        """Count the pings heard; turn away from a wall, else turn a little at random; ping."""
        mem = inputs.memory
        mem["heard"] += len(inputs.heard)
        if inputs.bumped:
            turn = math.pi / 2 + math.pi * inputs.draws.uniform()  # somewhere behind
        else:
            turn = self.policy_params["turn_std"] * inputs.draws.normal()
        return Action(turn=turn, send=PING(count=mem["heard"]))

    def metrics(self) -> dict[str, float]:
        """``policy.heard_mean`` of ``metrics.json``: pings heard per robot over the run."""
        return {"heard_mean": sum(m["heard"] for m in self.heard) / max(1, len(self.heard))}

    def series(self) -> dict[str, float]:
        """``policy.heard_mean`` of the time series: the same, so far."""
        return self.metrics()
