"""Sweeps: runs equal single runs, failed runs, resume after SIGKILL, refusal, a real Dask cluster, plots."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import OPEN, cli, read_results

#: Small runs that make round trips (random walk) and that do not (self-guided, too short).
SMALL = [
    "--set",
    "run.duration=40",
    "--grid",
    "swarm.n=8,12",
    "--grid",
    "policy=random-walk,self-guided",
]
EVENTSWARM = [sys.executable, "-c", "from eventswarm.cli import main; main()"]


def _runs(path: Path) -> list[str]:
    return sorted(p.name for p in (path / "runs").iterdir())


def test_a_run_in_a_sweep_equals_the_single_run(capsys, tmp_path):
    out = tmp_path / "sweep"
    code, text, err = cli(
        capsys,
        "sweep",
        OPEN,
        *SMALL,
        "--seeds",
        "2,5",
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-progress",
    )
    assert code == 0, err
    assert "8 runs" in text and "0 failed" in text
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 8 and set(table["status"]) == {"ok"}
    assert table["error"].isna().all()
    assert table["t_conv"].notna().any(), "the test needs some runs with a round trip"
    for n, policy, seed in ((12, "random-walk", 5), (8, "self-guided", 2)):
        single = tmp_path / f"single-{n}-{policy}-{seed}"
        code, _, err = cli(
            capsys,
            "run",
            OPEN,
            "--seed",
            str(seed),
            "--set",
            "run.duration=40",
            "--set",
            f"swarm.n={n}",
            "--set",
            f"policy={policy}",
            "--out",
            str(single),
            "--no-progress",
            "--no-picture",
        )
        assert code == 0, err
        run_dir = out / "runs" / f"swarm.n={n}_policy={policy}_seed={seed}"
        ours = json.loads((run_dir / "metrics.json").read_text())
        theirs = json.loads((single / "metrics.json").read_text())
        ours.pop("sim.wall_s")
        theirs.pop("sim.wall_s")
        assert ours == theirs
        assert (run_dir / "config.toml").read_text() == (single / "config.toml").read_text()
        for name in ("timeseries.parquet", "trips.parquet", "robots.parquet"):
            pd.testing.assert_frame_equal(
                pd.read_parquet(run_dir / name), pd.read_parquet(single / name)
            )
        # The table row is the run's metrics.json, with its grid values.
        row = table[table["run_dir"] == f"runs/{run_dir.name}"].iloc[0]
        assert row["swarm.n"] == n and row["policy"] == policy and row["seed"] == seed
        for key, value in theirs.items():
            assert (pd.isna(row[key]) and value is None) or row[key] == value, key
    # Pictures and snapshots are off by default in a sweep.
    assert not list(out.glob("runs/*/final.png")) and not list(out.glob("runs/*/snapshots.npz"))


def test_pictures_and_snapshots_on_request(capsys, tmp_path):
    out = tmp_path / "sweep"
    code, _, err = cli(
        capsys,
        "sweep",
        OPEN,
        "--set",
        "run.duration=5",
        "--set",
        "swarm.n=6",
        "--seeds",
        "2",
        "--out",
        str(out),
        "--workers",
        "1",
        "--picture",
        "--snapshots",
        "--no-progress",
    )
    assert code == 0, err
    assert (
        len(list(out.glob("runs/*/final.png"))) == 2
        and len(list(out.glob("runs/*/snapshots.npz"))) == 2
    )


def test_a_failing_run_becomes_a_failed_row_and_the_rest_finish(capsys, tmp_path):
    out = tmp_path / "sweep"
    # 200 static bodies of 20 cm do not fit the arena: the scenario validates, but placement raises.
    args = [
        "--set",
        "policy=static",
        "--set",
        "run.duration=5",
        "--set",
        "motion.diameter=0.2",
        "--grid",
        "swarm.n=5,200,7",
    ]
    code, text, err = cli(
        capsys,
        "sweep",
        OPEN,
        *args,
        "--seeds",
        "2",
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-progress",
    )
    assert code == 1
    assert "2 of 6 runs failed" in err and "Traceback" not in err
    assert "6 runs" in text
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 6
    failed = table[table["status"] == "failed"]
    assert sorted(failed["swarm.n"]) == [200, 200]
    assert failed["error"].str.contains("PlacementError: no room").all()
    assert failed["beacons.final"].isna().all()
    ok = table[table["status"] == "ok"]
    assert sorted(ok["swarm.n"]) == [5, 5, 7, 7] and (ok["beacons.final"] == ok["swarm.n"]).all()
    assert ok["error"].isna().all()
    # A failed run keeps its configuration, to be run again by hand.
    assert (out / "runs" / "swarm.n=200_seed=0" / "config.toml").exists()
    # Resuming does not run failed runs again unless asked.
    code, text, _ = cli(
        capsys, "sweep", OPEN, *args, "--seeds", "2", "--out", str(out), "--no-progress"
    )
    assert code == 1 and "6 already done, 0 run now" in text
    code, text, _ = cli(
        capsys,
        "sweep",
        OPEN,
        *args,
        "--seeds",
        "2",
        "--out",
        str(out),
        "--no-progress",
        "--retry-failed",
        "--workers",
        "1",
    )
    assert code == 1 and "4 already done, 2 run now" in text


def test_a_different_study_into_the_same_directory_is_refused(capsys, tmp_path):
    out = tmp_path / "sweep"
    args = [
        "sweep",
        OPEN,
        "--set",
        "run.duration=5",
        "--grid",
        "swarm.n=5,6",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert cli(capsys, *args, "--workers", "1")[0] == 0
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    for change in (["--seeds", "2"], ["--set", "radio.loss=0.1"], ["--grid", "policy=random-walk"]):
        code, _, err = cli(capsys, *args, *change)
        assert code == 2, change
        assert (
            "different study" in err
            and err.count("\n") == len([x for x in err.splitlines() if "warning" in x]) + 1
        )
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    # The same study again is a resume with nothing to do.
    code, text, _ = cli(capsys, *args)
    assert code == 0 and "2 already done, 0 run now" in text
    # A directory that is not a sweep is not written into either.
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    code, _, err = cli(capsys, "sweep", OPEN, "--out", str(other), "--no-progress")
    assert code == 2 and "not empty" in err and _runs_or_none(other) is None


def _runs_or_none(path: Path) -> list[str] | None:
    return _runs(path) if (path / "runs").exists() else None


def test_the_table_is_rebuilt_from_the_run_directories(capsys, tmp_path):
    out = tmp_path / "sweep"
    args = [
        "sweep",
        OPEN,
        "--set",
        "run.duration=5",
        "--grid",
        "swarm.n=5,6,7",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert cli(capsys, *args, "--workers", "1")[0] == 0
    first = read_results(out)
    (out / "results.parquet").unlink()
    victim = out / "runs" / "swarm.n=6_seed=0"
    for f in victim.iterdir():
        f.unlink()
    victim.rmdir()
    code, text, _ = cli(capsys, *args, "--workers", "1")
    assert code == 0 and "2 already done, 1 run now" in text
    pd.testing.assert_frame_equal(read_results(out), first)


@pytest.mark.slow
def test_resume_after_sigkill_ends_with_every_run_exactly_once(capsys, tmp_path):
    args = [
        "sweep",
        OPEN,
        "--set",
        "run.duration=60",
        "--set",
        "policy=random-walk",
        "--grid",
        "swarm.n=10,12,14,16,18",
        "--seeds",
        "2",
        "--no-progress",
    ]
    whole = tmp_path / "whole"
    assert cli(capsys, *args, "--out", str(whole), "--workers", "2")[0] == 0
    expected = _runs(whole)
    assert len(expected) == 10

    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [*EVENTSWARM, *args, "--out", str(out), "--workers", "1"],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            done = (
                [p for p in (out / "runs").glob("*") if not p.name.startswith(".")]
                if (out / "runs").exists()
                else []
            )
            if len(done) >= 2:
                break
            time.sleep(0.05)
        # The sweep's whole process group: the sweep and its workers.
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    finished = [p.name for p in (out / "runs").iterdir() if not p.name.startswith(".")]
    assert 2 <= len(finished) < 10, "the kill must land in the middle of the sweep"
    assert not (out / "results.parquet").exists()

    code, text, err = cli(capsys, *args, "--out", str(out), "--workers", "2")
    assert code == 0, err
    assert f"{len(finished)} already done, {10 - len(finished)} run now" in text
    assert _runs(out) == expected  # every run once, no temporary directory left
    pd.testing.assert_frame_equal(read_results(out), read_results(whole))


def test_plot_draws_means_over_seeds(capsys, tmp_path):
    out = tmp_path / "sweep"
    args = [
        "sweep",
        OPEN,
        *SMALL,
        "--seeds",
        "3",
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-progress",
    ]
    assert cli(capsys, *args)[0] == 0
    code, text, err = cli(
        capsys,
        "plot",
        str(out),
        "--x",
        "swarm.n",
        "--y",
        "radio.sent",
        "--hue",
        "policy",
        "--format",
        "svg",
    )
    assert code == 0, err
    figure = out / "radio.sent-vs-swarm.n.svg"
    assert figure.exists() and figure.stat().st_size > 1000
    summary = pd.read_csv(figure.with_suffix(".csv"))
    assert len(summary) == 4
    # Oracle: the means straight from the runs' metrics.json files.
    for _, row in summary.iterrows():
        sent = [
            json.loads(
                (
                    out
                    / "runs"
                    / f"swarm.n={row['swarm.n']}_policy={row['policy']}_seed={s}"
                    / "metrics.json"
                ).read_text()
            )["radio.sent"]
            for s in range(3)
        ]
        assert row["radio.sent.mean"] == pytest.approx(sum(sent) / 3)
        assert row["radio.sent.count"] == 3
    code, _, err = cli(capsys, "plot", str(out), "--y", "no.such.metric")
    assert code == 2 and "no.such.metric" in err
    code, _, err = cli(capsys, "plot", str(tmp_path))
    assert code == 2 and "results.parquet" in err


def test_an_unreachable_scheduler_fails_quickly_with_status_2(capsys, tmp_path):
    pytest.importorskip("distributed")
    start = time.monotonic()
    code, _, err = cli(
        capsys,
        "sweep",
        OPEN,
        "--set",
        "run.duration=5",
        "--out",
        str(tmp_path / "d"),
        "--scheduler",
        "tcp://127.0.0.1:9",
        "--timeout",
        "2",
        "--no-progress",
    )
    assert code == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert len([line for line in err.splitlines() if "warning" not in line]) == 1
    assert time.monotonic() - start < 30
    assert not (tmp_path / "d").exists()


def test_a_dask_cluster_gives_the_local_table_row_for_row(capsys, tmp_path, dask_cluster):
    args = ["sweep", OPEN, *SMALL, "--seeds", "2", "--no-progress"]
    local = tmp_path / "local"
    assert cli(capsys, *args, "--out", str(local), "--workers", "2")[0] == 0
    remote = tmp_path / "dask"
    code, text, err = cli(
        capsys, *args, "--out", str(remote), "--scheduler", dask_cluster, "--timeout", "30"
    )
    assert code == 0, err
    assert "8 runs" in text
    assert _runs(remote) == _runs(local)
    pd.testing.assert_frame_equal(read_results(remote), read_results(local))


def test_progress_bar_only_when_asked_or_on_a_terminal(capsys, tmp_path):
    args = [
        "sweep",
        OPEN,
        "--set",
        "run.duration=5",
        "--set",
        "swarm.n=6",
        "--seeds",
        "2",
        "--workers",
        "1",
    ]
    # Under pytest standard error is not a terminal: quiet by default.
    code, _, err = cli(capsys, *args, "--out", str(tmp_path / "quiet"))
    assert code == 0 and "run/s" not in err and "/2 [" not in err
    code, _, err = cli(capsys, *args, "--out", str(tmp_path / "bar"), "--progress")
    assert code == 0 and "/2 [" in err and "failed=0" in err


def test_seeds_and_set_on_the_command_line_apply_to_a_study_file(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(
        f'[study]\nscenario = "{OPEN}"\nseeds = 4\nset = {{ "swarm.n" = 6 }}\n'
        '[[study.grid]]\nlabel = "g"\n"radio.loss" = [0.0, 0.2]\n'
        '[study.plot]\nx = "radio.loss"\ny = ["radio.sent"]\n'
    )
    out = tmp_path / "sweep"
    code, text, err = cli(
        capsys,
        "sweep",
        str(study),
        "--seeds",
        "3,5",
        "--set",
        "run.duration=5",
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    )
    assert code == 0, err
    assert _runs(out) == [
        "radio.loss=0.0_seed=3",
        "radio.loss=0.0_seed=5",
        "radio.loss=0.2_seed=3",
        "radio.loss=0.2_seed=5",
    ]
    table = pd.read_parquet(out / "results.parquet")
    assert (
        (table["n"] == 6).all() and (table["duration"] == 5.0).all() and set(table["grid"]) == {"g"}
    )
    # `eventswarm plot DIR` takes the study file's [study.plot] defaults.
    code, text, err = cli(capsys, "plot", str(out))
    assert code == 0, err
    assert (out / "radio.sent-vs-radio.loss.png").exists()
    summary = pd.read_csv(out / "radio.sent-vs-radio.loss.csv")
    assert list(summary["radio.loss"]) == [0.0, 0.2] and list(summary["radio.sent.count"]) == [2, 2]


def test_a_run_directory_appears_only_once_complete(tmp_path):
    from eventswarm.studies.runs import expand
    from eventswarm.studies.study import study_from_args
    from eventswarm.studies.sweep import sweep
    from eventswarm.studies.tasks import run_task

    study = study_from_args(OPEN, ["swarm.n=5,6"], 1, ["run.duration=5"])
    runs, _ = expand(study)
    out = tmp_path / "sweep"

    def crash_while_writing(todo, pictures, snapshots):
        run_id, files = run_task(todo[0])
        # A file that cannot be written, after the others: the sweep dies in the middle of a run.
        yield run_id, {**files, "missing/partial": b""}

    with pytest.raises(OSError):
        sweep(study, runs, out, executor=crash_while_writing)
    # Nothing of it is in runs/: its temporary directory was removed, and no run directory made.
    assert list((out / "runs").iterdir()) == []

    def in_process(todo, pictures, snapshots):
        for run in todo:
            yield run_task(run, pictures, snapshots)

    summary = sweep(study, runs, out, executor=in_process)
    assert (summary.skipped, summary.done, summary.failed) == (0, 2, 0)
    assert _runs(out) == sorted(r.run_id for r in runs)


ARGS = ["sweep", OPEN, "--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


def test_a_half_created_study_directory_is_finished(capsys, tmp_path):
    out = tmp_path / "study"
    # What a full disk while writing study.toml used to leave: runs/ and an empty temporary file.
    (out / "runs").mkdir(parents=True)
    (out / ".tmp-study.toml").write_bytes(b"")
    code, text, err = cli(capsys, *ARGS, "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "1 runs (0 already done, 1 run now), 0 failed" in text
    assert (out / "study.toml").stat().st_size > 0 and not (out / ".tmp-study.toml").exists()


def test_a_directory_with_anything_else_is_still_refused(capsys, tmp_path):
    out = tmp_path / "study"
    (out / "runs" / "x").mkdir(parents=True)
    (out / ".tmp-study.toml").write_bytes(b"")
    code, _, err = cli(capsys, *ARGS, "--out", str(out), "--workers", "1")
    assert code == 2 and "not empty and holds no study.toml" in err
    assert sorted(p.name for p in out.rglob("*")) == [".tmp-study.toml", "runs", "x"]


@pytest.mark.slow
def test_a_sweep_stopped_by_ctrl_c_leaves_nothing_in_the_temporary_directory(tmp_path):
    from helpers.procs import EVENTSWARM, wait_for

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "study"
    args = ["sweep", OPEN, "--set", "swarm.n=50", "--set", "run.duration=400", "--seeds", "8"]
    proc = subprocess.Popen(
        [*EVENTSWARM, *args, "--workers", "2", "--no-progress", "--out", str(out)],
        env={**os.environ, "TMPDIR": str(tmp)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        # A first run is stored: both workers are now simulating the next ones (runs take
        # seconds), and are stopped in the middle of them.
        runs = out / "runs"
        wait_for(lambda: runs.is_dir() and any(p.name[0] != "." for p in runs.iterdir()), 600)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C sends: the whole process group
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert [p.name for p in tmp.iterdir() if "eventswarm" in p.name] == []
