"""Running a shipped study for an analysis script, and the median [IQR] it prints.

:func:`sweep_shipped` runs ``scenarios/<name>`` through :func:`eventswarm.studies.sweep.sweep`
(a run already in the output directory is not run again), with a progress bar on a
terminal, and returns the rows of its ``results.parquet`` that succeeded; :func:`spread`
formats a column over seeds.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from eventswarm.studies.runs import expand
from eventswarm.studies.study import load_study
from eventswarm.studies.sweep import local_executor, sweep

ROOT = Path(__file__).resolve().parent.parent

__all__ = ["sweep_shipped", "spread"]


def sweep_shipped(name: str, out: Path, workers: int, snapshots: bool = False) -> pd.DataFrame:
    """Sweep the shipped study ``name`` into ``out``; return the rows of the runs that succeeded.

    Failed or missing runs are left out, with one line on stderr that says how many.
    """
    study = load_study(ROOT / "scenarios" / name)
    runs, _ = expand(study)
    bar: Any = None
    on_start: Callable[[int, int], None] | None = None
    progress: Callable[[str, str], None] | None = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        def on_start(total: int, todo: int) -> None:
            nonlocal bar
            bar = tqdm(total=todo, unit="run", desc=name)

        def progress(run_id: str, status: str) -> None:
            bar.update()

    summ = sweep(
        study,
        runs,
        out,
        executor=local_executor(workers),
        snapshots=snapshots,
        progress=progress,
        on_start=on_start,
    )
    if bar is not None:
        bar.close()
    df = pd.read_parquet(summ.table)
    failed = df[df.status != "ok"]
    if len(failed) or len(df) != len(runs):
        print(
            f"{name}: {len(failed)} failed runs, {len(runs) - len(df)} missing; they are left out",
            file=sys.stderr,
        )
    return df[df.status == "ok"].reset_index(drop=True)


def spread(values: pd.Series, digits: int = 1) -> str:
    """Median [25th, 75th percentile] of ``values``; "(k/n)" when only k of n have a value."""
    v = values.dropna()
    if v.empty:
        return "none"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    text = f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"
    return text if len(v) == len(values) else f"{text} ({len(v)}/{len(values)})"
