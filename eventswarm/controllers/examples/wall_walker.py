"""A random walker that turns away from walls and counts what it hears (docs/controllers.md)."""

import math

from eventswarm.controllers import F1, Action, Controller, Inputs, PacketKind, Param

PING = PacketKind("ping", ("count",), size_bytes=2)  # one field, two bytes on the air


class WallWalker(Controller):
    """Foragers that wander, turn away from walls, and ping every cycle."""

    packets = (PING,)
    reads = {F1: "ping"}  # its robots stay F1 (outbound) and read pings
    params = (Param("turn_std", float, 0.5, low=0.0, high=math.pi, doc="turn per cycle [rad]"),)

    def __init__(self, policy_params, scenario):
        super().__init__(policy_params, scenario)
        self.memories = []  # every robot's, for the run's own measures

    def memory(self, robot):
        """Return a robot's memory at its release: the pings it heard."""
        self.memories.append({"heard": 0})
        return self.memories[-1]

    def cycle(self, inputs: Inputs) -> Action:
        """Count the pings heard; turn (away from a wall: to somewhere behind); ping."""
        inputs.memory["heard"] += len(inputs.heard)
        if inputs.bumped:
            turn = math.pi / 2 + math.pi * inputs.draws.uniform()
        else:
            turn = self.policy_params["turn_std"] * inputs.draws.normal()
        return Action(turn=turn, send=PING(count=inputs.memory["heard"]))

    def metrics(self):
        """Return ``policy.heard_mean`` (metrics.json): pings heard per robot."""
        return {"heard_mean": sum(m["heard"] for m in self.memories) / max(1, len(self.memories))}

    series = metrics  # and the same column in the time series, as it grows
