"""``eventswarm run``, ``validate`` and ``scenarios`` (``eventswarm/cli/run.py``): what they write and print, and one-line errors."""

from __future__ import annotations

import json

import pytest
from helpers import SCENARIOS, cli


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


def test_run_on_a_study_file_says_to_use_sweep(capsys):
    code, _, err = cli(capsys, "run", "faults-study", "--no-progress")
    assert code == 2 and err.count("\n") == 1
    assert "study file" in err and "eventswarm sweep faults-study --out DIR" in err


def test_table_one_warnings_are_one_line_on_run_and_in_full_in_validate(capsys, open_run):
    code, _, err = cli(
        capsys,
        "run",
        "paper-obstacle",
        "--set",
        "run.duration=2",
        "--out",
        str(open_run.parent / "w"),
    )
    assert code == 0
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1, err
    assert "eventswarm validate paper-obstacle" in warnings[0] and "docs/model.md" in warnings[0]
    assert "Assumption" not in warnings[0] and "(2.2)" in warnings[0]
    code, _, err = cli(capsys, "validate", "paper-obstacle")
    full = [line for line in err.splitlines() if "warning" in line]
    assert code == 0 and len(full) == 3 and all("outside paper Assumption" in w for w in full)
