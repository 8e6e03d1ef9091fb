"""Names and paths from user input become safe file names, checked before simulating."""

from __future__ import annotations

import time

import pandas as pd
import pytest
from helpers import SCENARIOS

from eventswarm.cli import main
from eventswarm.config.scenario import load_scenario, scenario_to_dict
from eventswarm.studies.study import flatten, run_id

OPEN = str(SCENARIOS / "paper-open.toml")
TINY = ["--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


def _call(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    err = "".join(line for line in err.splitlines(True) if "warning:" not in line)
    return int(exc.value.code), out, err


def test_a_run_id_of_many_grid_keys_fits_a_file_name(capsys, tmp_path):
    sc, _ = load_scenario(OPEN)
    values = flatten(scenario_to_dict(sc))
    prefixes = ("radio.", "algorithm.", "clock.")
    keys = [k for k, v in values.items() if isinstance(v, float) and k.startswith(prefixes)][:14]
    grid = [f"--grid={k}={values[k]!r}" for k in keys]
    point = {k: values[k] for k in keys}
    assert len(keys) == 14 and len(run_id(point, 0)) <= 200
    assert len("_".join(f"{k}={v!r}" for k, v in point.items())) > 255, "the test needs a long id"
    out = tmp_path / "study"
    args = ["sweep", OPEN, *TINY, *grid, "--out", str(out), "--workers", "1"]
    code, text, err = _call(capsys, *args)
    assert code == 0, err
    (run_dir,) = (out / "runs").iterdir()
    assert run_dir.name.endswith("_seed=0") and len(run_dir.name.encode()) <= 200
    assert pd.read_parquet(out / "results.parquet")["status"].tolist() == ["ok"]
    code, text, err = _call(capsys, *args)
    assert code == 0 and "1 already done, 0 run now" in text


@pytest.mark.parametrize("name", ["../../x", "/abs/x", "a\\nb", "a\\u0000b"])
def test_a_scenario_name_never_leads_outside_runs(capsys, tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    code, text, err = _call(capsys, "run", OPEN, *TINY, "--no-picture", "--set", f'name="{name}"')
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
    code, text, err = _call(capsys, "run", OPEN, *long, "--out", str(tmp_path / ("x" * 300)))
    assert code == 2 and text == "" and "run directory names take at most 200" in err
    assert err.count("\n") == 1 and time.monotonic() - start < 20
    assert list(tmp_path.iterdir()) == []
