"""Pictures of the beacon graph over its arena (``eventswarm graph --picture``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib
import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from eventswarm.config import legend, palette
from eventswarm.config.params import Scenario
from eventswarm.figures.state import draw_arena, save_with_legend
from eventswarm.graph.measures import EncodedPath, encoded_path
from eventswarm.space.arena import Arena

__all__ = ["draw_beacon_graph", "plot_beacon_graph"]

_WEIGHT_LABEL = {
    "w1": r"$\omega^{F_1}$ (rewarded in $\mathcal{S}$)",
    "w2": r"$\omega^{F_2}$ (rewarded in $\mathcal{T}$)",
}


def draw_beacon_graph(
    ax: Axes,
    graph: nx.Graph,
    scenario: Scenario,
    weight: str = "w1",
    paths: Sequence[tuple[EncodedPath, str, str]] = (),
    shortest: np.ndarray | None = None,
    vmax: float | None = None,
) -> matplotlib.collections.PathCollection:
    """Draw a beacon graph on ``ax``: arena, edges, beacons coloured by a weight, paths.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    graph : networkx.Graph
        A beacon graph.
    scenario : Scenario
        Its scenario (arena and regions).
    weight : {"w1", "w2"}
        Colour the beacons by ω^{F₁} or ω^{F₂}.
    paths : sequence of (EncodedPath, colour, label)
        Encoded paths to draw over the graph.
    shortest : numpy.ndarray, optional
        The shortest path's polyline, drawn dotted.
    vmax : float, optional
        Top of the colour scale; default the largest weight drawn.

    Returns
    -------
    matplotlib.collections.PathCollection
        The beacons, for a colour bar.
    """
    draw_arena(ax, scenario)
    nodes = sorted(graph.nodes)
    xy = np.array([(graph.nodes[n]["x"], graph.nodes[n]["y"]) for n in nodes], dtype=float).reshape(
        -1, 2
    )
    where = {n: k for k, n in enumerate(nodes)}
    reach = graph.graph.get("reach")
    for kind, style in (
        ("clear", {"colors": palette.EDGE, "label": legend.edges(reach).tex}),
        (
            "blocked",
            {
                "colors": palette.BLOCKED_EDGE,
                "linestyles": ":",
                "label": legend.BLOCKED_EDGE.tex,
            },
        ),
    ):
        segs = [
            (xy[where[a]], xy[where[b]])
            for a, b, k in graph.edges(data="kind")
            if (k or "clear") == kind
        ]
        if segs:
            # Edges that cross an obstacle (if the graph keeps them) are dotted, in red.
            ax.add_collection(LineCollection(segs, linewidths=0.8, zorder=2, **style))
    w = np.array([graph.nodes[n][weight] for n in nodes], dtype=float)
    top = vmax if vmax is not None else (float(w.max()) if w.size and w.max() > 0 else 1.0)
    dots = ax.scatter(
        xy[:, 0],
        xy[:, 1],
        c=w,
        cmap="viridis",
        vmin=0.0,
        vmax=top,
        s=28,
        edgecolors="black",
        linewidths=0.4,
        zorder=3,
    )
    if shortest is not None:
        ax.plot(
            shortest[:, 0],
            shortest[:, 1],
            ":",
            color="black",
            lw=1.5,
            zorder=4,
            label=legend.SHORTEST_PATH.tex,
        )
    for path, colour, label in paths:
        ax.plot(
            path.points[:, 0],
            path.points[:, 1],
            "-",
            marker=".",
            ms=4,
            color=colour,
            lw=1.5,
            zorder=5,
            label=f"{label} ({path.end})",
        )
    return dots


def plot_beacon_graph(
    graph: nx.Graph, scenario: Scenario, path: str | Path, weight: str = "w1"
) -> Path:
    """Save a picture of the beacon graph with both encoded paths and the shortest path.

    Parameters
    ----------
    graph : networkx.Graph
        A beacon graph (:func:`eventswarm.graph.build.beacon_graph`).
    scenario : Scenario
        Its scenario.
    path : str or Path
        Where to write the PNG.
    weight : {"w1", "w2"}
        Colour the beacons by ω^{F₁} or ω^{F₂}.

    Returns
    -------
    Path
    """
    arena = Arena.from_scenario(scenario)
    a = scenario.arena
    fig = Figure(figsize=(7.0, 7.0 * a.height / a.width + 0.6))
    ax = fig.subplots()
    paths = [
        (encoded_path(graph, arena, "nest"), palette.PATH_ST, legend.PATH_ST.tex),
        (encoded_path(graph, arena, "target"), palette.PATH_TS, legend.PATH_TS.tex),
    ]
    dots = draw_beacon_graph(ax, graph, scenario, weight, paths, arena.shortest_path()[1])
    fig.colorbar(dots, ax=ax, shrink=0.8, label=_WEIGHT_LABEL.get(weight, weight))
    ax.set_title(
        f"{scenario.name}: beacon graph at t = {graph.graph['t']:g} s "
        f"(edges ≤ {graph.graph['reach']:g}δ)"
    )
    return save_with_legend(fig, ax, path)
