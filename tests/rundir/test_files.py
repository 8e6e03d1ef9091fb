"""The store writes and reads a run; the picture is the caller's, and the store needs no plotting."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from eventswarm.config.params import Scenario
from eventswarm.rundir.files import PictureWarning, RunResult, read_run, write_run
from eventswarm.rundir.manifest import MANIFEST, problem


def _result() -> RunResult:
    """A small run made by hand: the store writes what it is given, simulated or not."""
    return RunResult(
        scenario=Scenario(),
        seed=3,
        metrics={"seed": 3, "round_trips": 1.5},
        timeseries=pd.DataFrame({"t": [0.0, 1.0]}),
        trips=pd.DataFrame({"t": [0.5], "robot": [0], "from": [-1], "to": [1]}),
        snapshots={"t": np.array([0.0, 1.0])},
        robots=pd.DataFrame({"robot": [0], "state": [1], "sent": [2]}),
    )


def _listed(directory: Path) -> list[str]:
    return sorted(json.loads((directory / MANIFEST).read_text())["files"])


def test_the_store_draws_final_png_only_with_the_callers_picture(tmp_path: Path) -> None:
    drawn: list[Path] = []

    def picture(result: RunResult, path: Path) -> None:
        drawn.append(path)
        path.write_bytes(b"PNG of seed %d" % result.seed)

    plain = write_run(_result(), tmp_path / "plain")
    assert not (plain / "final.png").exists() and drawn == []
    assert problem(plain) is None

    with_picture = write_run(_result(), tmp_path / "drawn", picture=picture)
    assert [p.name for p in drawn] == ["final.png"]
    assert (with_picture / "final.png").read_bytes() == b"PNG of seed 3"
    # Drawn before the manifest, so listed in it: the directory is whole with its picture.
    assert "final.png" in _listed(with_picture) and "final.png" not in _listed(plain)
    assert problem(with_picture) is None
    assert read_run(with_picture).metrics == {"seed": 3, "round_trips": 1.5}


def test_a_picture_that_fails_warns_and_keeps_the_run(tmp_path: Path) -> None:
    def broken(result: RunResult, path: Path) -> None:
        path.write_bytes(b"half a pic")
        raise ValueError("no\nsnapshots")

    with pytest.warns(PictureWarning, match=r"final.png not drawn \(ValueError: no snapshots\)"):
        out = write_run(_result(), tmp_path / "run", picture=broken)
    assert not (out / "final.png").exists() and "final.png" not in _listed(out)
    assert problem(out) is None


def test_reading_and_writing_a_run_directory_needs_no_plotting_library(tmp_path: Path) -> None:
    # The store sits below figures/: only the caller that draws imports matplotlib.
    code = (
        "import sys\n"
        "import eventswarm.rundir.files, eventswarm.rundir.manifest, eventswarm.rundir.swap\n"
        "import eventswarm.run\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'eventswarm')"
        " and (m.startswith('matplotlib') or m.startswith('eventswarm.figures'))))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
