"""Processes seen through /proc: the descendants of a process, workers among them, orphans."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

#: The eventswarm command, run by this interpreter.
EVENTSWARM = [sys.executable, "-c", "from eventswarm.cli import main; main()"]


def stop_all(procs: list) -> None:
    """Stop the process groups of ``procs`` (last started first): SIGTERM, then SIGKILL after 10 s."""
    import signal
    import subprocess

    for p in reversed(procs):
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in reversed(procs):
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def wait_for(condition: Callable[[], object], timeout: float = 300.0) -> None:
    """Poll ``condition`` until it is true; fail the test after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def table() -> dict[int, tuple[int, int, str]]:
    """Every process: pid to (parent pid, process group, command line)."""
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] == "Z":  # a zombie has ended; only its parent has not reaped it yet
            continue
        out[int(entry.name)] = (int(fields[1]), int(fields[2]), cmd)
    return out


def descendants(pid: int, procs: dict[int, tuple[int, int, str]] | None = None) -> dict[int, str]:
    """The living descendants of ``pid``: pid to command line."""
    procs = table() if procs is None else procs
    found: dict[int, str] = {}
    frontier = [pid]
    while frontier:
        parent = frontier.pop()
        for p, (ppid, _, cmd) in procs.items():
            if ppid == parent and p not in found:
                found[p] = cmd
                frontier.append(p)
    return found


def in_group(pgid: int) -> dict[int, str]:
    """The living processes of process group ``pgid`` (orphans are reparented, not regrouped)."""
    return {p: cmd for p, (_, g, cmd) in table().items() if g == pgid and p != os.getpid()}


def workers(pid: int) -> list[int]:
    """The simulation workers below ``pid`` (spawned, or forked by a forkserver)."""
    procs = table()
    below = descendants(pid, procs)
    return [
        p
        for p, cmd in below.items()
        if "spawn_main" in cmd or "forkserver" in procs.get(procs[p][0], (0, 0, ""))[2]
    ]
