"""A figure of one run: columns of its ``timeseries.parquet`` against time, one panel each."""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.figure import Figure

from eventswarm.config.labels import axis_label
from eventswarm.figures.study import read_parquet
from eventswarm.studies.study import StudyError

__all__ = ["plot_timeseries"]


def plot_timeseries(
    run_dir: str | Path,
    ys: list[str] | None = None,
    out: str | Path | None = None,
    fmt: str = "png",
    table: str | Path | None = None,
) -> tuple[Path, Path]:
    """Draw columns of a run's ``timeseries.parquet`` against time, one panel each.

    Parameters
    ----------
    run_dir : str or Path
        A run directory (``eventswarm run --out``).
    ys : list of str, optional
        Columns (``docs/outputs.md``); a dotted name stands for the column
        with underscores (``entropy.normalised`` for ``entropy_normalised``).
        Default: ``round_trips``, ``beacons`` and ``entropy_normalised``.
    out : str or Path, optional
        The figure file; default ``RUN_DIR/<y1>+<y2>...-vs-t.<fmt>``.
    fmt : {"png", "svg"}
        Its format when ``out`` is not given.
    table : str or Path, optional
        CSV of the plotted columns; default beside the figure.

    Returns
    -------
    figure, table : Path

    Raises
    ------
    StudyError
        If the directory has no time series, is not a run directory or is
        damaged (:func:`eventswarm.rundir.files.check_run_dir`), or a column
        is not in it.
    """
    from eventswarm.rundir.files import RunInputError, check_run_dir

    run_dir = Path(run_dir)
    path = run_dir / "timeseries.parquet"
    if not path.exists():
        raise StudyError(f"{run_dir}: no timeseries.parquet; not a run directory")
    try:
        check_run_dir(run_dir)
    except RunInputError as exc:
        raise StudyError(str(exc)) from None
    series = read_parquet(path)
    if "t" not in series:
        raise StudyError(f"{path}: not a run's time series (no column t)")
    try:
        m = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8"))
        title = f"{m['scenario']}, N = {m['n']}, seed {m['seed']}"
    except (OSError, ValueError, KeyError, TypeError):
        raise StudyError(f"{run_dir}/metrics.json: not a run's metrics (unreadable)") from None
    columns = []
    for y in ys or ["round_trips", "beacons", "entropy_normalised"]:
        name = y if y in series else y.replace(".", "_")
        if name not in series or name == "t":
            known = ", ".join(c for c in series.columns if c != "t")
            raise StudyError(f"--y {y}: not a column of {path} (columns: {known})")
        columns.append(name)
    fig = Figure(figsize=(6.4, 2.4 * len(columns) + 0.6))
    axes = fig.subplots(len(columns), 1, sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], columns, strict=True):
        ax.plot(series["t"], series[name], color="C0")
        ax.set_ylabel(axis_label(name))
    axes[-1, 0].set_xlabel(axis_label("t"))
    fig.suptitle(title, fontsize="medium")
    fig.tight_layout()
    figure = Path(out) if out else run_dir / f"{'+'.join(columns)}-vs-t.{fmt}"
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=110)
    csv = Path(table) if table else figure.with_suffix(".csv")
    csv.parent.mkdir(parents=True, exist_ok=True)
    series[["t", *columns]].to_csv(csv, index=False)
    return figure, csv
