"""The worker processes of a sweep (``eventswarm/studies/workers.py``): a worker that dies is a failed row
and the rest finish, on a local pool and on a real Dask cluster; no process outlives a killed sweep.

Real processes: the sweep runs in a subprocess and its worker is killed with
SIGKILL, as the OOM killer would; its process group is then scanned in /proc.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest
from helpers import OPEN, cli
from helpers.procs import EVENTSWARM, in_group, stop_all, wait_for, workers

ARGS = [
    "sweep",
    OPEN,
    "--set",
    "swarm.n=10",
    "--set",
    "run.duration=10",
    "--grid",
    "swarm.n=10,11,12",
    "--no-progress",
]


@pytest.mark.slow
def test_a_killed_worker_is_a_failed_row_and_the_study_finishes(tmp_path):
    out = tmp_path / "study"
    proc = subprocess.Popen(
        [*EVENTSWARM, *ARGS, "--out", str(out), "--workers", "1"],
        # A killed worker leaves its temporary directory: keep it under the test's.
        env={**os.environ, "TMPDIR": str(tmp_path)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The first worker holds the first run from the moment it exists.
        wait_for(lambda: workers(proc.pid))
        os.kill(workers(proc.pid)[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    errors = [line for line in stderr.splitlines() if "warning:" not in line]
    assert proc.returncode == 1, stderr
    assert errors == [
        f"eventswarm: error: 1 of 3 runs failed (status and error in {out / 'results.parquet'})"
    ]
    assert "3 runs (0 already done, 3 run now), 1 failed" in stdout
    table = pd.read_parquet(out / "results.parquet").set_index("run_dir")
    assert list(table["status"]) == ["failed", "ok", "ok"]
    assert table.loc["runs/swarm.n=10_seed=0", "error"] == (
        "WorkerDied: its worker process killed by signal 9 (SIGKILL)"
    )
    # A resume leaves it failed; --retry-failed runs it again, now to the end.
    retry = subprocess.run(
        [*EVENTSWARM, *ARGS, "--out", str(out), "--workers", "1", "--retry-failed"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert retry.returncode == 0, retry.stderr
    assert "3 runs (2 already done, 1 run now), 0 failed" in retry.stdout
    assert set(pd.read_parquet(out / "results.parquet")["status"]) == {"ok"}


@pytest.fixture
def dask_nanny_cluster(tmp_path):
    """A real scheduler that gives up on a task at its first dead worker, and a nanny that restarts it."""
    pytest.importorskip("distributed")
    env = {
        **os.environ,
        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0",
        "TMPDIR": str(tmp_path / "worker-tmp"),
    }
    (tmp_path / "worker-tmp").mkdir()
    scheduler_file = tmp_path / "scheduler.json"
    common = dict(
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=tmp_path,
        env=env,
    )
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(scheduler_file),
            ],
            **common,
        )
    ]
    try:
        wait_for(scheduler_file.exists)
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                **common,
            )
        )
        yield scheduler_file, procs[1].pid, tmp_path / "worker-tmp"
    finally:
        stop_all(procs)


@pytest.mark.slow
def test_a_killed_dask_worker_is_a_failed_row(tmp_path, dask_nanny_cluster):
    scheduler_file, nanny, _ = dask_nanny_cluster
    wait_for(lambda: json.loads(scheduler_file.read_text() or "{}").get("address"))
    address = json.loads(scheduler_file.read_text())["address"]
    out = tmp_path / "study"
    # The first run is long enough to be killed while it runs; the others are short.
    args = [*ARGS[:-3], "--grid", "run.duration=100000,10,11", "--no-progress"]
    proc = subprocess.Popen(
        [*EVENTSWARM, *args, "--out", str(out), "--scheduler", address, "--timeout", "30"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The long run is on the worker (a run makes no file before it has simulated).
        _wait_processing(address)
        (worker,) = _children(nanny)
        os.kill(worker, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, stderr
    assert "3 runs (0 already done, 3 run now), 1 failed" in stdout
    table = pd.read_parquet(out / "results.parquet").set_index("run_dir")
    assert list(table["status"]) == ["failed", "ok", "ok"]
    assert table.iloc[0]["error"].startswith("WorkerDied: Dask workers died running it")


def _wait_processing(address: str) -> None:
    """Wait until the Dask scheduler at ``address`` has a task running on a worker."""
    from distributed import Client

    with Client(address, timeout="30s") as client:
        wait_for(lambda: any(client.processing().values()), timeout=90)


def _children(pid: int) -> list[int]:
    from helpers.procs import table

    return [
        p for p, (ppid, _, cmd) in table().items() if ppid == pid and "resource_tracker" not in cmd
    ]


# One run far too long to finish (minutes), two short ones.
ARGS_ONE_TOO_LONG = [
    "sweep",
    OPEN,
    "--set",
    "swarm.n=10",
    "--grid",
    "run.duration=1000000,10,11",
    "--workers",
    "2",
    "--no-progress",
]


def _start(out) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*EVENTSWARM, *ARGS_ONE_TOO_LONG, "--out", str(out)],
        # A killed worker leaves its temporary directory: keep it under the test's.
        env={**os.environ, "TMPDIR": str(out.parent)},
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finished(out) -> list[str]:
    runs = out / "runs"
    return [p.name for p in runs.iterdir() if not p.name.startswith(".")] if runs.exists() else []


@pytest.mark.slow
def test_no_process_outlives_a_sweep_killed_with_sigkill(tmp_path):
    proc = _start(tmp_path / "study")
    try:
        wait_for(lambda: len(workers(proc.pid)) == 2)
        wait_for(lambda: len(_finished(tmp_path / "study")) >= 1)
        os.kill(proc.pid, signal.SIGKILL)  # the sweep alone, not its process group
        # Its standard output and error close only when no process holds them.
        proc.communicate(timeout=30)
        wait_for(lambda: not in_group(proc.pid), timeout=10)
    finally:
        for pid in in_group(proc.pid):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_sigterm_stops_a_sweep_as_sigint_does(tmp_path):
    out = tmp_path / "study"
    proc = _start(out)
    try:
        wait_for(lambda: len(_finished(out)) == 2)
        os.kill(proc.pid, signal.SIGTERM)
        _, stderr = proc.communicate(timeout=30)
        wait_for(lambda: not in_group(proc.pid), timeout=10)
    finally:
        for pid in in_group(proc.pid):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130 and stderr.splitlines()[-1] == "eventswarm: error: interrupted"
    # The run in flight is discarded; the table holds the two that finished.
    table = pd.read_parquet(out / "results.parquet")
    assert sorted(table["run_dir"]) == [
        "runs/run.duration=10_seed=0",
        "runs/run.duration=11_seed=0",
    ]
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(_finished(out))
    assert not (out / ".lock").exists()


@pytest.fixture
def dask_scheduler_file(dask_cluster, tmp_path):
    """The scheduler file of a real Dask scheduler with one worker, on 127.0.0.1."""
    return tmp_path / "scheduler.json"


def test_scheduler_file_reaches_the_cluster(capsys, tmp_path, dask_scheduler_file):
    out = tmp_path / "dask"
    argv = ["sweep", OPEN, "--set", "run.duration=5", "--grid", "swarm.n=5,6", "--no-progress"]
    code, text, err = cli(
        capsys, *argv, "--out", str(out), "--scheduler-file", str(dask_scheduler_file)
    )
    assert code == 0, err
    assert "2 runs" in text and "0 failed" in text
    # The file given where an address goes: a one-line pointer, nothing written.
    code, _, err = cli(
        capsys, *argv, "--out", str(tmp_path / "x"), "--scheduler", str(dask_scheduler_file)
    )
    errors = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2 and len(errors) == 1 and "--scheduler-file" in errors[0]
    assert not (tmp_path / "x").exists()
    code, _, err = cli(
        capsys, *argv, "--out", str(tmp_path / "y"), "--scheduler-file", str(tmp_path / "none")
    )
    errors = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2 and len(errors) == 1 and "no such file" in errors[0]
    both = ["--scheduler", "tcp://127.0.0.1:9", "--scheduler-file", str(dask_scheduler_file)]
    code, _, err = cli(capsys, *argv, "--out", str(tmp_path / "z"), *both)
    assert code == 2 and err.count("\n") == 1 and "not both" in err
