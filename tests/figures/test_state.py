"""The picture of a run's state (``eventswarm/figures/state.py``): final.png's legend and title, overflowed weights and lost robots."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import SCENARIOS, saved_figures

from eventswarm.cli import main


def test_a_picture_of_overflowed_weights_and_lost_robots_is_drawn(tmp_path):
    # A run whose beacon weights overflowed (inf), whose guides are not finite, or whose robot
    # left the plane (nan position): one nan marker size or arrow failed the whole final.png
    # ("need at least one array to concatenate"). The finite robots are drawn.
    import numpy as np

    import eventswarm as es
    from eventswarm.figures.state import plot_state
    from eventswarm.model.states import BEACON

    scenario, _ = es.load_scenario("paper-open", ["swarm.n=12", "run.duration=20"])
    result = es.simulate(scenario, seed=0)
    beacons = np.flatnonzero(result.snapshots["state"][-1] == BEACON)
    assert len(beacons) >= 2
    for key, value in (("weights", np.inf), ("guides", np.nan), ("pos", np.nan)):
        snaps = {k: v.copy() for k, v in result.snapshots.items()}
        snaps[key][-1, beacons[0]] = value
        out = plot_state(scenario, snaps, -1, tmp_path / f"{key}.png", seed=0)
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", key


OPEN = str(SCENARIOS / "paper-open.toml")


def _call(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short run directory of paper-open."""
    out = tmp_path_factory.mktemp("run") / "r"
    argv = ["run", OPEN, "--seed", "4", "--set", "swarm.n=12", "--set", "run.duration=30"]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(out), "--no-progress"])
    assert exc.value.code == 0
    return out


def test_final_png_and_frames_have_a_legend_and_a_title(capsys, run_dir, monkeypatch, tmp_path):

    figures = saved_figures(monkeypatch)
    code, _, err = _call(
        capsys,
        "run",
        "paper-obstacle",
        "--seed",
        "7",
        "--set",
        "swarm.n=15",
        "--set",
        "run.duration=20",
        "--out",
        str(tmp_path / "p"),
        "--no-progress",
    )
    assert code == 0, err
    assert (tmp_path / "p" / "final.png").exists()
    (fig,) = figures
    (ax,) = fig.axes
    title = ax.get_title()
    assert "paper-obstacle: N = 15, seed 7, t = 20 s" in title
    assert "swarm.n=15" in title and "run.duration=20" in title
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    for wanted in ("guide $u^{F_1}$", "guide $u^{F_2}$", r"nest $\mathcal{S}$", "target", "beacon"):
        assert any(wanted in text for text in legend), (wanted, legend)

    from eventswarm.figures.animation import _Frames
    from eventswarm.rundir.files import load_run

    frames = _Frames(load_run(tmp_path / "p"), False, 1.0, 60.0)
    legend = [t.get_text() for t in frames.ax.get_legend().get_texts()]
    assert any("guide $u^{F_1}$" in text for text in legend)
    assert frames.ax.get_title(loc="left").startswith("paper-obstacle: N = 15, seed 7")
