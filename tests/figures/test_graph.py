"""The picture of the beacon graph (``eventswarm/figures/graph.py``): its legend, colour bar and labels typeset."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from helpers import ROOT, cli, graph_picture_colours, saved_figures, scenario

from eventswarm.api import simulate, write_run


def test_graph_picture_has_blocked_edges_in_its_legend(capsys, obstacle_run, tmp_path, monkeypatch):
    got = graph_picture_colours(capsys, obstacle_run, tmp_path, monkeypatch)
    # Which pairs are blocked is the graph's own count; the picture must show and name them.
    assert got["edges_blocked"] > 0
    assert "through an obstacle" in got["legend"] and "edges" in got["legend"]


def test_omega_colour_bar_is_typeset(capsys, open_run, monkeypatch, tmp_path):

    figures = saved_figures(monkeypatch)
    picture = tmp_path / "g.png"
    code, _, err = cli(capsys, "graph", str(open_run), "--picture", str(picture))
    assert code == 0 and picture.exists(), err
    (fig,) = figures
    labels = [a.get_ylabel() for a in fig.axes]
    assert r"$\omega^{F_1}$ (rewarded in $\mathcal{S}$)" in labels
    assert not any("^F1" in text for text in labels)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short paper-obstacle run directory with snapshots, written as ``eventswarm run`` does."""
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0")
    out = tmp_path_factory.mktemp("viewers") / "run"
    write_run(simulate(sc, 1), out, picture=False)
    return out


def test_beacon_graph_figure_labels_are_rendered_not_literal(run_dir, tmp_path, monkeypatch):
    import importlib.util

    # As `python analysis/beacon_graph_figures.py` runs it: its own folder first on the path.
    monkeypatch.syspath_prepend(str(ROOT / "analysis"))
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
