"""Running a shipped study for an analysis script, and the median [IQR] it prints.

:func:`sweep_shipped` runs ``scenarios/<name>`` through :func:`eventswarm.sweep`
(a run already in the output directory is not run again), with a progress bar on a
terminal, and returns the rows of its ``results.parquet`` that succeeded; :func:`spread`
formats a column over seeds.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

import eventswarm as es

ROOT = Path(__file__).resolve().parent.parent

__all__ = ["ROOT", "spread", "sweep_shipped"]


def sweep_shipped(
    name: str,
    out: Path,
    workers: int | None = None,
    snapshots: bool = False,
    seeds: int | Sequence[int] | None = None,
    overrides: Sequence[str] = (),
) -> pd.DataFrame:
    """Sweep the shipped study ``name`` into ``out``; return the rows of the runs that succeeded.

    ``seeds`` replaces the study's own (a count or a list, as in :func:`eventswarm.sweep`);
    ``overrides`` (``KEY=VALUE``) apply after the study's own ``set``.
    Failed runs are left out, with one line on stderr that says how many.
    """
    try:
        table = es.sweep(
            ROOT / "scenarios" / name,
            seeds=seeds,
            out=out,
            overrides=overrides,
            workers=workers,
            snapshots=snapshots,
            progress=None,
        )
    except es.RunsFailedError as err:
        print(
            f"{name}: {err.failed} of {err.total} runs failed; they are left out", file=sys.stderr
        )
        table = err.table
    return table[table.status == "ok"].reset_index(drop=True)


def spread(values: pd.Series, digits: int = 1) -> str:
    """Median [25th, 75th percentile] of ``values``; "(k/n)" when only k of n have a value."""
    v = values.dropna()
    if v.empty:
        return "none"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    text = f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"
    return text if len(v) == len(values) else f"{text} ({len(v)}/{len(values)})"
