"""Figures of a sweep: the mean and spread over seeds of metrics against a grid key.

:func:`plot_study` reads ``DIR/results.parquet`` (and the plot defaults of
``DIR/study.toml``), groups the runs that succeeded by their grid values, and
draws per group the mean of each metric with a band (or bars) of one standard
deviation over seeds, and each run as a faint dot. It also writes the plotted
means and spreads as a CSV file beside the figure.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from eventswarm.studies.study import StudyError

__all__ = ["plot_study", "summarise"]

#: Columns of the results table that are neither grid keys nor metrics.
_BOOKKEEPING = ("grid", "seed", "status", "error", "run_dir")


def _study_table(directory: Path) -> tuple[pd.DataFrame, dict[str, Any], list[str]]:
    path = directory / "results.parquet"
    if not path.exists():
        raise StudyError(
            f"{directory}: no results.parquet; run eventswarm sweep --out {directory} first"
        )
    table = pd.read_parquet(path)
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
        The figure file; default ``DIR/<y>-vs-<x>.<fmt>``.
    fmt : {"png", "svg"}
        Its format when ``out`` is not given.
    table : str or Path, optional
        The CSV file of the plotted means and spreads; default: beside the
        figure, with the suffix ``.csv``.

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
    cols = sorted(ok[col].dropna().unique()) if col else [None]
    # One row of panels per metric and one column per value of --col; without
    # --col the metrics' panels wrap into two columns.
    if col is None:
        ncols = min(2, len(ys))
        nrows = math.ceil(len(ys) / ncols)
        place = {(i, 0): divmod(i, ncols) for i in range(len(ys))}
    else:
        nrows, ncols = len(ys), len(cols)
        place = {(i, j): (i, j) for i in range(len(ys)) for j in range(len(cols))}
    fig = Figure(figsize=(4.8 * ncols, 3.4 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[len(place) :]:
        ax.set_visible(False)
    hues = sorted(ok[hue].dropna().unique()) if hue else [None]
    for j, cval in enumerate(cols):
        part = summary if col is None else summary[summary[col] == cval]
        runs = ok if col is None else ok[ok[col] == cval]
        for i, y in enumerate(ys):
            ax = axes[place[i, j]]
            for k, hval in enumerate(hues):
                colour = f"C{k}"
                s = part if hue is None else part[part[hue] == hval]
                r = runs if hue is None else runs[runs[hue] == hval]
                if x_is_key:
                    s = s.sort_values(x)
                    xs = s[x]
                    ax.plot(
                        xs,
                        s[f"{y}.mean"],
                        "o-",
                        color=colour,
                        label=None if hval is None else str(hval),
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
                        label=None if hval is None else str(hval),
                    )
                ax.scatter(r[x], pd.to_numeric(r[y], errors="coerce"), s=8, color=colour, alpha=0.3)
            ax.set_ylabel(y)
            ax.set_xlabel(x)
            if i == 0 and col is not None:
                ax.set_title(f"{col} = {cval}")
            if hue is not None and i == 0 and j == 0:
                ax.legend(title=hue, fontsize="small")
    seeds = results["seed"].nunique()
    fig.suptitle(f"{directory.name}: mean ± 1 SD over {seeds} seeds per point", fontsize="medium")
    fig.tight_layout()
    figure = Path(out) if out else directory / f"{ys[0]}-vs-{x}.{fmt}"
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=110)
    csv = Path(table) if table else figure.with_suffix(".csv")
    csv.parent.mkdir(parents=True, exist_ok=True)
    summary.to_csv(csv, index=False)
    return figure, csv
