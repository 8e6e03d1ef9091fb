"""The public API, called as a user's script or notebook calls it."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest
from helpers import ROOT

import eventswarm as es
from eventswarm.config.scenario import ScenarioError
from eventswarm.rundir.files import PictureWarning
from eventswarm.rundir.manifest import problem
from eventswarm.rundir.swap import RunDirError
from eventswarm.studies.study import StudyError
from eventswarm.studies.sweep import RunsFailedError, SweepError

SMALL = ["swarm.n=12", "run.duration=20"]
SMALL_SWEEP = ["swarm.n=8", "run.duration=5"]


def test_the_api_names_are_the_documented_ones() -> None:
    assert sorted(es.__all__) == sorted(
        [
            "BEACON",
            "F1",
            "F2",
            "INACTIVE",
            "Action",
            "Controller",
            "Heard",
            "Inputs",
            "PacketKind",
            "Param",
            "RunResult",
            "RunsFailedError",
            "Scenario",
            "load_scenario",
            "one_cycle",
            "read_run",
            "simulate",
            "sweep",
            "write_run",
            # The analysis of runs.
            "Arena",
            "animate_run",
            "beacon_graph",
            "draw_beacon_graph",
            "equations",
            "graph_history",
            "graph_summary",
            "load_run",
            "measures",
            "plot_state",
            "recovery",
            "study_summary",
            "trips",
        ]
    )
    page = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    # The names in the first column of docs/api.md's tables.
    cells = re.findall(r"^\| (`.*?) \|", page, flags=re.M)
    listed = {name for cell in cells for name in re.findall(r"`(\w+)", cell)}
    assert set(es.__all__) <= listed, sorted(set(es.__all__) - listed)
    for name in es.__all__:
        assert getattr(es, name).__doc__


def test_the_state_codes_are_those_of_outputs_md_and_of_a_run() -> None:
    doc = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    line = next(x for x in doc.splitlines() if x.startswith("| `from`, `to` | state codes:"))
    # "−1 inactive (...), 0 beacon B, 1 forager F₁ (...), 2 forager F₂ (...)"
    codes = {name: int(code.replace("−", "-")) for code, name in re.findall(r"(−?\d) (\w+)", line)}
    assert (es.INACTIVE, es.BEACON) == (codes["inactive"], codes["beacon"])
    assert [es.F1, es.F2] == [int(c) for c in re.findall(r"(\d) forager F", line)]
    result = es.simulate(es.load_scenario("paper-open", SMALL)[0], seed=0)
    # docs/model.md: robot 0 is a beacon at the centre of the nest at t = 0, the others are
    # released as F1: from inactive to F1.
    released = result.trips[result.trips["from"] == es.INACTIVE].set_index("robot")["to"]
    assert released[0] == es.BEACON
    assert len(released) == 12 and set(released.drop(index=0)) == {es.F1}
    # At T every robot is a beacon or a forager of one of the two kinds.
    final = result.snapshots["state"][-1]
    assert set(final.tolist()) <= {es.BEACON, es.F1, es.F2} and (final == es.BEACON).any()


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


@pytest.mark.slow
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


def test_a_sweep_from_a_script_file_without_a_main_guard(tmp_path: Path) -> None:
    # As docs/api.md promises: no `if __name__ == "__main__":`. The workers must not run the
    # script again (they used to: each started its own sweep, refused by the lock).
    script = tmp_path / "study.py"
    marker = tmp_path / "started"
    script.write_text(
        textwrap.dedent(
            f"""
            import eventswarm as es
            with open({str(marker)!r}, "a") as fh:
                fh.write("x")
            t = es.sweep("paper-open", grid={{"swarm.n": [8, 10]}}, seeds=1,
                         out={str(tmp_path / "s")!r}, overrides=["run.duration=5"], workers=2)
            print(sorted(t["status"]))
            """
        )
    )
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-1] == "['ok', 'ok']"
    assert marker.read_text() == "x"  # the script ran once, in the caller only


def test_a_sweep_with_failed_runs_raises_with_its_table(tmp_path: Path) -> None:
    # 200 static bodies of 20 cm do not fit the arena: the scenario validates, placement raises.
    with pytest.raises(RunsFailedError) as caught:
        es.sweep(
            "paper-open",
            grid={"swarm.n": [5, 200]},
            seeds=1,
            out=tmp_path / "s",
            overrides=["policy=static", "run.duration=5", "motion.diameter=0.2"],
            workers=1,
        )
    err = caught.value
    assert isinstance(err, SweepError) and isinstance(err, es.RunsFailedError)
    assert (err.failed, err.total) == (1, 2)
    assert err.first_error.startswith("PlacementError: no room")
    assert "1 of 2 runs failed" in str(err) and "\n" not in str(err)
    assert sorted(err.table["status"]) == ["failed", "ok"]
    # The failed run's directory is complete (its manifest holds what it has) but has no
    # results: reading it is a one-line error, not a missing file deep in the reader.
    (failed,) = (tmp_path / "s" / "runs").glob("swarm.n=200*")
    with pytest.raises(RunDirError, match="not a run directory with results"):
        es.read_run(failed)


def test_a_sweep_draws_its_progress_only_when_asked(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    kwargs = dict(grid={"swarm.n": [6, 7]}, seeds=1, overrides=SMALL_SWEEP, workers=1)
    es.sweep("paper-open", out=tmp_path / "quiet", **kwargs)
    assert "run" not in capfd.readouterr().err  # the default: no bar
    es.sweep("paper-open", out=tmp_path / "bar", progress=True, **kwargs)
    err = capfd.readouterr().err
    # tqdm's last frame: both runs done, none failed, under the CLI's name for the bar.
    assert re.search(r"sweep: 100%.* 2/2 .*failed=0", err), err
    # Resumed: the runs done before count as done, and nothing runs again.
    es.sweep("paper-open", out=tmp_path / "bar", progress=True, **kwargs)
    assert re.search(r"sweep: 100%.* 2/2 ", capfd.readouterr().err)


def test_sweep_seeds_and_workers_are_checked_as_the_cli_checks_them(tmp_path: Path) -> None:
    table = es.sweep(
        "paper-open", seeds=[3], out=tmp_path / "one", overrides=SMALL_SWEEP, workers=1
    )
    assert list(table["seed"]) == [3]  # a list is the seeds, even of one element
    for seeds, words in (
        ([7.9], "seeds: expected a list of integers"),
        ([1.5], "seeds: expected a list of integers"),
        ([-1], "seeds: must be >= 0"),
        ("abc", "seeds: expected a count K or a list"),
        (True, "seeds: expected a count or a list of integers"),
        (2.0, "seeds: expected a count or a list of integers"),
        ([2**64], "seeds: must be from 0 to 2**63 - 1"),
    ):
        with pytest.raises(StudyError, match=re.escape(words)):
            es.sweep("paper-open", seeds=seeds, out=tmp_path / "bad", overrides=SMALL_SWEEP)
    for workers in (-1, 0, 1.5, True, "2"):
        with pytest.raises(SweepError, match="workers: expected a number of processes >= 1"):
            es.sweep("paper-open", out=tmp_path / "bad", overrides=SMALL_SWEEP, workers=workers)
    assert not (tmp_path / "bad").exists()  # refused before anything is written


def test_simulate_refuses_what_is_not_a_scenario_or_a_seed() -> None:
    with pytest.raises(ScenarioError, match="simulate: expected a Scenario, got the str"):
        es.simulate("paper-open")  # type: ignore[arg-type]
    scenario, _ = es.load_scenario("paper-open", SMALL)
    for seed in (-1, 1.5, "1", True, 2**64):
        with pytest.raises(ScenarioError, match=r"^seed: "):
            es.simulate(scenario, seed=seed)  # type: ignore[arg-type]


def test_read_run_reads_a_sweep_run_without_snapshots_and_names_run_directories(
    tmp_path: Path,
) -> None:
    table = es.sweep("paper-open", out=tmp_path / "s", overrides=SMALL_SWEEP, workers=1)
    run_dir = tmp_path / "s" / table["run_dir"].iloc[0]
    assert not (run_dir / "snapshots.npz").exists()
    back = es.read_run(run_dir)
    assert back.snapshots == {} and back.metrics["round_trips"] == table["round_trips"].iloc[0]
    with pytest.raises(RunDirError, match="nope: no such run directory"):
        es.read_run(tmp_path / "nope")
    # A picture of a run without snapshots cannot be drawn: the run directory is written all
    # the same, with a one-line warning, and is complete by its manifest.
    with pytest.warns(PictureWarning, match="final.png not drawn"):
        es.write_run(back, tmp_path / "copy", picture=True)
    assert not (tmp_path / "copy" / "final.png").exists()
    assert problem(tmp_path / "copy") is None
    assert es.read_run(tmp_path / "copy").metrics == back.metrics


def test_dir_lists_only_the_public_names() -> None:
    assert dir(es) == sorted([*es.__all__, "__version__"])
