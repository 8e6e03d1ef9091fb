"""What a Python law of a robot's cycle reads and writes, and what it returns.

A law is a callable ``law(context, robot, t)`` that drains the robot's
buffer, sets its heading, and returns what the cycle did: the packet to
broadcast as ``(kind, payload)`` (or ``None`` to stay silent) and the
robot's state after the cycle, which the environment records if it changed.
The :class:`PolicyContext` hands a law what it may read and write. The one
law is :class:`eventswarm.swarm.controlled.ControllerLaw`, which runs a
controller of the public API (:mod:`eventswarm.controllers`: the built-in
policies and a user's alike); the paper's swarm has its compiled fast path in
:mod:`eventswarm.swarm.cycle`.
"""

from __future__ import annotations

from dataclasses import dataclass

from eventswarm.config.params import AlgorithmParams
from eventswarm.core.state import PF, RunState
from eventswarm.core.streams import PoolStream
from eventswarm.model import equations
from eventswarm.radio.medium import Medium
from eventswarm.space.motion import Motion

__all__ = ["Packet", "PolicyContext"]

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
