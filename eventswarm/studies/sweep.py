"""Sweeps: the runs of a study on local worker processes or a Dask cluster, resumable.

:func:`sweep` runs every :class:`~eventswarm.studies.study.Run` of an expanded study
and writes ``DIR``:

``DIR/study.toml``
    the resolved study (:func:`eventswarm.studies.runs.study_to_toml`);
``DIR/runs/<run id>/``
    one run directory per run, with the files of ``eventswarm run`` (see
    :func:`eventswarm.rundir.files.write_run`) and ``sweep.json`` (grid values, seed,
    status, error). A run that raised has ``config.toml`` and ``sweep.json``
    only, with status ``failed``;
``DIR/results.parquet``
    one row per run, rebuilt from the run directories by
    :func:`eventswarm.studies.results.results_table`.

Workers rebuild each run from its resolved configuration and seed, simulate it
and send back the bytes of its run directory (:mod:`eventswarm.studies.tasks`); only the calling process writes
into ``DIR``. A run directory is written under a temporary name and renamed
when complete, so a sweep killed at any point and started again skips the runs
that finished and redoes the others.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import shutil
import tempfile
import tomllib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from eventswarm.core import jit
from eventswarm.rundir.files import Drawer
from eventswarm.rundir.manifest import write_files
from eventswarm.rundir.swap import TMP_PREFIX, discard, remove_leftovers, swap_in, temp_path
from eventswarm.studies.lock import LOCK_NAME, study_lock
from eventswarm.studies.results import TMP, identity, incomplete, run_status, write_results
from eventswarm.studies.runs import study_to_toml
from eventswarm.studies.study import Run, Study
from eventswarm.studies.tasks import TaskResult, failed_task, run_task
from eventswarm.studies.workers import Death, run_pool, sigterm_as_interrupt

__all__ = [
    "Executor",
    "RunsFailedError",
    "SweepError",
    "SweepSummary",
    "check_workers",
    "dask_executor",
    "local_executor",
    "sweep",
]


class SweepError(RuntimeError):
    """A sweep that cannot start: a different study in ``DIR``, an unreachable scheduler."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


class RunsFailedError(SweepError):
    """A sweep that ended with failed runs (:func:`eventswarm.sweep` raises it).

    Attributes
    ----------
    table : pandas.DataFrame
        The results table, failed runs included (``status`` ``failed``, ``error``).
    failed, total : int
        Failed runs, and runs in the study.
    first_error : str
        The ``error`` of the first failed run.
    """

    def __init__(self, table: pd.DataFrame, failed: int, total: int, first_error: str) -> None:
        super().__init__(
            f"{failed} of {total} runs failed; the first: {first_error} "
            "(the table is this exception's .table)"
        )
        self.table = table
        self.failed = failed
        self.total = total
        self.first_error = first_error


def check_workers(workers: Any) -> int | None:
    """Return ``workers`` if it is a number of local worker processes (>= 1) or ``None``.

    Raises
    ------
    SweepError
        On 0, a negative number, a bool, a float or text.
    """
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1:
        raise SweepError(f"workers: expected a number of processes >= 1, got {workers!r}")
    return int(workers)


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did.

    Attributes
    ----------
    total : int
        Runs in the study.
    skipped : int
        Runs already in ``DIR`` from an earlier sweep.
    done : int
        Runs made by this sweep.
    failed : int
        Runs of the study whose status is ``failed`` (this sweep's or earlier).
    table : Path
        The results table.
    """

    total: int
    skipped: int
    done: int
    failed: int
    table: Path


def _store(runs_dir: Path, run: Run, files: dict[str, bytes]) -> None:
    """Write a run directory under a temporary name, then swap it into place."""
    tmp = temp_path(runs_dir / run.run_id)
    tmp.mkdir()
    try:
        # The manifest last: a directory without it, or whose files differ from it, is redone.
        write_files(tmp, files, identity(run))
        # Whatever is at the run's place (a file, a link: never followed) is replaced.
        swap_in(tmp, runs_dir / run.run_id)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _check_out(out: Path, text: str) -> None:
    """Refuse an ``out`` that holds anything but the study whose resolved form is ``text``.

    Only reads: a refused sweep leaves ``out`` as it was.
    """
    study_file = out / "study.toml"
    if out.is_symlink() and not out.is_dir():
        raise SweepError(f"--out {out}: a symbolic link to nothing; choose another --out")
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: not a directory; choose another --out")
    if study_file.exists():
        try:
            old = tomllib.loads(study_file.read_text(encoding="utf-8"))["study"]["digest"]
        except (OSError, ValueError, KeyError, TypeError):
            raise SweepError(f"{out}: unreadable study.toml; not a sweep directory") from None
        if old != tomllib.loads(text)["study"]["digest"]:
            raise SweepError(
                f"{out} holds a different study (see {study_file}); choose another --out "
                "or remove it"
            )
    elif out.exists() and not _half_created(out):
        raise SweepError(f"{out} is not empty and holds no study.toml; choose another --out")


def _remove_temporaries(runs_dir: Path) -> None:
    """Remove what sweeps killed while they wrote a run left in ``runs``.

    Run ids never start with ``.``, and the caller holds the study's lock, so a
    temporary directory there is a dead sweep's (``.tmp-`` ones are of earlier
    versions).
    """
    for path in runs_dir.iterdir():
        if path.name.startswith((TMP_PREFIX, TMP)) and path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)


def _prepare(out: Path, text: str) -> Path:
    """Create or reopen ``out`` for the study whose resolved form is ``text``."""
    study_file = out / "study.toml"
    _check_out(out, text)  # again, now that the lock is held
    runs_dir = out / "runs"
    if not study_file.exists():
        # study.toml first, whole (synced, then renamed): a directory without it is at
        # most a half-created one, which the next start recognises and finishes.
        tmp = out / f"{TMP}study.toml"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, study_file)
    runs_dir.mkdir(parents=True, exist_ok=True)
    return runs_dir


def _half_created(out: Path) -> bool:
    """Whether ``out`` holds nothing but what a first start interrupted before study.toml leaves."""
    for p in out.iterdir():
        if p.name in (LOCK_NAME, f"{TMP}study.toml") or p.name.startswith(f"{LOCK_NAME}."):
            continue  # the lock (and its name before it is published), a study.toml cut short
        if p.name == "runs" and p.is_dir() and not p.is_symlink() and not any(p.iterdir()):
            continue
        return False
    return True


Executor = Callable[[Sequence[Run], Drawer | None, bool], Iterator[TaskResult]]


def local_executor(workers: int | None = None) -> Executor:
    """Run tasks on ``workers`` local processes (default: every core).

    A worker that dies while it runs a task (killed by a signal, or an exit
    without a result) makes that run a failed run naming the cause, and is
    replaced; the others go on (:func:`eventswarm.studies.workers.run_pool`). Workers
    end with the sweep, however it ends.
    """
    chosen = check_workers(workers)

    def execute(
        runs: Sequence[Run], pictures: Drawer | None, snapshots: bool
    ) -> Iterator[TaskResult]:
        k = chosen or os.cpu_count() or 1
        tasks = [(r, pictures, snapshots) for r in runs]
        if jit.must_compile():
            # Once, here (and its helper), rather than in every worker at the same time.
            jit.warm_up()
        for item in run_pool(run_task, tasks, k):
            if isinstance(item, Death):
                yield failed_task(runs[item.index], f"WorkerDied: its worker process {item.reason}")
            else:
                yield item[1]

    return execute


def _scheduler_address(address: str | None, scheduler_file: str | Path | None) -> str | None:
    """Return the scheduler's address: ``address``, or the one ``scheduler_file`` names."""
    if scheduler_file is not None:
        try:
            return str(json.loads(Path(scheduler_file).read_text(encoding="utf-8"))["address"])
        except FileNotFoundError:
            raise SweepError(f"--scheduler-file {scheduler_file}: no such file") from None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise SweepError(
                f"--scheduler-file {scheduler_file}: not a Dask scheduler file "
                f"(a JSON object with an address): {type(exc).__name__}: {exc}"
            ) from None
    if address is not None and Path(address).is_file():
        raise SweepError(
            f"--scheduler {address}: that is a file; a scheduler file goes to --scheduler-file"
        )
    return address


def dask_executor(
    address: str | None, timeout: float = 10.0, scheduler_file: str | Path | None = None
) -> Executor:
    """Run tasks on an existing Dask distributed cluster whose scheduler is at ``address``.

    Parameters
    ----------
    address : str or None
        The scheduler's address (``tcp://host:8786``).
    timeout : float
        Seconds to reach the scheduler.
    scheduler_file : str or Path, optional
        Instead of ``address``: the JSON file the scheduler wrote with
        ``dask scheduler --scheduler-file PATH`` (Dask's own convention).

    Raises
    ------
    SweepError
        If ``distributed`` is not installed, the scheduler file does not exist
        or names no address, or the scheduler cannot be reached within
        ``timeout`` seconds.
    """
    address = _scheduler_address(address, scheduler_file)
    try:
        from distributed import Client, KilledWorker
        from distributed import as_completed as dask_completed
    except ImportError:
        raise SweepError(
            "--scheduler needs the Dask client: pip install 'eventswarm[cluster]'"
        ) from None

    if not 0 < timeout < math.inf:
        raise SweepError(f"--timeout: must be a finite number of seconds > 0, got {timeout}")

    def connect() -> Any:
        try:
            return Client(address, timeout=f"{timeout}s")
        except Exception as exc:  # any failure to connect: bad address, TLS, refused, timeout
            raise SweepError(
                f"cannot reach the Dask scheduler at {address}: {type(exc).__name__}: {exc}"
            ) from None

    # Fail before the sweep writes anything into its directory.
    connect().close()

    def execute(
        runs: Sequence[Run], pictures: Drawer | None, snapshots: bool
    ) -> Iterator[TaskResult]:
        if not runs:
            return
        client = connect()
        try:
            # No more runs in flight than the cluster has threads: a worker that dies
            # then takes down only the run it was running (Dask counts every run
            # assigned to a dead worker against that run), not runs queued behind it.
            pending = list(runs)[::-1]
            by_key: dict[str, Run] = {}

            def submit() -> Any:
                r = pending.pop()
                by_key[f"eventswarm-{r.run_id}"] = r
                return client.submit(
                    run_task, r, pictures, snapshots, key=f"eventswarm-{r.run_id}", pure=False
                )

            def threads() -> int:
                return max(1, sum(client.nthreads().values()))

            flying = dask_completed([submit() for _ in range(min(threads(), len(pending)))])
            for fut in flying:
                if pending:
                    for _ in range(max(1, threads() - flying.count())):
                        if pending:
                            flying.add(submit())
                try:
                    result = fut.result()
                except KilledWorker as exc:  # the run killed every worker that ran it
                    result = failed_task(
                        by_key[fut.key],
                        f"WorkerDied: Dask workers died running it ({exc})",
                    )
                except (
                    Exception
                ) as exc:  # a lost worker, not a failing run (run_task catches those)
                    raise SweepError(
                        f"the Dask cluster lost run {fut.key}: {type(exc).__name__}: {exc}; "
                        "start the sweep again to resume"
                    ) from None
                yield result
        finally:
            client.close()

    return execute


def sweep(
    study: Study,
    runs: Sequence[Run],
    out: str | Path,
    executor: Executor | None = None,
    pictures: Drawer | None = None,
    snapshots: bool = False,
    retry_failed: bool = False,
    progress: Callable[[str, str], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_incomplete: Callable[[str, str], None] | None = None,
) -> SweepSummary:
    """Run the runs of ``study`` not yet in ``out`` and rebuild the results table.

    Parameters
    ----------
    study : Study
        The study.
    runs : sequence of Run
        Its expansion (:func:`eventswarm.studies.runs.expand`).
    out : str or Path
        The sweep directory; created, or reopened if it holds the same study.
    executor : callable, optional
        :func:`local_executor` (the default) or :func:`dask_executor`.
    pictures : callable, optional
        Draws ``final.png`` in every run directory
        (:func:`eventswarm.figures.state.draw_final`, as ``--picture`` hands
        in); ``None``: no picture.
    snapshots : bool
        Write ``snapshots.npz`` in every run directory.
    retry_failed : bool
        Run again the runs that failed in an earlier sweep.
    progress : callable, optional
        Called with the run id and status of every run as it finishes.
    on_start : callable, optional
        Called with the number of runs in the study and the number to do.
    on_incomplete : callable, optional
        Called with the run id and the problem of every run directory found
        incomplete (:func:`eventswarm.rundir.manifest.problem`), before it is redone.

    Returns
    -------
    SweepSummary

    Raises
    ------
    SweepError
        If ``out`` holds a different study or is not a sweep directory.
    """
    out = Path(out)
    text = study_to_toml(study, runs)
    _check_out(out, text)  # before anything is written into it, the lock included
    try:  # an unusable --out is found before anything runs
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"--out {out}: cannot create it: {exc.strerror or exc}") from None
    # SIGTERM stops a sweep as SIGINT does: runs in flight are discarded, the table rebuilt.
    with study_lock(out, "eventswarm sweep"), sigterm_as_interrupt():
        runs_dir = _prepare(out, text)
        _remove_temporaries(runs_dir)
        todo = []
        for r in runs:
            place = runs_dir / r.run_id
            status = None
            if place.exists() or place.is_symlink():
                status = run_status(place)
                if why := incomplete(place, r):
                    # Damaged, cut short, or another run's: redone.
                    if on_incomplete is not None:
                        on_incomplete(r.run_id, why)
                    status = None
            if status is None or (retry_failed and status == "failed"):
                discard(place)  # a link is removed, never what it points to
                todo.append(r)
        if on_start is not None:
            on_start(len(runs), len(todo))
        execute = executor or local_executor()
        try:
            done = _run_all(runs_dir, todo, execute, pictures, snapshots, progress)
        finally:
            table = write_results(runs, out)
        failed = sum(run_status(runs_dir / r.run_id) == "failed" for r in runs)
        return SweepSummary(len(runs), len(runs) - len(todo), done, failed, table)


def _run_all(
    runs_dir: Path,
    todo: Sequence[Run],
    execute: Executor,
    pictures: Drawer | None,
    snapshots: bool,
    progress: Callable[[str, str], None] | None,
) -> int:
    """Run ``todo`` and store each run as it ends; return how many were stored."""
    by_id = {r.run_id: r for r in todo}
    done = 0
    results = execute(todo, pictures, snapshots)
    try:
        for run_id, files in results:
            _store(runs_dir, by_id[run_id], files)
            done += 1
            if progress is not None:
                progress(run_id, json.loads(files["sweep.json"])["status"])
    finally:
        # The workers end here, however the sweep ends; then what they left in the
        # temporary directory is provably theirs and dead.
        close = getattr(results, "close", None)
        if close is not None:
            close()
        remove_leftovers(Path(tempfile.gettempdir()))
    return done
