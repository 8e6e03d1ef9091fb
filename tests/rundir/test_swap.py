"""The run directory (``eventswarm/rundir.py``), on real files and processes.

``--out`` replaces only a run directory this package wrote; a run directory is the run its
manifest names; leftovers of killed writers are removed once their writer is provably dead;
names from user input become safe file names; resumes check what is on disk, and damaged run
directories are redone and said so (a sweep's run directories are truncated, corrupted and
deleted from, then the sweep is started again).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import OPEN, cli, read_results

from eventswarm.cli import main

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
    whole = read_results(out)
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
    pd.testing.assert_frame_equal(read_results(out), whole)
    # Every directory is complete again: a further resume has nothing to do.
    code, text, err = _call(capsys, *ARGS, "--out", str(out))
    assert code == 0 and "7 already done, 0 run now" in text
    assert not [line for line in err if "incomplete" in line]


def test_a_table_rebuilt_over_damaged_directories_leaves_them_out(tmp_path):
    from eventswarm.studies.results import results_table
    from eventswarm.studies.runs import expand
    from eventswarm.studies.study import study_from_args
    from eventswarm.studies.sweep import sweep
    from eventswarm.studies.tasks import run_task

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
    from eventswarm.rundir.files import read_run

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
    from eventswarm.rundir.manifest import problem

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


TINY = ["--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


RUN_TINY = ["run", OPEN, *TINY, "--no-picture"]


def _call_without_out_warning(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return (
        int(exc.value.code),
        out,
        [line for line in err.splitlines() if "warning: out" not in line],
    )


def _listing(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


@pytest.mark.parametrize(
    "files",
    [
        {"config.toml": "x\n", "notes.txt": "precious\n"},  # a project that holds a config.toml
        {"manifest.json": "{}\n", "index.html": "<html>\n"},  # a web folder
        {"manifest.json": '{"files": {}}\n', "notes.txt": "mine\n"},  # a manifest of old
    ],
)
def test_run_out_never_replaces_a_directory_it_did_not_write(capsys, tmp_path, files):
    target = tmp_path / "proj"
    target.mkdir()
    for name, text in files.items():
        (target / name).write_text(text)
    before = _listing(target)
    code, out, err = _call_without_out_warning(capsys, *RUN_TINY, "--out", str(target))
    # Refused before simulating: no summary, one line, exit 2, nothing touched.
    assert code == 2 and out == "" and len(err) == 1, err
    assert "not a run directory written by eventswarm" in err[0]
    assert _listing(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["proj"]


def test_run_out_replaces_its_own_run_but_not_once_a_user_file_is_added(capsys, tmp_path):
    target = tmp_path / "run"
    assert _call_without_out_warning(capsys, *RUN_TINY, "--out", str(target))[0] == 0
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["written_by"] == "eventswarm" and manifest["kind"] == "run"
    assert manifest["identity"]["seed"] == 0 and manifest["identity"]["scenario"] == "paper-open"
    # What view and plot write into a run directory is the run's own: replaced with it.
    (target / "view.html").write_text("<html>")
    assert _call_without_out_warning(capsys, *RUN_TINY, "--seed", "1", "--out", str(target))[0] == 0
    assert not (target / "view.html").exists()
    assert json.loads((target / "manifest.json").read_text())["identity"]["seed"] == 1
    (target / "notes.txt").write_text("mine")
    code, out, err = _call_without_out_warning(capsys, *RUN_TINY, "--out", str(target))
    assert code == 2 and out == "" and "not a run directory written by eventswarm" in err[0]
    assert (target / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("out", [".", "nox/..", "nox/../."])
def test_run_out_dot_is_one_line_before_simulating_and_leaves_nothing(
    capsys, tmp_path, monkeypatch, out
):
    monkeypatch.chdir(tmp_path)
    code, text, err = _call_without_out_warning(capsys, *RUN_TINY, "--out", out)
    assert code == 2 and text == "" and len(err) == 1, err
    assert "name the run directory itself, not . or .." in err[0]
    assert list(tmp_path.iterdir()) == []


def test_run_out_creates_missing_parents_only_when_it_writes(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # a/../b is b: no directory a is left behind.
    assert _call_without_out_warning(capsys, *RUN_TINY, "--out", "a/../b")[0] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b"]
    assert _call_without_out_warning(capsys, *RUN_TINY, "--out", "c/d/run")[0] == 0
    assert (tmp_path / "c" / "d" / "run" / "manifest.json").is_file()


def _killed_writer(final: Path, role: str = "tmp") -> Path:
    proc = subprocess.run(
        [sys.executable, "-c", KILLED_WRITER, str(final), role], capture_output=True, text=True
    )
    assert proc.returncode == -signal.SIGKILL
    left = Path(proc.stdout.strip())
    assert left.is_dir() and left.parent == final.parent
    return left


SWEEP = ["sweep", OPEN, *TINY, "--workers", "2"]


def _edit_manifest(run_dir: Path, edit) -> None:
    path = run_dir / "manifest.json"
    manifest = json.loads(path.read_text())
    edit(manifest)
    path.write_text(json.dumps(manifest))


def test_every_damaged_copied_or_replaced_run_directory_is_redone(capsys, tmp_path):
    out = tmp_path / "study"
    code, _, err = _call_without_out_warning(capsys, *SWEEP, "--seeds", "12", "--out", str(out))
    assert code == 0, err
    whole = read_results(out)
    runs = out / "runs"
    d = [runs / f"seed={k}" for k in range(12)]
    # Manifest deleted, a Parquet file garbled: no manifest, nothing can be verified.
    (d[0] / "manifest.json").unlink()
    (d[0] / "trips.parquet").write_bytes(b"garbled")
    # A manifest of no files, and metrics.json deleted.
    (d[1] / "manifest.json").write_text('{"files": {}}')
    (d[1] / "metrics.json").unlink()
    # Manifest deleted, metrics that are not numbers.
    (d[2] / "manifest.json").unlink()
    metrics = json.loads((d[2] / "metrics.json").read_text())
    (d[2] / "metrics.json").write_text(json.dumps({**metrics, "round_trips": "lots"}))
    # The entry of metrics.json dropped from the manifest, metrics.json not a table.
    for k, text in ((3, "{not json"), (4, "[1,2]")):
        _edit_manifest(d[k], lambda m: m["files"].pop("metrics.json"))
        (d[k] / "metrics.json").write_text(text)
    _edit_manifest(d[5], lambda m: m["files"].__setitem__("metrics.json", 5))
    (d[6] / "stray.txt").write_text("not the run's")
    # Another seed's run directory, copied, and linked.
    shutil.rmtree(d[7])
    shutil.copytree(d[8], d[7])
    shutil.rmtree(d[9])
    d[9].symlink_to(d[8].name)
    # A file in the place of a run directory, and a link to an incomplete directory outside.
    shutil.rmtree(d[10])
    d[10].write_text("x")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("keep")
    shutil.rmtree(d[11])
    d[11].symlink_to(elsewhere)

    code, text, err = _call_without_out_warning(capsys, *SWEEP, "--seeds", "12", "--out", str(out))
    assert code == 0, err
    assert "12 runs (1 already done, 11 run now), 0 failed" in text
    warned = {line.split("/runs/")[1].split(" ")[0]: line for line in err if "incomplete" in line}
    assert sorted(warned) == sorted(f"seed={k}" for k in range(12) if k != 8)
    assert "another run" in warned["seed=7"] and "symbolic link" in warned["seed=9"]
    assert "stray.txt is not in its manifest.json" in warned["seed=6"]
    pd.testing.assert_frame_equal(read_results(out), whole)
    # Every place holds a real run directory of its own run; the link's target is untouched.
    for k, run_dir in enumerate(d):
        assert run_dir.is_dir() and not run_dir.is_symlink()
        assert json.loads((run_dir / "sweep.json").read_text())["seed"] == k
    assert _listing(elsewhere) == {"keep.txt": b"keep"}
    # Complete again: a further resume has nothing to do.
    code, text, err = _call_without_out_warning(capsys, *SWEEP, "--seeds", "12", "--out", str(out))
    assert code == 0 and "12 already done, 0 run now" in text
    assert not [line for line in err if "incomplete" in line]


def test_a_run_directory_copied_from_another_study_is_redone(capsys, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert _call_without_out_warning(capsys, *SWEEP, "--out", str(a))[0] == 0
    assert _call_without_out_warning(capsys, *SWEEP, "--set", "swarm.n=11", "--out", str(b))[0] == 0
    shutil.rmtree(b / "runs" / "seed=0")
    shutil.copytree(a / "runs" / "seed=0", b / "runs" / "seed=0")  # same run id, other scenario
    code, text, err = _call_without_out_warning(
        capsys, *SWEEP, "--set", "swarm.n=11", "--out", str(b)
    )
    assert code == 0 and "1 run now" in text
    assert any("scenario_digest" in line for line in err)
    assert list(read_results(b)["n"]) == [11]


def _two_scenarios(tmp_path: Path, first: str, second: str) -> Path:
    text = Path(OPEN).read_text()
    for file, name in (("a.toml", first), ("b.toml", second)):
        (tmp_path / file).write_text(text.replace('name = "paper-open"', f'name = "{name}"', 1))
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nscenario = ["a.toml", "b.toml"]\nseeds = 1\n'
        'set = { "swarm.n" = 10, "run.duration" = 10 }\n'
    )
    return study


def test_a_scenario_named_like_a_temporary_keeps_its_run(capsys, tmp_path):
    # In this order, on one worker, run .tmp-x is stored first, then run x (whose temporary
    # name was once .tmp-x_seed=0).
    study = _two_scenarios(tmp_path, ".tmp-x", "x")
    out = tmp_path / "o"
    argv = ["sweep", str(study), "--out", str(out), "--no-progress", "--workers", "1"]
    code, text, err = _call_without_out_warning(capsys, *argv)
    assert code == 0, err
    assert "2 runs (0 already done, 2 run now), 0 failed" in text
    table = pd.read_parquet(out / "results.parquet")
    assert sorted(table["scenario"]) == [".tmp-x", "x"] and set(table["status"]) == {"ok"}
    assert not any(p.name.startswith(".") for p in (out / "runs").iterdir())
    code, text, err = _call_without_out_warning(capsys, *argv)
    assert code == 0 and "2 already done, 0 run now" in text


def _call_without_warnings(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    err = "".join(line for line in err.splitlines(True) if "warning:" not in line)
    return int(exc.value.code), out, err


@pytest.mark.parametrize("name", ["../../x", "/abs/x", "a\\nb", "a\\u0000b"])
def test_a_scenario_name_never_leads_outside_runs(capsys, tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    code, text, err = _call_without_warnings(
        capsys, "run", OPEN, *TINY, "--no-picture", "--set", f'name="{name}"'
    )
    assert code == 0, err
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert [p.name for p in tmp_path.iterdir()] == ["runs"]
    assert "/" not in run_dir.name and "\n" not in run_dir.name and "\0" not in run_dir.name
    assert not run_dir.name.startswith(".")
    assert f"wrote runs/{run_dir.name}/" in text


def test_an_unusable_out_is_refused_before_simulating(capsys, tmp_path):
    start = time.monotonic()
    # A run of about a minute if it were simulated.
    long = ["--set", "swarm.n=10", "--set", "run.duration=400000", "--no-progress"]
    code, text, err = _call_without_warnings(
        capsys, "run", OPEN, *long, "--out", str(tmp_path / ("x" * 300))
    )
    assert code == 2 and text == "" and "run directory names take at most 200" in err
    assert err.count("\n") == 1 and time.monotonic() - start < 20
    assert list(tmp_path.iterdir()) == []


def test_config_toml_records_the_seed_and_reproduces_the_run(capsys, open_run, tmp_path):
    config = open_run / "config.toml"
    assert config.read_text().startswith("seed = 4\n")
    again = tmp_path / "again"
    code, out, err = cli(capsys, "run", str(config), "--out", str(again), "--no-progress")
    assert code == 0, err
    assert "(seed 4," in out
    first = json.loads((open_run / "metrics.json").read_text())
    second = json.loads((again / "metrics.json").read_text())
    first.pop("sim.wall_s"), second.pop("sim.wall_s")
    assert first == second
    # --seed still wins over the recorded seed.
    code, out, _ = cli(
        capsys, "run", str(config), "--seed", "1", "--out", str(tmp_path / "s1"), "--no-progress"
    )
    assert code == 0 and "(seed 1," in out


RUN_NO_PICTURE = ["run", OPEN, *TINY, "--no-picture"]


def _call_without_out_warning(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return (
        int(exc.value.code),
        out,
        [line for line in err.splitlines() if "warning: out" not in line],
    )


def _write_many(args: tuple[object, str, int]) -> int:
    from eventswarm.api import write_run

    result, out, times = args
    errors = 0
    for _ in range(times):
        try:
            write_run(result, out, picture=False, snapshots=False)
        except Exception:
            errors += 1
    return errors


def test_concurrent_writers_into_one_out_lose_no_run(tmp_path):
    from eventswarm.config.scenario import load_scenario
    from eventswarm.run import simulate
    from eventswarm.rundir.manifest import problem

    sc, _ = load_scenario(OPEN, ["swarm.n=10", "run.duration=10"])
    result = simulate(sc, 0)
    out = str(tmp_path / "run")
    with multiprocessing.get_context("fork").Pool(4) as pool:
        errors = pool.map(_write_many, [(result, out, 15)] * 4)
    assert errors == [0, 0, 0, 0]
    assert problem(out) is None
    # Nothing of the writers is left beside it.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


KILLED_WRITER = (
    "import os, signal, sys\n"
    "from pathlib import Path\n"
    "from eventswarm.rundir.swap import temp_path\n"
    "tmp = temp_path(Path(sys.argv[1]), sys.argv[2])\n"
    "tmp.mkdir()\n"
    "(tmp / 'trips.parquet').write_bytes(b'x' * 1000)\n"
    "print(tmp, flush=True)\n"
    "os.kill(os.getpid(), signal.SIGKILL)\n"
)


def test_leftovers_of_killed_writers_are_removed_and_live_ones_kept(capsys, tmp_path):
    from eventswarm.rundir.swap import temp_path

    final = tmp_path / "run"
    dead = [_killed_writer(final), _killed_writer(tmp_path / "other", "old")]
    live = temp_path(final)  # this process's: alive
    live.mkdir()
    foreign = tmp_path / (".eventswarm-tmp-00000000-1-00000000-" + "run")  # another host's
    foreign.mkdir()
    legacy = tmp_path / f".tmp-run-{os.getpid()}"  # not provably anyone's: kept
    legacy.mkdir()
    assert _call_without_out_warning(capsys, *RUN_NO_PICTURE, "--out", str(final))[0] == 0
    assert not any(p.exists() for p in dead)
    assert live.is_dir() and foreign.is_dir() and legacy.is_dir()


def test_read_run_refuses_a_directory_that_is_not_a_complete_run(capsys, tmp_path):
    from eventswarm.rundir.files import read_run
    from eventswarm.rundir.swap import RunDirError

    out = tmp_path / "run"
    assert _call_without_out_warning(capsys, *RUN_NO_PICTURE, "--out", str(out))[0] == 0
    assert read_run(out).seed == 0
    (out / "extra.parquet").write_bytes((out / "trips.parquet").read_bytes())
    with pytest.raises(RunDirError, match="extra.parquet is not in its manifest.json"):
        read_run(out)
    (out / "extra.parquet").unlink()
    (out / "manifest.json").unlink()
    with pytest.raises(RunDirError, match="no manifest.json"):
        read_run(out)
