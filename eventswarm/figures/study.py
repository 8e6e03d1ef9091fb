"""Figures of a sweep: the mean and spread over seeds of metrics against a grid key.

:func:`plot_study` reads ``DIR/results.parquet`` (and the plot defaults of
``DIR/study.toml``), groups the runs that succeeded by their grid values, and
draws per group the mean of each metric with a band (or bars) of one standard
deviation over seeds, and each run as a faint dot. It also writes the plotted
means and spreads as a CSV file beside the figure. A grid key whose values are
not numbers (policies, scenarios, fault tables) is drawn as categories, with
the short labels of :func:`eventswarm.config.labels.value_label`; axes carry the
names and units of :data:`eventswarm.config.labels.LABELS`.

:func:`plot_timeseries` draws columns of one run's ``timeseries.parquet``
against time.
"""

from __future__ import annotations

import json
import math
import textwrap
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from eventswarm.config.labels import axis_label, value_label
from eventswarm.studies.study import StudyError

__all__ = ["plot_study", "plot_timeseries", "summarise"]

#: Columns of the results table that are neither grid keys nor metrics.
_BOOKKEEPING = ("grid", "seed", "status", "error", "run_dir")


def _study_table(directory: Path) -> tuple[pd.DataFrame, dict[str, Any], list[str]]:
    path = directory / "results.parquet"
    if not path.exists():
        raise StudyError(
            f"{directory}: no results.parquet; run eventswarm sweep --out {directory} first"
        )
    table = _read_parquet(path)
    lacking = [c for c in ("seed", "status") if c not in table.columns]
    if lacking:
        raise StudyError(f"{path}: not a sweep's results table (no column {', '.join(lacking)})")
    try:
        study = tomllib.loads((directory / "study.toml").read_text(encoding="utf-8"))["study"]
    except (OSError, ValueError, KeyError):
        raise StudyError(f"{directory}: no readable study.toml") from None
    keys: list[str] = []
    if len(study.get("scenario", [])) > 1:
        keys.append("scenario")
    for grid in study.get("grid", []):
        keys += [k for k in grid if k != "label" and k not in keys]
    return table, dict(study.get("plot", {})), keys


def _read_parquet(path: Path) -> pd.DataFrame:
    """Read a Parquet file of a sweep or a run; a file that is not one is a one-line error."""
    try:
        return pd.read_parquet(path)
    except Exception as exc:  # a garbled file raises whatever pyarrow raises
        text = " ".join(str(exc).split())[:160]
        raise StudyError(f"{path}: cannot read it ({type(exc).__name__}: {text})") from None


def _varying(table: pd.DataFrame, keys: list[str]) -> list[str]:
    return [k for k in keys if k in table and table[k].nunique(dropna=True) > 1]


def summarise(table: pd.DataFrame, by: list[str], columns: list[str]) -> pd.DataFrame:
    """Mean, standard deviation and count over seeds of ``columns``, per group of ``by``.

    Runs whose status is not ``ok`` are left out; a metric that is undefined
    in a run (``null``, e.g. no round trip) is left out of that metric only.

    Returns
    -------
    pandas.DataFrame
        One row per group, columns ``<by...>``, ``runs``, and ``<c>.mean``,
        ``<c>.std``, ``<c>.count`` for each of ``columns``.
    """
    ok = table[table["status"] == "ok"]
    groups = ok.groupby(by, sort=True, dropna=False) if by else [((), ok)]
    rows = []
    for name, part in groups:
        name = name if isinstance(name, tuple) else (name,)
        row: dict[str, Any] = dict(zip(by, name, strict=True))
        row["runs"] = len(part)
        for c in columns:
            values = pd.to_numeric(part[c], errors="coerce").dropna()
            row[f"{c}.mean"] = values.mean() if len(values) else math.nan
            row[f"{c}.std"] = values.std(ddof=1) if len(values) > 1 else math.nan
            row[f"{c}.count"] = len(values)
        rows.append(row)
    return pd.DataFrame(rows)


def plot_study(
    directory: str | Path,
    x: str | None = None,
    ys: list[str] | None = None,
    hue: str | None = None,
    col: str | None = None,
    out: str | Path | None = None,
    fmt: str = "png",
    table: str | Path | None = None,
    report: Callable[[str], None] | None = None,
) -> tuple[Path, Path]:
    """Draw metrics of the sweep in ``directory`` against a grid key.

    Parameters
    ----------
    directory : str or Path
        A sweep directory (``eventswarm sweep --out``).
    x : str, optional
        Column on the x axis: a grid key (the runs of a group share its
        value) or a metric (its mean over the group, with a bar of its spread).
        Default: the study file's ``[study.plot] x``, else the first grid key
        that takes more than one value.
    ys : list of str, optional
        Metrics, one panel row each. Default: ``[study.plot] y``, else
        ``navigation_delay.foragers``.
    hue : str, optional
        One series per value of this column. Default: ``[study.plot] hue``;
        for a study without a ``[study.plot]`` table, ``grid`` when the study
        has several grids, else the next varying grid key.
    col : str, optional
        One panel column per value of this column. Default: ``[study.plot] col``;
        without a ``[study.plot]`` table, a varying grid key that is left.
    out : str or Path, optional
        The figure file; default ``DIR/<y1>+<y2>...-vs-<x>.<fmt>``, every
        metric in the name.
    fmt : {"png", "svg"}
        Its format when ``out`` is not given.
    table : str or Path, optional
        The CSV file of the plotted means and spreads; default: beside the
        figure, with the suffix ``.csv``.
    report : callable, optional
        Called with one line per metric that has no value (``null``) in some
        runs, naming the grid points and how many of their runs: those runs
        are not drawn, and a categorical axis says so under each point.

    Returns
    -------
    figure : Path
    table : Path
        The CSV file of the plotted means and spreads.

    Raises
    ------
    StudyError
        If the directory holds no sweep, or a column is not in its table.
    """
    directory = Path(directory)
    results, defaults, keys = _study_table(directory)
    varying = _varying(results, keys)
    several_grids = results["grid"].nunique() > 1 if "grid" in results else False
    if defaults:
        # A study that states its plot gets exactly that, unless overridden.
        x = x or defaults.get("x")
        hue = hue or defaults.get("hue")
        col = col or defaults.get("col")
    x = x or (varying[0] if varying else None)
    if x is None:
        raise StudyError(f"{directory}: no grid key takes more than one value; give --x")
    y_default = defaults.get("y", ["navigation_delay.foragers"])
    ys = ys or ([y_default] if isinstance(y_default, str) else list(y_default))
    if not defaults:
        left = [k for k in varying if k != x]
        if hue is None:
            hue = "grid" if several_grids else (left[0] if left else None)
        left = [k for k in left if k != hue]
        if col is None:
            col = left[0] if left else None
    for name, what in [(x, "--x"), *((y, "--y") for y in ys), (hue, "--hue"), (col, "--col")]:
        if name is not None and name not in results:
            known = ", ".join(c for c in results.columns if c not in _BOOKKEEPING[2:])
            raise StudyError(
                f"{what} {name}: not a column of {directory}/results.parquet (columns: {known})"
            )
    x_is_key = x in keys or x in ("seed", "grid")
    # Group by every grid key that varies, so a metric on x is averaged over seeds only.
    by = list(dict.fromkeys([k for k in (col, hue) if k] + varying + ([x] if x_is_key else [])))
    if several_grids and "grid" not in by:
        by.insert(0, "grid")
    columns = list(dict.fromkeys(([] if x_is_key else [x]) + ys))
    summary = summarise(results, by, columns)

    ok = results[results["status"] == "ok"]
    # Grid values that are lists or tables (faults, nest.center) are JSON text in the table:
    # figures and the CSV show their short labels instead.
    names = {
        c: _value_names(results[c])
        for c in dict.fromkeys([x, hue, col])
        if c in keys and not _numeric(results[c])
    }
    categorical = x_is_key and not _numeric(ok[x])
    order = list(dict.fromkeys(ok[x].dropna())) if categorical else []
    cols = _ordered(ok[col]) if col else [None]
    # One row of panels per metric and one column per value of --col; without
    # --col the metrics' panels wrap into two columns.
    if col is None:
        ncols = min(2, len(ys))
        nrows = math.ceil(len(ys) / ncols)
        place = {(i, 0): divmod(i, ncols) for i in range(len(ys))}
    else:
        nrows, ncols = len(ys), len(cols)
        place = {(i, j): (i, j) for i in range(len(ys)) for j in range(len(cols))}
    # Room for the tick labels of the categories: about an inch each.
    most = max((ok.loc[ok[col] == c, x].nunique() if col else len(order)) for c in cols)
    width = max(4.8, 1.05 * most + 0.8) if categorical else 4.8
    fig = Figure(figsize=(width * ncols, 3.4 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[len(place) :]:
        ax.set_visible(False)
    hues = _ordered(ok[hue]) if hue else [None]
    for j, cval in enumerate(cols):
        part = summary if col is None else summary[summary[col] == cval]
        runs = ok if col is None else ok[ok[col] == cval]
        # A categorical axis shows the categories of its own panel, in the study's order.
        cats = [c for c in order if c in set(runs[x])] if categorical else []
        where = {c: float(k) for k, c in enumerate(cats)}
        for i, y in enumerate(ys):
            ax = axes[place[i, j]]
            # A point of fewer runs than the panel's fullest is drawn hollow and says so.
            full, fewer = int(part[f"{y}.count"].max()) if len(part) else 0, False
            for k, hval in enumerate(hues):
                colour = f"C{k}"
                s = part if hue is None else part[part[hue] == hval]
                r = runs if hue is None else runs[runs[hue] == hval]
                label = None if hval is None else names.get(hue or "", {}).get(hval, str(hval))
                if categorical:
                    # Categories, not a scale: markers and bars, no line joining them;
                    # the series of --hue side by side.
                    shift = 0.0 if hue is None else 0.25 * (k - (len(hues) - 1) / 2) / len(hues)
                    s = s[s[x].isin(list(where))]
                    xs = s[x].map(where) + shift
                    ax.errorbar(
                        xs,
                        s[f"{y}.mean"],
                        yerr=s[f"{y}.std"],
                        fmt="o",
                        color=colour,
                        capsize=3,
                        label=label,
                    )
                    fewer |= _mark_fewer(ax, xs, s[f"{y}.mean"], s[f"{y}.count"], full, colour)
                    ax.scatter(
                        r[x].map(where) + shift,
                        pd.to_numeric(r[y], errors="coerce"),
                        s=8,
                        color=colour,
                        alpha=0.3,
                    )
                    continue
                if x_is_key:
                    s = s.sort_values(x)
                    xs = s[x]
                    ax.plot(xs, s[f"{y}.mean"], "o-", color=colour, label=label)
                    fewer |= _mark_fewer(
                        ax, xs, s[f"{y}.mean"], s[f"{y}.count"], full, colour, note=True
                    )
                    ax.fill_between(
                        xs,
                        s[f"{y}.mean"] - s[f"{y}.std"],
                        s[f"{y}.mean"] + s[f"{y}.std"],
                        color=colour,
                        alpha=0.2,
                        linewidth=0,
                    )
                else:
                    s = s.sort_values(f"{x}.mean")
                    ax.errorbar(
                        s[f"{x}.mean"],
                        s[f"{y}.mean"],
                        xerr=s[f"{x}.std"],
                        yerr=s[f"{y}.std"],
                        fmt="o-",
                        color=colour,
                        capsize=2,
                        label=label,
                    )
                    fewer |= _mark_fewer(
                        ax, s[f"{x}.mean"], s[f"{y}.mean"], s[f"{y}.count"], full, colour, note=True
                    )
                ax.scatter(r[x], pd.to_numeric(r[y], errors="coerce"), s=8, color=colour, alpha=0.3)
            if categorical:
                ax.set_xticks(
                    list(where.values()),
                    [_tick(names.get(x, {}).get(c, str(c))) for c in cats],
                    fontsize="small",
                )
                ax.set_xlim(-0.6, len(cats) - 0.4)
                _mark_missing(ax, part, x, y, where, full)
            else:
                lost = int((part["runs"] - part[f"{y}.count"]).sum())
                if lost:
                    ax.text(
                        1.0,
                        1.01,
                        f"{lost} of {int(part['runs'].sum())} runs without a value, not drawn",
                        transform=ax.transAxes,
                        ha="right",
                        va="bottom",
                        fontsize="x-small",
                        color="0.35",
                    )
            ax.set_ylabel(axis_label(y))
            ax.set_xlabel(axis_label(x))
            if i == 0 and col is not None:
                ax.set_title(f"{axis_label(col)} = {names.get(col, {}).get(cval, cval)}")
            if fewer:
                ax.plot(
                    [], [], "o", mfc="white", mec="0.3", label=f"mean of fewer than {full} runs"
                )
            if fewer or (hue is not None and i == 0 and j == 0):
                ax.legend(title=axis_label(hue) if hue else None, fontsize="small")
    missing = _missing(summary, by, ys, names)
    if report is not None:
        for line in missing:
            report(line)
    seeds = results["seed"].nunique()
    fig.suptitle(f"{directory.name}: mean ± 1 SD over {seeds} seeds per point", fontsize="medium")
    fig.tight_layout()
    # Every metric in the name: a second plot with other --y keys does not overwrite this one.
    figure = Path(out) if out else directory / f"{'+'.join(ys)}-vs-{x}.{fmt}"
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=110)
    csv = Path(table) if table else figure.with_suffix(".csv")
    csv.parent.mkdir(parents=True, exist_ok=True)
    for c, mapping in names.items():
        if c in summary:
            summary[c] = summary[c].map(lambda v, m=mapping: m.get(v, v))
    summary.to_csv(csv, index=False)
    return figure, csv


def _tick(label: str) -> str:
    """Break a category's label into lines of about 12 characters (a fault's time on its own)."""
    return textwrap.fill(label.replace("@", " @"), 12, break_long_words=False)


def _numeric(column: pd.Series) -> bool:
    """Whether a grid column is a numeric scale (not text, lists, tables or booleans)."""
    return bool(pd.api.types.is_numeric_dtype(column) and not pd.api.types.is_bool_dtype(column))


def _ordered(column: pd.Series) -> list[Any]:
    """Return the distinct values of a column: sorted if numeric, else in the study's order."""
    values = list(dict.fromkeys(column.dropna()))
    return sorted(values) if _numeric(column) else values


def _value_names(column: pd.Series) -> dict[Any, str]:
    """Return short labels of the values of a grid column (eventswarm.config.labels.value_label), unique."""
    out: dict[Any, str] = {}
    for v in dict.fromkeys(column.dropna()):
        text = v
        if isinstance(v, str) and v[:1] in "[{":
            try:
                text = json.loads(v)
            except ValueError:
                pass
        name = value_label(text)
        while name in out.values():
            name += "'"
        out[v] = name
    return out


def _missing(
    summary: pd.DataFrame, by: list[str], ys: list[str], names: dict[str, dict[Any, str]]
) -> list[str]:
    """Return one line per metric that has no value in some runs, naming the points."""
    lines = []
    for y in ys:
        gaps = summary[summary[f"{y}.count"] < summary["runs"]]
        if gaps.empty:
            continue
        where = []
        # As objects, a row keeps each column's type: swarm.n=49, not 49.0 (iterrows upcasts).
        for _, row in gaps.astype(object).iterrows():
            point = ", ".join(f"{k}={names.get(k, {}).get(row[k], row[k])}" for k in by)
            runs = int(row["runs"])
            where.append(f"{point or 'all'} ({runs - int(row[f'{y}.count'])} of {runs})")
        lost = int((gaps["runs"] - gaps[f"{y}.count"]).sum())
        lines.append(
            f"{y}: no value in {lost} of {int(summary['runs'].sum())} runs, "
            f"not drawn: {'; '.join(where)}"
        )
    return lines


def _mark_fewer(
    ax: Any,
    xs: pd.Series,
    means: pd.Series,
    counts: pd.Series,
    full: int,
    colour: str,
    note: bool = False,
) -> bool:
    """Draw hollow the means of fewer than ``full`` runs; with ``note``, write "k/n" beside them.

    Returns whether any point was marked. A mean of one run in three is no
    estimate like the others: drawn like them it may set the axis unnoticed.
    """
    few = (counts < full) & (counts > 0)
    if not few.any():
        return False
    ax.plot(xs[few], means[few], "o", mfc="white", mec=colour, mew=1.5, ls="none", zorder=5)
    if note:
        for px, py, c in zip(xs[few], means[few], counts[few], strict=True):
            ax.annotate(
                f"{int(c)}/{full}",
                (px, py),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize="x-small",
                color=colour,
            )
    return True


def _mark_missing(
    ax: Any, part: pd.DataFrame, x: str, y: str, where: dict[Any, float], full: int
) -> None:
    """Write "k/n runs" under a category whose mean of ``y`` is of k runs, fewer than ``full``."""
    for cat, pos in where.items():
        rows = part[part[x] == cat]
        count, runs = int(rows[f"{y}.count"].sum()), max(int(rows["runs"].sum()), full)
        if count < runs:
            text = "no value" if count == 0 else f"{count}/{runs} runs"
            ax.annotate(
                text,
                (pos, 0.02),
                xycoords=("data", "axes fraction"),
                ha="center",
                fontsize="x-small",
                color="0.35",
            )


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
    series = _read_parquet(path)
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
