"""eventswarm: a discrete-event simulator of a minimalistic self-guided foraging swarm.

The public API (see ``docs/api.md``):

:func:`load_scenario`
    A built-in scenario or a TOML file, with ``KEY=VALUE`` overrides, validated.
:func:`simulate`
    One run of a scenario with a seed: a :class:`RunResult`.
:func:`write_run`, :func:`read_run`
    A run directory on disk, and back.
:func:`sweep`
    A scenario over a grid of values and seeds, on every core or a Dask
    cluster: the results table.
:class:`Scenario`, :class:`RunResult`
    What is run, and what a run gives.
:class:`RunsFailedError`
    What :func:`sweep` raises when runs failed; it holds the results table.
:data:`INACTIVE`, :data:`BEACON`, :data:`F1`, :data:`F2`
    The state codes of a run's trip log and snapshots.
:class:`Controller`, :class:`PacketKind`, :class:`Param`, :class:`Inputs`, :class:`Heard`, :class:`Action`, :func:`one_cycle`
    A robot controller of one's own (:mod:`eventswarm.controllers`,
    ``docs/controllers.md``).

The names are loaded when first used, so that ``import eventswarm`` stays
cheap (the simulator's kernels load with :func:`simulate`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__all__ = [
    "BEACON",
    "F1",
    "F2",
    "INACTIVE",
    "Action",
    "Controller",
    "Heard",
    "Inputs",
    "PacketKind",
    "Param",
    "RunResult",
    "RunsFailedError",
    "Scenario",
    "load_scenario",
    "one_cycle",
    "read_run",
    "simulate",
    "sweep",
    "write_run",
]
__version__ = "0.1.0"

#: The controller API's names, loaded from eventswarm.controllers (without the simulator).
_CONTROLLERS = frozenset(
    {"Action", "Controller", "Heard", "Inputs", "PacketKind", "Param", "one_cycle"}
)

if TYPE_CHECKING:
    from eventswarm.api import (
        BEACON,
        F1,
        F2,
        INACTIVE,
        RunResult,
        RunsFailedError,
        Scenario,
        load_scenario,
        read_run,
        simulate,
        sweep,
        write_run,
    )
    from eventswarm.controllers import (
        Action,
        Controller,
        Heard,
        Inputs,
        PacketKind,
        Param,
        one_cycle,
    )


def __getattr__(name: str) -> Any:
    if name in _CONTROLLERS:
        return getattr(importlib.import_module("eventswarm.controllers"), name)
    if name in __all__:
        return getattr(importlib.import_module("eventswarm.api"), name)
    raise AttributeError(f"module 'eventswarm' has no attribute {name!r}")


def __dir__() -> list[str]:
    # The public names only, not this module's helpers (importlib, Any, ...).
    return sorted([*__all__, "__version__"])
