"""The curated public API: what a script or a notebook calls.

Everything here is re-exported by :mod:`eventswarm` itself::

    import eventswarm as es

    scenario, warnings = es.load_scenario("paper-obstacle", ["swarm.n=61"])
    result = es.simulate(scenario, seed=1)
    table = es.sweep("paper-open", grid={"swarm.n": [25, 49]}, seeds=2, out="runs/n")

The command line (:mod:`eventswarm.cli`) is a thin layer over the same calls.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import load_scenario
from eventswarm.run import RunResult, read_run, simulate, write_run
from eventswarm.studies.study import (
    StudyError,
    expand,
    is_study_file,
    resolve_study,
    study_from_grid,
)
from eventswarm.studies.sweep import dask_executor, local_executor, results_table
from eventswarm.studies.sweep import sweep as _sweep

__all__ = ["RunResult", "Scenario", "load_scenario", "read_run", "simulate", "sweep", "write_run"]


def sweep(
    scenario: str | Path,
    grid: Mapping[str, Sequence[Any]] | None = None,
    seeds: int | Sequence[int] | None = None,
    out: str | Path = "runs/sweep",
    overrides: Sequence[str] = (),
    workers: int | None = None,
    scheduler: str | None = None,
    snapshots: bool = False,
) -> pd.DataFrame:
    """Run a scenario over a grid of values and seeds; return the results table.

    The same study as ``eventswarm sweep SCENARIO --grid KEY=V1,V2 ... --seeds
    SEEDS --set KEY=VALUE ... --out OUT``: one run directory per run in
    ``OUT/runs``, resumable (a second call runs only what is missing), and
    the same results whatever the worker count or executor.

    Parameters
    ----------
    scenario : str or Path
        A scenario file, the name of a built-in scenario, or a study file
        (``scenarios/paper-study.toml``: its own grids and seeds).
    grid : mapping, optional
        Dotted scenario keys to the values they take; the study is the
        product of the keys (not with a study file).
    seeds : int or sequence of int, optional
        How many seeds (0 … seeds − 1), or the seeds themselves; by default
        one seed, or a study file's own.
    out : str or Path
        The study directory.
    overrides : sequence of str
        ``KEY=VALUE`` overrides applied to every run.
    workers : int, optional
        Local worker processes (default: every core).
    scheduler : str, optional
        The address of a Dask scheduler to run on instead.
    snapshots : bool
        Keep ``snapshots.npz`` in every run directory.

    Returns
    -------
    pandas.DataFrame
        ``OUT/results.parquet``: a row per run, its grid values, seed, status
        and every key of ``metrics.json``.
    """
    spec: str | int | None
    if seeds is None or isinstance(seeds, int):
        spec = seeds
    else:
        spec = ",".join(str(int(s)) for s in seeds)
    if is_study_file(scenario):
        if grid:
            raise StudyError(
                "grid: cannot be combined with a study file; edit its [[study.grid]] tables"
            )
        study, runs, _ = resolve_study(scenario, (), spec, overrides)
    else:
        study = study_from_grid(scenario, grid or {}, 1 if spec is None else spec, overrides)
        runs, _ = expand(study)
    executor = dask_executor(scheduler) if scheduler else local_executor(workers)
    _sweep(study, runs, out, executor, snapshots=snapshots)
    return results_table(runs, out)
