"""The public API, called as a user's script or notebook calls it."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
from conftest import ROOT

import eventswarm as es

SMALL = ["swarm.n=12", "run.duration=20"]


def test_the_api_names_are_the_documented_ones() -> None:
    assert sorted(es.__all__) == sorted(
        ["RunResult", "Scenario", "load_scenario", "read_run", "simulate", "sweep", "write_run"]
    )
    for name in es.__all__:
        assert getattr(es, name).__doc__


def test_load_override_run_write_and_read_back(tmp_path: Path) -> None:
    scenario, warnings = es.load_scenario("paper-open", SMALL)
    assert isinstance(scenario, es.Scenario) and scenario.swarm.n == 12
    result = es.simulate(scenario, seed=3)
    assert isinstance(result, es.RunResult)
    assert result.metrics["n"] == 12 and result.metrics["seed"] == 3
    trips = result.trips
    assert isinstance(trips, pd.DataFrame) and {"t", "robot", "from", "to"} <= set(trips)
    es.write_run(result, tmp_path / "run")
    back = es.read_run(tmp_path / "run")
    pd.testing.assert_frame_equal(back.trips, trips)
    assert back.metrics["round_trips"] == result.metrics["round_trips"]


def test_a_sweep_from_python_gives_its_table_and_resumes(tmp_path: Path) -> None:
    table = es.sweep(
        "paper-open",
        grid={"swarm.n": [8, 12]},
        seeds=2,
        out=tmp_path / "s",
        overrides=["run.duration=10"],
        workers=2,
    )
    assert sorted(zip(table["swarm.n"], table["seed"], strict=True)) == [
        (8, 0),
        (8, 1),
        (12, 0),
        (12, 1),
    ]
    assert (table["status"] == "ok").all()
    again = es.sweep(
        "paper-open",
        grid={"swarm.n": [8, 12]},
        seeds=2,
        out=tmp_path / "s",
        overrides=["run.duration=10"],
        workers=2,
    )
    pd.testing.assert_frame_equal(
        table.drop(columns="sim.wall_s"), again.drop(columns="sim.wall_s")
    )
    # The same study as one run of simulate gives the same metrics.
    one = es.simulate(es.load_scenario("paper-open", ["run.duration=10", "swarm.n=8"])[0], seed=1)
    row = table[(table["swarm.n"] == 8) & (table["seed"] == 1)].iloc[0]
    assert row["round_trips"] == one.metrics["round_trips"]
    assert row["radio.sent"] == one.metrics["radio.sent"]


def test_a_sweep_from_a_script_read_from_stdin(tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        import eventswarm as es
        t = es.sweep("paper-open", grid={{"swarm.n": [8, 10]}}, seeds=1,
                     out={str(tmp_path / "s")!r}, overrides=["run.duration=5"], workers=2)
        print(sorted(t["status"]))
        """
    )
    proc = subprocess.run(
        [sys.executable, "-"], input=script, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-1] == "['ok', 'ok']"


def test_a_sweep_of_a_study_file_runs_its_own_grids(tmp_path: Path) -> None:
    study = tmp_path / "small-study.toml"
    study.write_text(
        f'[study]\nscenario = "{ROOT / "scenarios" / "paper-open.toml"}"\nseeds = 2\n'
        'set = { "run.duration" = 5.0 }\n\n[[study.grid]]\n"swarm.n" = [6, 9]\n'
    )
    table = es.sweep(study, out=tmp_path / "s", workers=1)
    assert sorted(zip(table["swarm.n"], table["seed"], strict=True)) == [
        (6, 0),
        (6, 1),
        (9, 0),
        (9, 1),
    ]


def test_a_grid_of_list_values_from_python(tmp_path: Path) -> None:
    # Python values go into the grid as they are: a list-valued key (the nest's
    # centre) is not split at its commas.
    centres = [[0.6, 1.25], [0.7, 1.0]]
    table = es.sweep(
        "paper-open",
        grid={"nest.center": centres},
        seeds=1,
        out=tmp_path / "s",
        overrides=["run.duration=5", "swarm.n=6"],
        workers=1,
    )
    assert (table["status"] == "ok").all() and len(table) == 2
    import tomllib

    got = sorted(
        tomllib.loads((tmp_path / "s" / d / "config.toml").read_text())["nest"]["center"]
        for d in table["run_dir"]
    )
    assert got == sorted(centres)
