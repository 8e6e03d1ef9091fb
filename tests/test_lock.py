"""The lock of a study directory: concurrent sweeps, a killed holder, plot while a sweep runs.

Real processes only: the holder is another interpreter, killed with SIGKILL.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import SCENARIOS

from eventswarm.cli import main

OPEN = str(SCENARIOS / "paper-open.toml")
TINY = ["--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]
EVENTSWARM = [sys.executable, "-c", "from eventswarm.cli import main; main()"]
HOLD = (
    "import sys, time\n"
    "from eventswarm.studies.lock import study_lock\n"
    "with study_lock(sys.argv[1], 'eventswarm sweep'):\n"
    "    print('held', flush=True)\n"
    "    time.sleep(600)\n"
)


def _call(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    # The tiny scenario's warnings are not the point here.
    err = "".join(line for line in err.splitlines(True) if "warning:" not in line)
    return int(exc.value.code), out, err


def _hold(directory: Path) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(directory)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None and proc.stdout.readline() == "held\n"
    return proc


def _tree(directory: Path) -> dict[Path, tuple[int, int]]:
    return {p: (p.stat().st_size, p.stat().st_mtime_ns) for p in directory.rglob("*")}


def test_two_sweeps_at_once_one_refused_naming_the_other(capsys, tmp_path):
    out = tmp_path / "study"
    args = ["sweep", OPEN, *TINY, "--grid", "swarm.n=10,11,12", "--seeds", "3", "--out", str(out)]
    first = subprocess.Popen(
        [*EVENTSWARM, *args, "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 300
        while not (out / ".lock").exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        code, text, err = _call(capsys, *args, "--workers", "1")
        stdout, stderr = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    # The second is refused at once, in one line naming the first; the first is undisturbed.
    assert code == 2 and text == ""
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1
    assert f"in use by eventswarm sweep (pid {first.pid} on {socket.gethostname()}" in err
    assert first.returncode == 0, stderr
    assert "9 runs (0 already done, 9 run now), 0 failed" in stdout
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 9 and set(table["status"]) == {"ok"}
    for run_dir in (out / "runs").iterdir():
        assert {"config.toml", "metrics.json", "beacons.parquet"} <= {
            p.name for p in run_dir.iterdir()
        }
    # Released at the end: the directory holds no lock file.
    assert not (out / ".lock").exists()


def test_a_refused_sweep_and_plot_leave_the_directory_as_it_was(capsys, tmp_path):
    out = tmp_path / "study"
    args = ["sweep", OPEN, *TINY, "--grid", "swarm.n=10,11", "--out", str(out), "--workers", "1"]
    assert _call(capsys, *args)[0] == 0
    holder = _hold(out)
    try:
        before = _tree(out)
        code, _, err = _call(capsys, *args, "--retry-failed")
        assert code == 2 and f"pid {holder.pid}" in err and err.count("\n") == 1
        code, _, err = _call(capsys, "plot", str(out), "--y", "radio.sent")
        assert code == 2 and f"pid {holder.pid}" in err and "in use" in err
        assert _tree(out) == before
        # A plot that writes elsewhere only reads DIR: it is not refused.
        code, _, err = _call(
            capsys, "plot", str(out), "--y", "radio.sent", "--out", str(tmp_path / "f.png")
        )
        assert code == 0, err
    finally:
        holder.kill()
        holder.wait()


def test_the_lock_of_a_killed_sweep_is_taken_over(capsys, tmp_path):
    out = tmp_path / "study"
    out.mkdir()
    holder = _hold(out)
    os.kill(holder.pid, signal.SIGKILL)
    holder.wait()
    # The killed holder's record is still there, but its lock died with it.
    assert json.loads((out / ".lock").read_text())["pid"] == holder.pid
    code, text, err = _call(capsys, "sweep", OPEN, *TINY, "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "1 runs (0 already done, 1 run now)" in text
    assert not (out / ".lock").exists()
