"""The fixtures every test file may ask for by name (pytest finds them here)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import OPEN, scenario
from helpers.procs import stop_all
from hypothesis import settings

from eventswarm.api import simulate, write_run
from eventswarm.cli import main
from eventswarm.config.params import Scenario

# The same examples on every run, so that a test run is reproducible; run
# with HYPOTHESIS_PROFILE=explore to search for new cases.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def small_obstacle() -> Scenario:
    """A short, small paper-obstacle run (a few tenths of a second to simulate)."""
    return scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0")


@pytest.fixture
def dask_cluster(tmp_path):
    """A real Dask scheduler and one worker on 127.0.0.1, torn down after the test."""
    pytest.importorskip("distributed")
    scheduler_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [
                *dask,
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(scheduler_file),
            ],
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            cwd=tmp_path,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--no-nanny",
                ],
                start_new_session=True,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                cwd=tmp_path,
            )
        )
        yield address
    finally:
        stop_all(procs)


@pytest.fixture(scope="module")
def obstacle_run(tmp_path_factory) -> Path:
    """A short paper-obstacle run directory with a snapshot every 2 s, as ``eventswarm run`` writes."""
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0")
    out = tmp_path_factory.mktemp("obstacle") / "run"
    write_run(simulate(sc, 1), out, picture=False)
    return out


@pytest.fixture(scope="module")
def dense_obstacle_run(tmp_path_factory) -> Path:
    """A longer paper-obstacle run directory with a snapshot every second (the page's frames)."""
    sc = scenario("paper-obstacle", "swarm.n=40", "run.duration=80.0", "run.snapshot_every=1.0")
    out = tmp_path_factory.mktemp("dense") / "run"
    write_run(simulate(sc, 0), out, picture=False)
    return out


@pytest.fixture(scope="module")
def open_run(tmp_path_factory) -> Path:
    """A short paper-open run directory of seed 4, written by ``eventswarm run`` with its picture."""
    out = tmp_path_factory.mktemp("open") / "run"
    argv = ["run", OPEN, "--seed", "4", "--set", "swarm.n=12", "--set", "run.duration=30"]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(out), "--no-progress"])
    assert exc.value.code == 0
    return out


#: A tiny fault study: no fault, and half the beacons killed at 15 s.
FAULT_STUDY = f"""
[study]
scenario = "{OPEN}"
seeds = 2
set = {{ "swarm.n" = 10, "run.duration" = 40.0, "policy" = "random-walk" }}

[[study.grid]]
label = "kinds"
faults = [[], [{{ kind = "kill-beacons", at = 15.0, share = 0.5 }}]]

[study.plot]
x = "faults"
y = ["faults.0.recovery_s", "round_trips"]
"""


@pytest.fixture(scope="module")
def fault_sweep(tmp_path_factory) -> Path:
    """A sweep directory of :data:`FAULT_STUDY` (4 short runs)."""
    base = tmp_path_factory.mktemp("faults")
    study = base / "faults.toml"
    study.write_text(FAULT_STUDY, encoding="utf-8")
    out = base / "sweep"
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(study), "--out", str(out), "--workers", "2", "--no-progress"])
    assert exc.value.code == 0
    return out
