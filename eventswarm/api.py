"""The curated public API: what a script or a notebook calls.

Everything here is re-exported by :mod:`eventswarm` itself::

    import eventswarm as es

    scenario, warnings = es.load_scenario("paper-obstacle", ["swarm.n=61"])
    result = es.simulate(scenario, seed=1)
    table = es.sweep("paper-open", grid={"swarm.n": [25, 49]}, seeds=2, out="runs/n")

The command line (:mod:`eventswarm.cli`) is a thin layer over the same calls.

:data:`INACTIVE`, :data:`BEACON`, :data:`F1` and :data:`F2` are the state codes of a run's
trip log and snapshots (``result.snapshots["state"] == es.BEACON``), as ``docs/outputs.md``
lists them.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import load_scenario
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.run import simulate
from eventswarm.rundir.files import RunResult, read_run
from eventswarm.rundir.files import write_run as _write_run
from eventswarm.studies.results import results_table
from eventswarm.studies.runs import expand, resolve_study
from eventswarm.studies.study import StudyError, is_study_file, study_from_grid
from eventswarm.studies.sweep import (
    RunsFailedError,
    SweepError,
    check_workers,
    dask_executor,
    local_executor,
)
from eventswarm.studies.sweep import sweep as _sweep

__all__ = [
    "BEACON",
    "F1",
    "F2",
    "INACTIVE",
    "RunResult",
    "RunsFailedError",
    "Scenario",
    "load_scenario",
    "read_run",
    "simulate",
    "sweep",
    "write_run",
]


def write_run(
    result: RunResult, out: str | Path, picture: bool = True, snapshots: bool = True
) -> Path:
    """Write ``result`` as a run directory ``out`` (created if needed) and return its path.

    As ``eventswarm run`` writes it: every file of ``docs/outputs.md``, with
    ``final.png`` (:func:`eventswarm.figures.state.draw_final`) unless
    ``picture`` is false and ``snapshots.npz`` unless ``snapshots`` is false.
    The directory is written under a temporary name beside ``out``, ends with
    ``manifest.json``, and replaces ``out`` whole; only a run directory this
    package wrote is ever replaced (:func:`eventswarm.rundir.files.write_run`).
    A picture that cannot be drawn warns once
    (:class:`eventswarm.rundir.files.PictureWarning`) and the run is written
    without it.

    Raises
    ------
    eventswarm.rundir.swap.RunDirError
        If ``out`` exists and is not a run directory this package wrote, or
        cannot be written.
    """
    draw = None
    if picture:
        # Imported only to draw: writing a run without its picture needs no matplotlib.
        from eventswarm.figures.state import draw_final

        draw = draw_final
    return _write_run(result, out, picture=draw, snapshots=snapshots)


def sweep(
    scenario: str | Path,
    grid: Mapping[str, Sequence[Any]] | None = None,
    seeds: int | Sequence[int] | None = None,
    out: str | Path = "runs/sweep",
    overrides: Sequence[str] = (),
    workers: int | None = None,
    scheduler: str | None = None,
    snapshots: bool = False,
    scheduler_file: str | Path | None = None,
    progress: bool | None = False,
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
        How many seeds (an int K: 0 … K − 1), or the seeds themselves (a list:
        ``[3]`` is seed 3); by default one seed, or a study file's own.
    out : str or Path
        The study directory.
    overrides : sequence of str
        ``KEY=VALUE`` overrides applied to every run.
    workers : int, optional
        Local worker processes, >= 1 (default: every core).
    scheduler : str, optional
        The address of a Dask scheduler to run on instead.
    snapshots : bool
        Keep ``snapshots.npz`` in every run directory.
    scheduler_file : str or Path, optional
        Instead of ``scheduler``: the file a Dask scheduler wrote
        (``dask scheduler --scheduler-file PATH``).
    progress : bool or None
        Show a progress bar of the runs on standard error (``None``: when it
        is a terminal), as ``eventswarm sweep`` does; off by default.

    Returns
    -------
    pandas.DataFrame
        ``OUT/results.parquet``: a row per run, its grid values, seed, status
        and every key of ``metrics.json``.

    Raises
    ------
    StudyError
        On a bad study: an unknown key, seeds that are not a count or a list of
        integers from 0 to 2**63 − 1, too many runs.
    SweepError
        If the sweep cannot start: ``workers`` not >= 1, another study in
        ``out``, an unreachable scheduler.
    LockError
        If another sweep is running into ``out``.
    RunsFailedError
        If any run of the study failed (a :class:`SweepError`): its ``table``
        attribute is the results table, failed rows included.
    """
    if scheduler and scheduler_file:
        raise SweepError("give scheduler= or scheduler_file=, not both")
    check_workers(workers)  # before the study is expanded: a mistake costs nothing
    if is_study_file(scenario):
        if grid:
            raise StudyError(
                "grid: cannot be combined with a study file; edit its [[study.grid]] tables"
            )
        study, runs, _ = resolve_study(scenario, (), seeds, overrides)
    else:
        study = study_from_grid(scenario, grid or {}, 1 if seeds is None else seeds, overrides)
        runs, _ = expand(study)
    if scheduler or scheduler_file:
        executor = dask_executor(scheduler, scheduler_file=scheduler_file)
    else:
        executor = local_executor(workers)
    with _progress_bar(progress) as (on_start, finished):
        summary = _sweep(
            study, runs, out, executor, snapshots=snapshots, progress=finished, on_start=on_start
        )
    table = results_table(runs, out)
    if summary.failed:
        errors = table.loc[table["status"] == "failed", "error"]
        first = str(errors.iloc[0]) if len(errors) else "unknown"
        raise RunsFailedError(table, summary.failed, summary.total, first)
    return table


@contextmanager
def _progress_bar(
    show: bool | None,
) -> Iterator[tuple[Callable[[int, int], None], Callable[[str, str], None]]]:
    """Yield the ``on_start`` and ``progress`` callbacks of a sweep that draw a bar of its runs.

    Runs an earlier sweep did count as done, so the time left is that of this one.
    """
    from tqdm import tqdm

    bars: list[Any] = []
    failed = 0
    disable = not (sys.stderr.isatty() if show is None else show)

    def on_start(total: int, todo: int) -> None:
        bars.append(
            tqdm(total=total, initial=total - todo, unit="run", disable=disable, desc="sweep")
        )

    def finished(run_id: str, status: str) -> None:
        nonlocal failed
        failed += status == "failed"
        bars[0].set_postfix(failed=failed, refresh=False)
        bars[0].update()

    try:
        yield on_start, finished
    finally:
        for bar in bars:
            bar.close()
