"""The fixtures every test file may ask for by name (pytest finds them here)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest
from helpers import scenario
from helpers.procs import stop_all
from hypothesis import settings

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
