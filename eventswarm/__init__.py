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

For the analysis of recorded runs (as the scripts of ``analysis/`` use it):

:func:`load_run`
    A run directory with what the beacon graph and the viewers need.
:func:`beacon_graph`, :func:`graph_history`, :func:`graph_summary`
    The beacon graph of a run (networkx) at a time, over time, and its summary.
:data:`measures`, :data:`trips`, :data:`recovery`, :data:`equations`
    Modules: the beacon graph's measures, the trip metrics, the recovery
    from faults, and the paper's equations (each named by its ``eq:`` label).
:class:`Arena`
    An arena's geometry (free space, shortest paths).
:func:`plot_state`, :func:`draw_beacon_graph`, :func:`animate_run`, :func:`study_summary`
    Figures of a run, of its beacon graph, its animation, and the means and
    spreads of a study's results table.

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
    "Arena",
    "Controller",
    "Heard",
    "Inputs",
    "PacketKind",
    "Param",
    "RunResult",
    "RunsFailedError",
    "Scenario",
    "animate_run",
    "beacon_graph",
    "draw_beacon_graph",
    "equations",
    "graph_history",
    "graph_summary",
    "load_run",
    "load_scenario",
    "measures",
    "one_cycle",
    "plot_state",
    "read_run",
    "recovery",
    "simulate",
    "study_summary",
    "sweep",
    "trips",
    "write_run",
]
__version__ = "0.1.0"

#: The names for the analysis of runs: the module each is in, and its name there
#: (None: the name is the module itself). Loaded when first used, as the rest.
_ANALYSIS: dict[str, tuple[str, str | None]] = {
    "Arena": ("eventswarm.space.arena", "Arena"),
    "animate_run": ("eventswarm.figures.animation", "animate_run"),
    "beacon_graph": ("eventswarm.graph.build", "beacon_graph"),
    "draw_beacon_graph": ("eventswarm.figures.graph", "draw_beacon_graph"),
    "equations": ("eventswarm.model.equations", None),
    "graph_history": ("eventswarm.graph.build", "graph_history"),
    "graph_summary": ("eventswarm.graph.build", "summary"),
    "load_run": ("eventswarm.rundir.files", "load_run"),
    "measures": ("eventswarm.graph.measures", None),
    "plot_state": ("eventswarm.figures.state", "plot_state"),
    "recovery": ("eventswarm.metrics.recovery", None),
    "study_summary": ("eventswarm.figures.study", "summarise"),
    "trips": ("eventswarm.metrics.trips", None),
}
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
    from eventswarm.figures.animation import animate_run
    from eventswarm.figures.graph import draw_beacon_graph
    from eventswarm.figures.state import plot_state
    from eventswarm.figures.study import summarise as study_summary
    from eventswarm.graph import measures
    from eventswarm.graph.build import beacon_graph, graph_history
    from eventswarm.graph.build import summary as graph_summary
    from eventswarm.metrics import recovery, trips
    from eventswarm.model import equations
    from eventswarm.rundir.files import load_run
    from eventswarm.space.arena import Arena


def __getattr__(name: str) -> Any:
    if name in _ANALYSIS:
        module, attribute = _ANALYSIS[name]
        loaded = importlib.import_module(module)
        return loaded if attribute is None else getattr(loaded, attribute)
    if name in _CONTROLLERS:
        return getattr(importlib.import_module("eventswarm.controllers"), name)
    if name in __all__:
        return getattr(importlib.import_module("eventswarm.api"), name)
    raise AttributeError(f"module 'eventswarm' has no attribute {name!r}")


def __dir__() -> list[str]:
    # The public names only, not this module's helpers (importlib, Any, ...).
    return sorted([*__all__, "__version__"])
