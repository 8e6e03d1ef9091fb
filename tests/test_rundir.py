"""Resumes check what is on disk: damaged run directories are redone and said so, never a crash.

Real files: a sweep's run directories are truncated, corrupted and deleted from,
then the sweep is started again.
"""

from __future__ import annotations

import pandas as pd
import pytest
from helpers import SCENARIOS, results_table

from eventswarm.cli import main

OPEN = str(SCENARIOS / "paper-open.toml")
ARGS = [
    "sweep",
    OPEN,
    "--set",
    "swarm.n=10",
    "--set",
    "run.duration=10",
    "--grid",
    "swarm.n=10,11,12,13,14,15,16",
    "--workers",
    "2",
    "--no-progress",
]


def _call(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, [line for line in err.splitlines() if "step" not in line]


@pytest.mark.slow
def test_damaged_run_directories_are_redone_and_reported(capsys, tmp_path):
    out = tmp_path / "study"
    code, _, err = _call(capsys, *ARGS, "--out", str(out))
    assert code == 0, err
    whole = results_table(out)
    runs = out / "runs"
    metrics = runs / "swarm.n=10_seed=0" / "metrics.json"
    metrics.write_bytes(metrics.read_bytes()[:40])  # truncated
    (runs / "swarm.n=11_seed=0" / "metrics.json").write_bytes(b"\xff\xfe{}")  # not UTF-8
    (runs / "swarm.n=12_seed=0" / "metrics.json").write_text("[]")  # not a table
    (runs / "swarm.n=13_seed=0" / "config.toml").unlink()
    (runs / "swarm.n=14_seed=0" / "trips.parquet").unlink()
    (runs / "swarm.n=15_seed=0" / "manifest.json").write_text("{")
    # Without a manifest (cut short, or of a version before manifests) nothing can be verified.
    (runs / "swarm.n=16_seed=0" / "manifest.json").unlink()
    code, text, err = _call(capsys, *ARGS, "--out", str(out))
    assert code == 0, err
    assert "7 runs (0 already done, 7 run now), 0 failed" in text
    warnings = [line for line in err if "incomplete" in line]
    assert len(warnings) == 7 and all("running it again" in w for w in warnings)
    assert "swarm.n=10_seed=0 is incomplete (metrics.json has 40 bytes" in warnings[0]
    assert "(metrics.json has 4 bytes" in warnings[1] and "(metrics.json has 2 bytes" in warnings[2]
    assert "(config.toml is missing)" in warnings[3]
    assert "(trips.parquet is missing)" in warnings[4]
    assert "(unreadable manifest.json)" in warnings[5]
    assert "(no manifest.json (it is written last))" in warnings[6]
    pd.testing.assert_frame_equal(results_table(out), whole)
    # Every directory is complete again: a further resume has nothing to do.
    code, text, err = _call(capsys, *ARGS, "--out", str(out))
    assert code == 0 and "7 already done, 0 run now" in text
    assert not [line for line in err if "incomplete" in line]


def test_a_table_rebuilt_over_damaged_directories_leaves_them_out(tmp_path):
    from eventswarm.studies.study import expand, study_from_args
    from eventswarm.studies.sweep import results_table, run_task, sweep

    study = study_from_args(OPEN, ["swarm.n=5,6"], 1, ["run.duration=5"])
    runs, _ = expand(study)

    def in_process(todo, pictures, snapshots):
        for run in todo:
            yield run_task(run, pictures, snapshots)

    out = tmp_path / "study"
    sweep(study, runs, out, executor=in_process)
    (out / "runs" / runs[0].run_id / "metrics.json").write_text("[]")
    assert list(results_table(runs, out)["run_dir"]) == [f"runs/{runs[1].run_id}"]


RUN = ["run", OPEN, "--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


def test_a_rerun_replaces_the_whole_run_directory(capsys, tmp_path):
    from eventswarm.run import read_run

    out = tmp_path / "run"
    code, _, err = _call(capsys, *RUN, "--set", "run.log_links=true", "--out", str(out))
    assert code == 0, err
    assert (out / "links.parquet").exists() and (out / "final.png").exists()
    code, _, err = _call(capsys, *RUN, "--no-picture", "--out", str(out))
    assert code == 0, err
    # Only the files of the second run, and nothing left beside it.
    assert not (out / "links.parquet").exists() and not (out / "final.png").exists()
    assert read_run(out).links is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    from eventswarm.rundir import problem

    assert problem(out) is None


def test_default_run_directories_of_different_overrides_do_not_collide(
    capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    base = ["run", OPEN, "--set", "run.duration=10", "--no-progress", "--no-picture"]
    wrote = []
    for n in (10, 11, 10):
        code, text, err = _call(capsys, *base, "--set", f"swarm.n={n}")
        assert code == 0, err
        wrote.append(text.splitlines()[-1])
    assert wrote[0] == wrote[2] != wrote[1]
    assert wrote[0].startswith("  wrote runs/paper-open-seed0-")
    assert len(list((tmp_path / "runs").iterdir())) == 2


def test_a_directory_that_is_not_a_run_is_refused_before_simulating(capsys, tmp_path):
    keep = tmp_path / "keep"
    (keep / "sub").mkdir(parents=True)
    (keep / "notes.txt").write_text("mine")
    code, text, err = _call(capsys, *RUN, "--out", str(keep))
    assert code == 2 and text == "" and "not a run directory" in err[-1]
    assert sorted(p.name for p in keep.rglob("*")) == ["notes.txt", "sub"]
