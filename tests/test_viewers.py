"""The viewers (``plot``, ``graph``, ``animate``, ``view``) on damaged and foreign directories,
and what a new user meets: did-you-mean, pointers, marked study points, one palette, one
spelling of the picture flags.

Every damaged directory here is a real run or sweep directory with one file replaced on disk,
as a user's disk, a copy or another tool would leave it.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import ROOT, SCENARIOS, cli, saved_figures, scenario

from eventswarm.cli import main
from eventswarm.run import simulate, write_run

OPEN = str(SCENARIOS / "paper-open.toml")


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short paper-obstacle run directory with snapshots, written as ``eventswarm run`` does."""
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0")
    out = tmp_path_factory.mktemp("viewers") / "run"
    write_run(simulate(sc, 1), out, picture=False)
    return out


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


def _reseal(directory: Path) -> None:
    # As a foreign tool would that writes a manifest of eventswarm's form over what it changed:
    # the manifest vouches for the bytes, not for what they mean.
    from eventswarm.rundir import read_identity, write_manifest

    write_manifest(directory, read_identity(directory))


def _garble(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[100:200] = b"x" * 100
    path.write_bytes(bytes(data))


# --------------------------------------------------------------------------- #
# §5: viewers on damaged or foreign directories
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "no-manifest"])
def test_plot_of_a_run_with_a_garbled_time_series_is_one_line(capsys, run_dir, tmp_path, manifest):
    bad = _copy(run_dir, tmp_path / "bad", manifest)
    _garble(bad / "timeseries.parquet")
    err = _one_line_error(*cli(capsys, "plot", bad)[::2])
    # The manifest is read first; without one, the directory is not eventswarm's run.
    assert ("damaged: timeseries.parquet" if manifest else "not a run directory written by") in err


@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "no-manifest"])
def test_plot_of_a_run_whose_metrics_are_a_list_is_one_line(capsys, run_dir, tmp_path, manifest):
    bad = _copy(run_dir, tmp_path / "bad", manifest)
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


@pytest.mark.parametrize("command", ["view", "graph", "animate"])
def test_a_foreign_beacon_record_is_named(capsys, run_dir, tmp_path, command):
    bad = _copy(run_dir, tmp_path / "bad")
    pd.DataFrame({"a": [1, 2]}).to_parquet(bad / "beacons.parquet")
    _reseal(bad)
    extra = ["--out", tmp_path / "a.gif"] if command == "animate" else []
    err = _one_line_error(*cli(capsys, command, bad, *extra)[::2])
    assert "beacons.parquet is not a beacon record (no column t" in err


@pytest.mark.parametrize("command", ["view", "graph", "animate"])
@pytest.mark.parametrize("key", ["t", "pos"])
def test_nan_snapshots_are_named_not_an_at_option(capsys, run_dir, tmp_path, command, key):
    bad = _copy(run_dir, tmp_path / "bad")
    with np.load(bad / "snapshots.npz") as npz:
        snaps = {k: npz[k] for k in npz.files}
    snaps[key] = np.full_like(snaps[key], np.nan)
    np.savez_compressed(bad / "snapshots.npz", **snaps)
    _reseal(bad)
    extra = ["--out", tmp_path / "a.gif"] if command == "animate" else []
    err = _one_line_error(*cli(capsys, command, bad, *extra)[::2])
    assert "snapshots.npz is damaged" in err and "--at" not in err


def test_a_damaged_run_is_named_by_its_manifest_before_it_is_read(capsys, run_dir, tmp_path):
    bad = _copy(run_dir, tmp_path / "bad")
    pd.DataFrame({"a": [1, 2]}).to_parquet(bad / "beacons.parquet")
    for command in ("view", "graph"):
        err = _one_line_error(*cli(capsys, command, bad)[::2])
        assert "is damaged: beacons.parquet" in err


def test_animate_with_a_huge_dpi_is_one_line(capsys, run_dir, tmp_path):
    gif = tmp_path / "a.gif"
    err = _one_line_error(*cli(capsys, "animate", run_dir, "--out", gif, "--dpi", 100000)[::2])
    assert "--dpi" in err and not gif.exists()


# --------------------------------------------------------------------------- #
# §7: what a new user trips on
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize(
    ("name", "meant"),
    [("paper-obstacel", "paper-obstacle"), ("real-robot", "real-robots"), ("zzz", None)],
)
@pytest.mark.parametrize("command", ["run", "sweep", "validate"])
def test_a_misspelt_built_in_scenario_gets_a_did_you_mean(capsys, tmp_path, name, meant, command):
    extra = ["--out", tmp_path / "out"] if command == "sweep" else []
    err = _one_line_error(*cli(capsys, command, name, *extra)[::2])
    assert not (tmp_path / "out").exists()
    assert "no such scenario file or built-in scenario" in err
    if meant:
        assert f"(did you mean '{meant}'?)" in err
    else:
        assert "did you mean" not in err


def test_graph_of_a_sweep_run_without_snapshots_points_to_the_option(capsys, sweep_dir):
    run = next(p for p in (sweep_dir / "runs").iterdir() if not p.name.startswith("."))
    assert not (run / "snapshots.npz").exists()
    for command in ("graph", "view"):
        err = _one_line_error(*cli(capsys, command, run)[::2])
        assert "eventswarm sweep --snapshots" in err


@pytest.mark.parametrize("where", ["nowhere", "file"])
def test_plot_of_a_missing_directory_speaks_the_package_words(capsys, run_dir, tmp_path, where):
    target = tmp_path / "nowhere" if where == "nowhere" else run_dir / "config.toml"
    err = _one_line_error(*cli(capsys, "plot", target)[::2])
    assert f"{target}: no such directory" in err
    assert "Invalid value" not in err and "'DIR'" not in err


def test_a_study_point_of_fewer_runs_is_marked_and_its_note_prints_integers(
    capsys, sweep_dir, monkeypatch
):
    table = pd.read_parquet(sweep_dir / "results.parquet")
    y = "navigation_delay.foragers"
    # The oracle, from the table: how many runs of each point have a value.
    counts = table.groupby("swarm.n")[y].apply(lambda v: int(v.notna().sum())).to_dict()
    assert counts == {8: 1, 12: 2}, counts
    few_value = float(table.loc[(table["swarm.n"] == 8) & table[y].notna(), y].iloc[0])
    figures = saved_figures(monkeypatch)
    code, _, err = cli(capsys, "plot", sweep_dir, "--x", "swarm.n", "--y", y)
    assert code == 0, err
    assert f"{y}: no value in 1 of 4 runs, not drawn: swarm.n=8 (1 of 2)" in err
    assert ".0" not in err.split("not drawn:")[1]
    (fig,) = figures
    (ax,) = [a for a in fig.axes if a.get_visible()]
    hollow = [
        line
        for line in ax.get_lines()
        if len(line.get_xdata()) and line.get_markerfacecolor() in ("white", (1, 1, 1, 1))
    ]
    assert len(hollow) == 1
    assert list(hollow[0].get_xdata()) == [8]
    assert list(hollow[0].get_ydata()) == pytest.approx([few_value])
    assert "1/2" in [t.get_text() for t in ax.texts]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "mean of fewer than 2 runs" in legend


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


def _encoded_path_colours_of_graph(capsys, run_dir, tmp_path, monkeypatch) -> dict[str, str]:
    from matplotlib.colors import to_hex

    figures = saved_figures(monkeypatch)
    png = tmp_path / "g.png"
    code, out, err = cli(capsys, "graph", run_dir, "--reach", "4", "--json", "--picture", png)
    assert code == 0, err
    (fig,) = figures
    ax = fig.axes[0]
    return (
        {
            str(line.get_label()).split(" (")[0]: to_hex(line.get_color())
            for line in ax.get_lines()
            if str(line.get_label()).startswith("encoded path")
        }
        | {"legend": "\n".join(t.get_text() for t in ax.get_legend().get_texts())}
        | json.loads(out)
    )


def test_graph_picture_has_blocked_edges_in_its_legend(capsys, run_dir, tmp_path, monkeypatch):
    got = _encoded_path_colours_of_graph(capsys, run_dir, tmp_path, monkeypatch)
    # Which pairs are blocked is the graph's own count; the picture must show and name them.
    assert got["edges_blocked"] > 0
    assert "through an obstacle" in got["legend"] and "edges" in got["legend"]


def test_encoded_paths_have_one_colour_in_view_and_graph(capsys, run_dir, tmp_path, monkeypatch):
    from matplotlib.colors import to_hex

    from eventswarm.graph.build import load_run
    from eventswarm.view.page import build_figure

    graph = _encoded_path_colours_of_graph(capsys, run_dir, tmp_path, monkeypatch)
    fig, _ = build_figure(load_run(run_dir))
    view = {
        t.name: to_hex(t.line.color) for t in fig.data if str(t.name).startswith("encoded path")
    }
    assert set(view) == {"encoded path S→T", "encoded path T→S"}
    for name, colour in view.items():
        assert graph[name] == colour, name
    # And the foragers of the view are those of final.png and the animation.
    foragers = {
        t.name: to_hex(t.marker.color)
        for t in fig.data
        if "foragers" in str(t.name) and t.mode == "markers"
    }
    from eventswarm.figures.animation import _COLOURS
    from eventswarm.model.states import F1, F2

    assert foragers["foragers F₁"] == to_hex(_COLOURS[F1])
    assert foragers["foragers F₂"] == to_hex(_COLOURS[F2])


def test_the_view_hover_numbers_share_one_format(run_dir):
    from eventswarm.graph.build import load_run
    from eventswarm.view.frames import COUNT, REAL, TIME
    from eventswarm.view.page import build_figure

    fig, _ = build_figure(load_run(run_dir))
    formats = [
        f
        for t in fig.data
        if t.hovertemplate
        for f in re.findall(r"%\{[^}:]+:([^}]*)\}", t.hovertemplate)
    ]
    assert formats and set(formats) <= {REAL, COUNT, TIME}, set(formats)
    # A robot's ω, u and position all in the one format of measured values.
    robot = next(t.hovertemplate for t in fig.data if t.name == "beacons")
    assert re.findall(r"%\{(?:customdata\[[1-6]\]|x|y):([^}]*)\}", robot) == [REAL] * 8


def test_studies_md_counts_the_runs_of_every_shipped_study(capsys):
    doc = (ROOT / "docs" / "studies.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\| `scenarios/([^`]+)` \| (\d+) \|", doc, flags=re.M))
    from eventswarm.studies.study import is_study_file

    shipped = sorted(p.name for p in SCENARIOS.glob("*.toml") if is_study_file(p))
    assert sorted(rows) == shipped
    for name, runs in rows.items():
        code, out, err = cli(capsys, "validate", SCENARIOS / name)
        assert code == 0, err
        assert f"(study of {runs} runs)" in out, (name, out)


def test_beacon_graph_figure_labels_are_rendered_not_literal(run_dir, tmp_path, monkeypatch):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "beacon_graph_figures", ROOT / "analysis" / "beacon_graph_figures.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "TIMES", (4.0, 12.0, 24.0))  # the short run of the fixture
    figures = saved_figures(monkeypatch)
    module.graph_panels(str(run_dir), tmp_path / "panels.png")
    (fig,) = figures
    from matplotlib.text import Text

    texts = [t.get_text() for t in fig.findobj(Text)]
    texts += [ax.get_ylabel() for ax in fig.axes]
    # Outside $…$ (mathtext), a caret is printed as it is: "ω^F1" on the picture.
    plain = [re.sub(r"\$[^$]*\$", "", t) for t in texts]
    assert [t for t in plain if "^" in t] == []
    assert any(r"\omega^{F_1}" in t for t in texts)
