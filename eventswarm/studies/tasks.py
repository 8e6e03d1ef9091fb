"""What a worker of a sweep does: simulate one run and return the files of its run directory.

:func:`run_task` runs in the worker processes (local or Dask): everything it
needs is in its :class:`~eventswarm.studies.study.Run`, and it touches no shared
file; :func:`failed_task` is the run directory of a run whose worker died.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import traceback
from pathlib import Path
from typing import Any

import tomli_w

from eventswarm.run import simulate
from eventswarm.rundir.files import Drawer, RunResult, write_run
from eventswarm.rundir.manifest import MANIFEST
from eventswarm.rundir.swap import remove_leftovers, temp_path
from eventswarm.studies.runs import scenario_of
from eventswarm.studies.study import Run

__all__ = ["TaskResult", "failed_task", "run_task"]


#: A finished task: run id, and the files of its run directory by name.
TaskResult = tuple[str, dict[str, bytes]]


def run_task(run: Run, pictures: Drawer | None = None, snapshots: bool = False) -> TaskResult:
    """Simulate one run and return the files of its run directory.

    Executed by the workers: everything it needs is in ``run`` (picklable),
    and it touches no shared file. A run that raises gives a directory with
    ``config.toml`` and a ``sweep.json`` of status ``failed`` holding the error.

    Parameters
    ----------
    run : Run
        The run.
    pictures : callable, optional
        Draws ``final.png`` (:data:`eventswarm.rundir.files.Drawer`); ``None``: no picture.
    snapshots : bool
        Write ``snapshots.npz``.

    Returns
    -------
    run_id : str
    files : dict of str to bytes
    """
    record: dict[str, Any] = {
        "run_id": run.run_id,
        "grid": run.grid,
        "point": run.point,
        "seed": run.seed,
        "status": "ok",
        "error": None,
    }
    # What workers killed on this host before they were done left behind.
    remove_leftovers(Path(tempfile.gettempdir()))
    try:
        files = _run_files(simulate(scenario_of(run), run.seed), pictures, snapshots)
    except Exception as exc:  # a failing run is a result, not the end of the sweep
        files = {"config.toml": tomli_w.dumps(run.config).encode()}
        record["status"] = "failed"
        record["error"] = f"{type(exc).__name__}: {exc}"
        record["traceback"] = traceback.format_exc()
    files["sweep.json"] = (json.dumps(record, indent=2) + "\n").encode()
    return run.run_id, files


def _run_files(result: RunResult, pictures: Drawer | None, snapshots: bool) -> dict[str, bytes]:
    """Return the files of ``result``'s run directory (but its manifest, which the sweep writes).

    They are written in a temporary directory made only now, after the run: a
    worker killed while it simulates (a Ctrl-C of the sweep stops its workers
    so) leaves nothing behind, and one killed while it writes leaves a
    directory that names it, which a later task removes (:func:`remove_leftovers`).
    """
    tmp = temp_path(Path(tempfile.gettempdir()) / "sweep-run")
    tmp.mkdir()
    try:
        out = write_run(result, tmp / "run", picture=pictures, snapshots=snapshots)
        return {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.name != MANIFEST}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def failed_task(run: Run, error: str) -> TaskResult:
    """Return the run directory of ``run`` that could not run at all (its worker died).

    As those of a run that raised (:func:`run_task`): ``config.toml`` and a
    ``sweep.json`` of status ``failed`` whose ``error`` is ``error``.
    """
    record = {
        "run_id": run.run_id,
        "grid": run.grid,
        "point": run.point,
        "seed": run.seed,
        "status": "failed",
        "error": error,
    }
    return run.run_id, {
        "config.toml": tomli_w.dumps(run.config).encode(),
        "sweep.json": (json.dumps(record, indent=2) + "\n").encode(),
    }
