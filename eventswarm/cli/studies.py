"""``eventswarm sweep`` and ``plot``: many runs of a study into a directory, and its figures."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from eventswarm.cli.common import deprecated, fail, progress_option, warn
from eventswarm.config.catalog import find_builtin
from eventswarm.config.scenario import load_scenario
from eventswarm.studies.lock import study_lock
from eventswarm.studies.study import Run, Study

__all__ = ["load_study_runs", "plot", "sweep"]


def load_study_runs(
    path: str,
    grids: Sequence[str],
    seeds: str | None,
    overrides: Sequence[str],
    compact: bool = False,
) -> tuple[Study, list[Run]]:
    """Resolve the study of ``eventswarm sweep`` and print its warnings."""
    from eventswarm.studies.runs import resolve_study

    st, runs, warnings = resolve_study(path, grids, seeds, overrides)
    warn(warnings, path, compact)
    return st, runs


@click.command()
@click.argument("study", metavar="SCENARIO", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), required=True, help="Sweep directory.")
@click.option(
    "--grid",
    "grids",
    multiple=True,
    metavar="KEY=V1,V2,...",
    help="Values of a key (repeatable: the product).",
)
@click.option(
    "--seeds",
    default=None,
    metavar="K|S1,S2,...",
    help="Seeds 0..K-1, or a list [1, or the study file's].",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a key in every run (repeatable).",
)
@click.option(
    "--workers",
    type=int,
    default=None,
    help="Local worker processes [every core].",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on the Dask cluster of this scheduler.",
)
@click.option(
    "--scheduler-file",
    default=None,
    metavar="PATH",
    type=click.Path(dir_okay=False),
    help="Run on the Dask cluster whose scheduler wrote this file (dask scheduler --scheduler-file).",
)
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=10.0,
    show_default=True,
    help="Seconds to reach the scheduler.",
)
@click.option(
    "--picture/--no-picture",
    "pictures",
    default=False,
    show_default=True,
    help="Draw final.png of every run (as run --picture does).",
)
@click.option(
    "--pictures/--no-pictures",
    "pictures_old",
    default=None,
    hidden=True,
    callback=lambda ctx, param, value: deprecated(value, "--pictures", "--picture"),
)
@click.option(
    "--snapshots/--no-snapshots",
    default=False,
    show_default=True,
    help="Write snapshots.npz of every run.",
)
@click.option("--retry-failed", is_flag=True, help="Run again the runs that failed before.")
@progress_option
def sweep(
    study: str,
    out: str,
    grids: tuple[str, ...],
    seeds: str | None,
    overrides: tuple[str, ...],
    workers: int | None,
    scheduler: str | None,
    scheduler_file: str | None,
    timeout: float,
    pictures: bool,
    pictures_old: bool | None,
    snapshots: bool,
    retry_failed: bool,
    progress: bool | None,
) -> None:
    """Run SCENARIO over a grid of values and seeds, or the study file SCENARIO, into --out."""
    pictures = pictures if pictures_old is None else pictures_old
    from tqdm import tqdm

    from eventswarm.figures.state import draw_final
    from eventswarm.studies.sweep import dask_executor, local_executor
    from eventswarm.studies.sweep import sweep as run_sweep

    if scheduler and scheduler_file:
        raise click.UsageError("give --scheduler ADDRESS or --scheduler-file PATH, not both")
    if not Path(study).exists() and find_builtin(study) is None:
        load_scenario(study)  # neither a file nor a built-in: its one line, with a did-you-mean
    st, runs = load_study_runs(study, grids, seeds, overrides, compact=True)
    if scheduler or scheduler_file:
        executor = dask_executor(scheduler, timeout, scheduler_file=scheduler_file)
    else:
        executor = local_executor(workers)
    show = sys.stderr.isatty() if progress is None else progress
    bars: list[Any] = []
    failed = 0

    def started(total: int, todo: int) -> None:
        # Runs done by an earlier sweep count as done; the time left is that of this one.
        bars.append(
            tqdm(
                total=total,
                initial=total - todo,
                unit="run",
                disable=not show,
                desc="sweep",
                leave=False,
            )
        )

    def finished(run_id: str, status: str) -> None:
        nonlocal failed
        failed += status == "failed"
        bars[0].set_postfix(failed=failed, refresh=False)
        bars[0].update()

    try:
        summary = run_sweep(
            st,
            runs,
            out,
            executor,
            pictures=draw_final if pictures else None,
            snapshots=snapshots,
            retry_failed=retry_failed,
            progress=finished,
            on_start=started,
            on_incomplete=lambda rid, why: click.echo(
                f"eventswarm: warning: {Path(out) / 'runs' / rid} is incomplete ({why}); running it again",
                err=True,
            ),
        )
    finally:
        for bar in bars:
            bar.close()
    click.echo(
        f"sweep: {summary.total} runs ({summary.skipped} already done, {summary.done} run now), "
        f"{summary.failed} failed; wrote {summary.table}"
    )
    if summary.failed:
        fail(
            f"{summary.failed} of {summary.total} runs failed (status and error in {summary.table})",
            status=1,
        )


@click.command()
@click.argument("directory", metavar="DIR", type=click.Path())
@click.option("--x", "x", default=None, metavar="KEY", help="Grid key (or metric) on the x axis.")
@click.option(
    "--y",
    "ys",
    multiple=True,
    metavar="METRIC",
    help="Metric on the y axis (repeatable: one panel each).",
)
@click.option("--hue", default=None, metavar="KEY", help="One series per value of this column.")
@click.option(
    "--col", default=None, metavar="KEY", help="One column of panels per value of this column."
)
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Figure file [DIR/<y1>+<y2>...-vs-<x>.png].",
)
@click.option(
    "--format", "fmt", type=click.Choice(["png", "svg"]), default="png", show_default=True
)
@click.option(
    "--table",
    type=click.Path(dir_okay=False),
    default=None,
    help="CSV of the plotted means [beside the figure].",
)
def plot(
    directory: str,
    x: str | None,
    ys: tuple[str, ...],
    hue: str | None,
    col: str | None,
    out: str | None,
    fmt: str,
    table: str | None,
) -> None:
    """Plot the mean and spread over seeds of metrics of the sweep in DIR, or a run's time series.

    DIR is a sweep directory (eventswarm sweep --out), or a run directory:
    then --y names columns of its timeseries.parquet, drawn against time.
    """
    from eventswarm.figures.study import plot_study
    from eventswarm.figures.timeseries import plot_timeseries

    if not Path(directory).is_dir():
        raise click.ClickException(
            f"{directory}: no such directory (plot takes a sweep directory or a run directory)"
        )
    if (Path(directory) / "timeseries.parquet").exists():
        for name, given in (("--x", x), ("--hue", hue), ("--col", col)):
            if given is not None:
                raise click.UsageError(f"{name}: a run directory is drawn against time only")
        fig, csv = plot_timeseries(directory, list(ys) or None, out=out, fmt=fmt, table=table)
    else:
        # A plot that writes into DIR (the default) is refused while a sweep uses DIR;
        # a directory that is no sweep's is only read (plot_study refuses it) and never locked.
        inside = (Path(directory) / "study.toml").is_file() and (
            out is None
            or any(
                Path(p).resolve().is_relative_to(Path(directory).resolve())
                for p in (out, table)
                if p
            )
        )
        with study_lock(directory, "eventswarm plot") if inside else contextlib.nullcontext():
            fig, csv = plot_study(
                directory,
                x=x,
                ys=list(ys) or None,
                hue=hue,
                col=col,
                out=out,
                fmt=fmt,
                table=table,
                report=lambda line: click.echo(f"eventswarm: note: {line}", err=True),
            )
    click.echo(f"wrote {fig} and {csv}")
