"""``eventswarm sweep`` and ``plot`` (``eventswarm/cli/studies.py``): a run directory's time series, damaged or missing directories in one line, the picture flags."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest
from helpers import OPEN, ROOT, cli

from eventswarm.cli import main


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


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """A sweep of 4 short random-walk runs of paper-open: N = 8 and 12, seeds 0 and 2.

    In 30 s, seed 0 of N = 8 makes no round trip: its navigation delay is null,
    so the point N = 8 is the mean of 1 run and N = 12 of 2 (checked where used).
    """
    out = tmp_path_factory.mktemp("viewers") / "sweep"
    argv = ["sweep", OPEN, "--set", "run.duration=30", "--grid", "swarm.n=8,12"]
    argv += ["--grid", "policy=random-walk", "--seeds", "0,2", "--out", str(out)]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--workers", "1", "--no-progress"])
    assert exc.value.code == 0
    return out


def _copy(src: Path, dst: Path, manifest: bool = True) -> Path:
    shutil.copytree(src, dst)
    if not manifest:
        (dst / "manifest.json").unlink()
    return dst


def _garble(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[100:200] = b"x" * 100
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "no-manifest"])
def test_plot_of_a_run_with_a_garbled_time_series_is_one_line(
    capsys, obstacle_run, tmp_path, manifest
):
    bad = _copy(obstacle_run, tmp_path / "bad", manifest)
    _garble(bad / "timeseries.parquet")
    err = _one_line_error(*cli(capsys, "plot", bad)[::2])
    # The manifest is read first; without one, the directory is not eventswarm's run.
    assert ("damaged: timeseries.parquet" if manifest else "not a run directory written by") in err


@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "no-manifest"])
def test_plot_of_a_run_whose_metrics_are_a_list_is_one_line(
    capsys, obstacle_run, tmp_path, manifest
):
    bad = _copy(obstacle_run, tmp_path / "bad", manifest)
    (bad / "metrics.json").write_text("[]")
    err = _one_line_error(*cli(capsys, "plot", bad)[::2])
    assert ("metrics.json" if manifest else "not a run directory written by") in err
    assert not list(bad.glob("*.png"))


def test_plot_of_a_sweep_with_a_garbled_table_is_one_line(capsys, sweep_dir, tmp_path):
    bad = tmp_path / "sweep"
    shutil.copytree(sweep_dir, bad)
    _garble(bad / "results.parquet")
    err = _one_line_error(*cli(capsys, "plot", bad)[::2])
    assert "results.parquet: cannot read it" in err
    pd.DataFrame({"a": [1]}).to_parquet(bad / "results.parquet")
    err = _one_line_error(*cli(capsys, "plot", bad)[::2])
    assert "not a sweep's results table" in err


@pytest.mark.parametrize("where", ["nowhere", "file"])
def test_plot_of_a_missing_directory_speaks_the_package_words(
    capsys, obstacle_run, tmp_path, where
):
    target = tmp_path / "nowhere" if where == "nowhere" else obstacle_run / "config.toml"
    err = _one_line_error(*cli(capsys, "plot", target)[::2])
    assert f"{target}: no such directory" in err
    assert "Invalid value" not in err and "'DIR'" not in err


def test_sweep_takes_picture_and_the_old_pictures_with_a_note(capsys, tmp_path):
    # The help shows one spelling; the old one still works, and says so.
    code, text, _ = cli(capsys, "sweep", "--help")
    assert code == 0 and "--picture / --no-picture" in text and "--pictures" not in text
    base = ["sweep", OPEN, "--set", "run.duration=3", "--set", "swarm.n=4", "--seeds", "1"]
    code, _, err = cli(capsys, *base, "--out", tmp_path / "old", "--pictures", "--workers", 1)
    assert code == 0, err
    assert "eventswarm: note: --pictures is now --picture" in err
    assert len(list((tmp_path / "old").glob("runs/*/final.png"))) == 1
    code, _, err = cli(capsys, *base, "--out", tmp_path / "off", "--no-pictures", "--workers", 1)
    assert code == 0 and "--no-pictures is now --no-picture" in err
    assert not list((tmp_path / "off").glob("runs/*/final.png"))


def test_plot_of_a_run_directory_draws_its_time_series(capsys, open_run):
    code, out, err = cli(capsys, "plot", str(open_run), "--y", "entropy.normalised")
    assert code == 0, err
    figure = open_run / "entropy_normalised-vs-t.png"
    assert figure.exists() and figure.stat().st_size > 5000 and str(figure) in out
    drawn = pd.read_csv(figure.with_suffix(".csv"))
    series = pd.read_parquet(open_run / "timeseries.parquet")
    pd.testing.assert_series_equal(drawn["entropy_normalised"], series["entropy_normalised"])
    code, _, err = cli(capsys, "plot", str(open_run), "--y", "no.such")
    assert code == 2 and err.count("\n") == 1 and "no.such" in err and "Traceback" not in err
    code, _, err = cli(capsys, "plot", str(open_run), "--x", "swarm.n")
    assert code == 2 and err.count("\n") == 1 and "drawn against time only" in err
