"""The results table of a sweep, and what makes one of its run directories complete.

:func:`results_table` rebuilds the table from the run directories of
``DIR/runs``, leaving out those :func:`incomplete` finds wanting;
:func:`write_results` writes it as ``DIR/results.parquet``.
"""

from __future__ import annotations

import json
import os
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from eventswarm.rundir.manifest import problem, run_identity
from eventswarm.studies.study import Run, flatten

__all__ = [
    "TMP",
    "WALL_COLUMNS",
    "identity",
    "incomplete",
    "results_table",
    "run_status",
    "write_results",
]


#: Columns of the results table that differ between two sweeps of the same study.
WALL_COLUMNS = ("sim.wall_s",)


#: Prefix of a file of a sweep directory (study.toml, results.parquet) while it is written.
TMP = ".tmp-"


def identity(run: Run) -> dict[str, Any]:
    """Return the identity the manifest of ``run``'s directory records."""
    return run_identity(run.config, run.seed, run.run_id)


#: Files an ``ok`` run directory of a sweep holds, besides ``config.toml`` and ``sweep.json``.
_OK_FILES = ("metrics.json", "timeseries.parquet", "trips.parquet", "robots.parquet")


def incomplete(run_dir: Path, run: Run) -> str | None:
    """Say why ``run_dir`` is not a complete run directory of ``run``, or ``None``.

    Complete: its manifest is whole and names ``run`` (:func:`eventswarm.rundir.manifest.problem`),
    and its ``sweep.json`` does too; an ``ok`` run has its metrics as a table.
    A directory without a manifest (of a version before manifests, or cut
    short) cannot be verified and is redone.
    """
    why = problem(run_dir, expect=identity(run))
    if why is not None:
        return why
    try:
        record = json.loads((run_dir / "sweep.json").read_text(encoding="utf-8"))
        if not isinstance(record, dict):
            return "sweep.json holds no table"
        if record.get("run_id") != run.run_id or record.get("seed") != run.seed:
            return f"its sweep.json names run {record.get('run_id')!r}, seed {record.get('seed')!r}"
        if record.get("status") == "failed":
            return None
        if record.get("status") != "ok":
            return f"sweep.json: status {record.get('status')!r}"
        missing = [name for name in _OK_FILES if not (run_dir / name).is_file()]
        if missing:
            return f"{missing[0]} is missing"
        if not isinstance(_metrics(run_dir), dict):
            return "metrics.json holds no table"
    except (OSError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def _metrics(run_dir: Path) -> Any:
    return json.loads((run_dir / "metrics.json").read_text(encoding="utf-8"))


def run_status(run_dir: Path) -> str | None:
    """Return the ``status`` of ``run_dir``'s ``sweep.json`` (``ok``, ``failed``), or None if unreadable."""
    try:
        return str(json.loads((run_dir / "sweep.json").read_text(encoding="utf-8"))["status"])
    except (OSError, ValueError, KeyError):
        return None


def _cell(value: Any) -> Any:
    # Lists (nest.center, obstacles) do not fit a typed column: keep them as JSON text.
    if isinstance(value, list | dict):
        return json.dumps(value)
    return value


def results_table(runs: Sequence[Run], out: str | Path) -> pd.DataFrame:
    """Rebuild the results table of the runs found in ``out/runs`` from their directories.

    One row per run directory of ``runs`` that exists, in the order of
    ``runs``: a column per grid key (its value read from the run's
    ``config.toml``; ``scenario`` is the scenario's name), ``grid`` (the label
    of its grid), ``seed``, ``status`` (``ok`` / ``failed``), ``error``,
    ``run_dir`` (relative to ``out``) and every key of ``metrics.json``.
    Incomplete run directories (see :func:`eventswarm.rundir.manifest.problem`) are left out.
    """
    out = Path(out)
    keys: list[str] = []
    for r in runs:
        keys += [k for k in r.point if k not in keys]
    rows = []
    for r in runs:
        run_dir = out / "runs" / r.run_id
        if not (run_dir.exists() or run_dir.is_symlink()) or incomplete(run_dir, r) is not None:
            continue
        try:
            record = json.loads((run_dir / "sweep.json").read_text(encoding="utf-8"))
            config = flatten(tomllib.loads((run_dir / "config.toml").read_text(encoding="utf-8")))
            metrics = _metrics(run_dir) if record["status"] == "ok" else {}
        except (OSError, ValueError, KeyError):
            continue
        config["scenario"] = config.get("name")
        row: dict[str, Any] = {k: _cell(config.get(k)) for k in keys}
        row.update(
            grid=record["grid"],
            seed=record["seed"],
            status=record["status"],
            error=record["error"],
            run_dir=f"runs/{r.run_id}",
        )
        for k, v in metrics.items():
            row.setdefault(k, v)
        rows.append(row)
    return pd.DataFrame(rows)


def write_results(runs: Sequence[Run], out: str | Path) -> Path:
    """Rebuild ``out/results.parquet`` from the run directories and return its path."""
    out = Path(out)
    table = results_table(runs, out)
    path = out / "results.parquet"
    tmp = out / f"{TMP}results.parquet"
    table.to_parquet(tmp, index=False)
    os.replace(tmp, path)
    return path
