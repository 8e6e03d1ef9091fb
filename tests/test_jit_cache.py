"""A damaged cache of compiled kernels is compiled again with a one-line note, not a crash."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from helpers import SCENARIOS

RUN = [
    sys.executable,
    "-c",
    "from eventswarm.cli import main; main()",
    "run",
    str(SCENARIOS / "paper-open.toml"),
    "--set",
    "swarm.n=10",
    "--set",
    "run.duration=5",
    "--no-picture",
    "--no-progress",
]


@pytest.mark.slow
def test_a_corrupt_cache_file_is_compiled_again(tmp_path):
    # A cache of its own: compiling it twice takes a minute or two, hence slow.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    first = subprocess.run(
        [*RUN, "--out", str(tmp_path / "a")], env=env, capture_output=True, text=True
    )
    assert first.returncode == 0, first.stderr
    files = sorted((tmp_path / "cache").rglob("*.nbi"))
    assert files
    for path in files[:3]:
        path.write_bytes(b"garbage")
    second = subprocess.run(
        [*RUN, "--out", str(tmp_path / "b")], env=env, capture_output=True, text=True
    )
    assert second.returncode == 0, second.stderr
    assert "Traceback" not in second.stderr
    notes = [line for line in second.stderr.splitlines() if "note:" in line]
    assert len(notes) == 1 and "cache could not be read" in notes[0]
    third = subprocess.run(
        [*RUN, "--out", str(tmp_path / "c")], env=env, capture_output=True, text=True
    )
    assert third.returncode == 0 and "note:" not in third.stderr
