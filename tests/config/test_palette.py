"""One palette (``eventswarm/config/palette.py``): an encoded path has one colour in the page and in the graph picture."""

from __future__ import annotations

from helpers import graph_picture_colours

from eventswarm.config import legend


def test_encoded_paths_have_one_colour_in_view_and_graph(
    capsys, obstacle_run, tmp_path, monkeypatch
):
    from matplotlib.colors import to_hex

    from eventswarm.rundir.files import load_run
    from eventswarm.view.page import build_figure

    graph = graph_picture_colours(capsys, obstacle_run, tmp_path, monkeypatch)
    fig, _ = build_figure(load_run(obstacle_run))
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
        if "forager" in str(t.name) and t.mode == "markers"
    }
    from eventswarm.figures.animation import _COLOURS
    from eventswarm.model.states import F1, F2

    assert foragers[legend.FORAGER_F1.html] == to_hex(_COLOURS[F1])
    assert foragers[legend.FORAGER_F2.html] == to_hex(_COLOURS[F2])
