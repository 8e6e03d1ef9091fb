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
from helpers import OPEN

from eventswarm.cli import main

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


def _entries(directory: Path) -> dict[str, str]:
    """Every entry of ``directory``: a link's target, a file's content (links never followed).

    And the directory's own modification time, which any entry created and removed again changes.
    """
    found = {".": str(directory.stat().st_mtime_ns)}
    for p in sorted(directory.rglob("*")):
        key = str(p.relative_to(directory))
        if p.is_symlink():
            found[key] = "-> " + os.readlink(p)
        elif p.is_file():
            found[key] = p.read_bytes().decode("latin-1")
        else:
            found[key] = "dir"
    return found


def test_a_lock_file_not_of_eventswarm_is_never_locked_rewritten_or_removed(capsys, tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("outside\n")
    theirs, link = tmp_path / "theirs", tmp_path / "link"
    theirs.mkdir()
    (theirs / ".lock").write_text("another program's lock\n")
    link.mkdir()
    (link / ".lock").symlink_to(outside)
    for directory, what in (
        (theirs, "a file with something else in it"),
        (link, "a symbolic link"),
    ):
        before = _entries(directory)
        code, text, err = _call(capsys, "sweep", OPEN, *TINY, "--out", str(directory))
        assert code == 2 and text == "" and err.count("\n") == 1, err
        assert f"{directory / '.lock'} is {what}" in err and "left alone" in err
        assert _entries(directory) == before
    assert outside.read_text() == "outside\n"


def test_a_refused_sweep_or_plot_creates_no_lock_and_removes_none(capsys, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine\n")
    held = tmp_path / "held"
    held.mkdir()
    (held / "notes.txt").write_text("mine\n")
    (held / ".lock").write_text("another program's lock\n")
    for directory in (mine, held):
        before = _entries(directory)
        code, _, err = _call(capsys, "sweep", OPEN, *TINY, "--out", str(directory))
        assert code == 2 and "not empty and holds no study.toml" in err
        code, _, err = _call(capsys, "plot", str(directory), "--y", "radio.sent")
        assert code == 2 and err.count("\n") == 1, err
        assert _entries(directory) == before
    # A sweep directory of another study: refused before its lock is taken.
    study = tmp_path / "study"
    assert _call(capsys, "sweep", OPEN, *TINY, "--out", str(study), "--workers", "1")[0] == 0
    before = _entries(study)
    code, _, err = _call(capsys, "sweep", OPEN, *TINY, "--seeds", "2", "--out", str(study))
    assert code == 2 and "holds a different study" in err
    assert _entries(study) == before
