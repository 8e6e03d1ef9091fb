"""One legend language: final.png, the graph picture, the animation and the view name a thing alike."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from helpers import saved_figures, scenario

from eventswarm.api import simulate, write_run
from eventswarm.config import legend
from eventswarm.model.states import BEACON, F1, F2

#: What mathtext of the legends becomes in Plotly's HTML, written out here apart from
#: eventswarm.config.legend, so that a name whose two spellings say different things fails.
#: Spaces in math mode are dropped first (mathtext ignores them); a relation keeps one after it.
_SYMBOLS = {" ": "", r"\mathcal{S}": "𝒮", r"\mathcal{T}": "𝒯", r"\leq": "≤ ", r"\delta": "δ"}
_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def _as_html(tex: str) -> str:
    """Read a legend's mathtext as Plotly HTML: $F_1$ → F₁, $u^{F_1}$ → u<sup>F₁</sup>, …"""

    def math(m: re.Match[str]) -> str:
        s = m[1]
        for k, v in _SYMBOLS.items():
            s = s.replace(k, v)
        s = re.sub(r"_(\d)", lambda d: d[1].translate(_SUB), s)
        return re.sub(r"\^\{([^}]*)\}", r"<sup>\1</sup>", s)

    return re.sub(r"\$([^$]*)\$", math, tex)


NAMES = [v for v in vars(legend).values() if isinstance(v, legend.Name)] + [
    legend.edges(1.0),
    legend.edges(1.5),
    legend.edges(None),
]


@pytest.mark.parametrize("name", NAMES, ids=lambda n: n.html)
def test_each_name_says_the_same_in_mathtext_and_html(name: legend.Name) -> None:
    assert _as_html(name.tex) == name.html


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=90.0", "run.snapshot_every=5.0")
    out = tmp_path_factory.mktemp("legend") / "run"
    write_run(simulate(sc, 1), out, picture=False)
    return out


def test_final_png_and_the_view_name_what_both_draw_alike(run_dir, monkeypatch, tmp_path):
    from eventswarm.figures.animation import _Frames
    from eventswarm.figures.state import plot_state
    from eventswarm.rundir.files import load_run
    from eventswarm.view.page import build_figure

    run = load_run(run_dir)
    states = run.snapshots["state"]
    # A snapshot that holds every kind of robot, so that final.png has each in its legend.
    (k, *_) = [k for k, s in enumerate(states) if {BEACON, F1, F2} <= set(s.tolist())]
    figures = saved_figures(monkeypatch)
    plot_state(run.scenario, run.snapshots, k, tmp_path / "final.png", run.seed)
    (ax,) = figures[0].axes
    png = {t.get_text() for t in ax.get_legend().get_texts()}
    frames = _Frames(run, True, 1.0, 60.0)
    gif = {t.get_text() for t in frames.ax.get_legend().get_texts()}
    fig, _ = build_figure(run, reach=1.0)
    view = {t.name for t in fig.data if t.showlegend is not False and t.xaxis == "x"}
    both = [legend.FORAGER_F1, legend.FORAGER_F2, legend.GUIDE_F1, legend.GUIDE_F2]
    for name in both:
        assert name.tex in png and name.tex in gif, (name, png, gif)
        assert name.html in view, (name, view)
    # The beacons: the figures say what the size of a dot means, the view colours them.
    assert any(t.startswith(legend.BEACON.tex + " (size") for t in png | gif)
    assert legend.BEACON.html in view
    # The edges of the beacon graph, in the animation and the view, drawn with reach 1.
    assert legend.edges(1.0).tex in gif and legend.edges(1.0).html in view
    assert {legend.PATH_ST.html, legend.PATH_TS.html} <= view
