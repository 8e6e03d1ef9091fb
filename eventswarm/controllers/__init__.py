"""The controller API: write a robot's behaviour in one cycle, and run it under eventswarm's radio.

:class:`Controller` (subclass it and write :meth:`~Controller.cycle`),
:class:`PacketKind` (the packets it sends: named fields, a size in bytes),
:class:`Param` (its ``[policy_params]``), :class:`Inputs` and :class:`Heard`
(what a robot knows at a cycle), :class:`Action` (what it does), :class:`Draws`
(its random draws), :func:`one_cycle` (one cycle outside a run, for tests) and
the roles :data:`BEACON`, :data:`F1`, :data:`F2`. The built-in policies are in
:mod:`~eventswarm.controllers.builtin`, the paper's swarm through this API in
:mod:`~eventswarm.controllers.self_guided_python`, small examples in
:mod:`~eventswarm.controllers.examples`. See ``docs/controllers.md``.
"""

from __future__ import annotations

from eventswarm.controllers.api import (
    Action,
    Controller,
    ControllerError,
    Draws,
    Heard,
    Inputs,
    PacketKind,
    Param,
    one_cycle,
)
from eventswarm.model.states import BEACON, F1, F2

__all__ = [
    "BEACON",
    "F1",
    "F2",
    "Action",
    "Controller",
    "ControllerError",
    "Draws",
    "Heard",
    "Inputs",
    "PacketKind",
    "Param",
    "one_cycle",
]
