"""No process outlives a killed sweep; SIGTERM stops a sweep as SIGINT does.

Real processes: the sweep runs in its own session, is killed with SIGKILL or
SIGTERM, and its process group is then scanned in /proc.
"""

from __future__ import annotations

import os
import signal
import subprocess

import pandas as pd
import pytest
from helpers import SCENARIOS
from helpers.procs import EVENTSWARM, in_group, wait_for, workers

OPEN = str(SCENARIOS / "paper-open.toml")
# One run far too long to finish (minutes), two short ones.
ARGS = [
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
        [*EVENTSWARM, *ARGS, "--out", str(out)],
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
