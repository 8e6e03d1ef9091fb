"""A worker that dies is a failed row, the rest finish; on a local pool and on a real Dask cluster.

Real processes: the sweep runs in a subprocess and its worker is killed with
SIGKILL, as the OOM killer would.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest
from helpers import SCENARIOS
from helpers.procs import EVENTSWARM, stop_all, wait_for, workers

OPEN = str(SCENARIOS / "paper-open.toml")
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
    from procs import table

    return [
        p for p, (ppid, _, cmd) in table().items() if ppid == pid and "resource_tracker" not in cmd
    ]
