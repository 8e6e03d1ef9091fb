"""The eventswarm command: outputs, and one-line errors with exit status 2 for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import ROOT, SCENARIOS, cli


def test_run_writes_a_run_directory(capsys, tmp_path):
    out_dir = tmp_path / "r"
    code, out, err = cli(
        capsys,
        "run",
        str(SCENARIOS / "paper-obstacle.toml"),
        "--seed",
        "3",
        "--set",
        "swarm.n=20",
        "--set",
        "run.duration=20",
        "--out",
        str(out_dir),
        "--no-progress",
    )
    assert code == 0, err
    for name in (
        "config.toml",
        "metrics.json",
        "timeseries.parquet",
        "trips.parquet",
        "snapshots.npz",
        "final.png",
    ):
        assert (out_dir / name).exists(), name
    m = json.loads((out_dir / "metrics.json").read_text())
    assert m["seed"] == 3 and m["n"] == 20 and m["duration"] == 20.0
    assert "paper-obstacle (seed 3" in out and str(out_dir) in out
    assert "Traceback" not in err


def test_validate_ok(capsys):
    code, out, _ = cli(capsys, "validate", str(SCENARIOS / "paper-open.toml"))
    assert code == 0 and "ok" in out


def test_validate_prints_warnings_for_the_papers_own_step(capsys):
    code, _, err = cli(capsys, "validate", str(SCENARIOS / "paper-open.toml"))
    assert code == 0
    assert "warning" in err and "Assumption 2.2" in err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["validate", "missing.toml"], "missing.toml"),
        (["validate", "{paper}", "--set", "radio.lose=0.1"], "radio.lose"),
        (["validate", "{paper}", "--set", "swarm.n=abc"], "swarm.n"),
        (["validate", "{paper}", "--set", "swarm.n"], "swarm.n"),
        (["validate", "{paper}", "--set", "radio.range=-1"], "radio.range"),
        (["validate", "{paper}", "--set", 'policy="greedy"'], "policy"),
        (["validate", "{paper}", "--set", "nest.center=[5.0, 1.0]"], "nest"),
        (["validate", "{paper}", "--set", "target.center=[0.6, 1.25]"], "target"),
        (["validate", "{paper}", "--set", "nest.center=[1.5, 1.25]"], "nest"),
        (["validate", "{paper}", "--set", "run.duration=0"], "run.duration"),
        (["run", "{paper}", "--seed", "x"], "seed"),
        (["run"], "SCENARIO"),
        (["bogus"], "bogus"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, args, needle):
    args = [a.replace("{paper}", str(SCENARIOS / "paper-obstacle.toml")) for a in args]
    code, _, err = cli(capsys, *args)
    assert code == 2
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1, err
    assert errors[0].startswith("eventswarm: error: ")
    assert needle in errors[0]
    assert "Traceback" not in err


def test_bad_toml_file(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\nduration = 3\n")
    code, _, err = cli(capsys, "run", str(bad))
    assert code == 2
    assert err.count("\n") == 1 and "bad.toml" in err and "TOML" in err


def test_unknown_key_in_file(capsys, tmp_path):
    bad = tmp_path / "typo.toml"
    bad.write_text("[radio]\nrange = 0.4\nairtme = 0.01\n")
    code, _, err = cli(capsys, "validate", str(bad))
    assert code == 2 and "radio.airtme" in err and "radio.airtime" in err


def test_too_many_static_robots_is_a_one_line_error(capsys, tmp_path):
    code, _, err = cli(
        capsys,
        "run",
        str(SCENARIOS / "real-robots.toml"),
        "--set",
        'policy="static"',
        "--set",
        "swarm.n=1400",
        "--set",
        "run.duration=1",
        "--out",
        str(tmp_path / "x"),
    )
    assert code == 2
    assert "error: no room for robot" in err and "Traceback" not in err


def test_scenarios_lists_every_shipped_file_with_a_line(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, out, _ = cli(capsys, "scenarios")
    assert code == 0
    lines = out.splitlines()
    shipped = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    assert [line.split()[0] for line in lines] == shipped
    assert any("Section V-A" in line for line in lines if line.startswith("paper-obstacle "))


def test_a_built_in_scenario_runs_by_name_from_any_directory(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(
        capsys,
        "run",
        "paper-open",
        "--set",
        "swarm.n=10",
        "--set",
        "run.duration=5",
        "--no-picture",
        "--no-progress",
    )
    assert code == 0, err
    # With overrides the default directory carries a digest of the resolved scenario.
    (run_dir,) = (tmp_path / "runs").glob("paper-open-seed0-*")
    assert (run_dir / "metrics.json").exists() and f"wrote runs/{run_dir.name}/" in out
    assert out.startswith("paper-open (seed 0")


def test_a_file_of_the_same_name_wins_over_the_built_in_one(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-open").write_text('name = "mine"\n[swarm]\nn = 7\n')
    code, out, _ = cli(capsys, "validate", "paper-open")
    assert code == 0 and "mine" in out and "7 robots" in out


def test_an_unknown_name_is_a_one_line_error(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, "validate", "paper-obstacles")
    assert code == 2
    assert err.count("\n") == 1 and "paper-obstacles" in err and "eventswarm scenarios" in err


def test_a_checkout_that_is_not_installed_finds_its_scenarios_too(monkeypatch):
    # Imported from a source tree, eventswarm.scenarios is not a package.
    from eventswarm.config import catalog

    if Path(catalog.__file__).resolve().parent != ROOT / "eventswarm":
        pytest.skip("eventswarm is imported from an installed copy, not from this checkout")

    def missing(name):
        raise ModuleNotFoundError(name)

    installed = list(catalog.builtin_scenarios())
    monkeypatch.setattr(catalog, "files", missing)
    assert (
        list(catalog.builtin_scenarios())
        == installed
        == sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    )


def test_a_grid_with_a_study_file_is_refused_in_one_line(tmp_path, capsys):
    code, _, err_text = cli(
        capsys,
        "sweep",
        str(ROOT / "scenarios" / "faults-study.toml"),
        "--grid",
        "swarm.n=5,6",
        "--out",
        str(tmp_path / "s"),
    )
    err = err_text.strip().splitlines()
    assert code == 2
    assert err[-1] == (
        "eventswarm: error: --grid cannot be combined with a study file; "
        "edit its [[study.grid]] tables"
    )
    assert not (tmp_path / "s").exists()


def test_the_fault_summary_says_more_or_fewer_round_trips_than_the_twin():
    from eventswarm.cli import _fault_effect

    base = {
        "faults.0.kind": "kill-beacons",
        "faults.0.at": 200.0,
        "faults.0.recovery_s": None,
        "faults.0.recovered": False,
        "faults.0.level_share": 0.25,
    }
    more = _fault_effect({**base, "faults.0.deficit": -114.5, "faults.0.deficit_share": -1.3}, 0)
    assert "114.5 more round trips than its twin (+130 %)" in more, more
    assert "-114.5" not in more and "fewer" not in more
    fewer = _fault_effect({**base, "faults.0.deficit": 335.0, "faults.0.deficit_share": 0.79}, 0)
    assert "335 fewer round trips than its twin (-79 %)" in fewer, fewer
    assert "not recovered by T, level 25 % of the time after the first window" in fewer
    same = _fault_effect({**base, "faults.0.deficit": 0.0, "faults.0.deficit_share": 0.0}, 0)
    assert "as many round trips as its twin" in same
