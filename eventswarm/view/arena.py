"""The arena panel of the page: walls, obstacles, 𝒮, 𝒯 and fault regions, and the traces drawn over them.

:func:`arena_shapes` gives what does not change from frame to frame (layout
shapes and labels); :func:`add_arena_traces` adds the traces that do, in the
order of :data:`eventswarm.view.frames.TRACES`, filled with the first frame
shown; :func:`arena_axes` keeps the panel to scale.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from eventswarm.config import legend, palette
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.rundir.files import RunResult
from eventswarm.view.frames import STATE_LABEL, TRACE_INDEX, W_LABEL, Frames, hover_template

__all__ = ["add_arena_traces", "arena_axes", "arena_shapes"]


def arena_shapes(run: RunResult) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Walls, obstacles, 𝒮, 𝒯 and the regions of the faults, as layout shapes and labels."""
    sc = run.scenario
    a = sc.arena
    ref = {"xref": "x", "yref": "y", "layer": "between"}
    shapes: list[dict[str, Any]] = [
        {
            "type": "rect",
            "x0": 0,
            "y0": 0,
            "x1": a.width,
            "y1": a.height,
            "line": {"color": "black", "width": 2},
            **ref,
        }
    ]
    for ob in a.obstacles:
        path = "M " + " L ".join(f"{x:g},{y:g}" for x, y in ob.polygon) + " Z"
        shapes.append(
            {
                "type": "path",
                "path": path,
                "fillcolor": palette.OBSTACLE,
                "line": {"width": 0},
                **ref,
            }
        )
    labels: list[dict[str, Any]] = []

    def disc(c: tuple[float, ...], r: float, colour: str, text: str, dash: str = "solid") -> None:
        shapes.append(
            {
                "type": "circle",
                "x0": c[0] - r,
                "y0": c[1] - r,
                "x1": c[0] + r,
                "y1": c[1] + r,
                "fillcolor": colour,
                "opacity": 0.25,
                "line": {"color": colour, "dash": dash},
                **ref,
            }
        )
        labels.append(
            {
                "x": c[0],
                "y": c[1],
                "text": text,
                "showarrow": False,
                "font": {"size": 16, "color": colour},
                "xref": "x",
                "yref": "y",
            }
        )

    disc(sc.nest.center, sc.nest.radius, palette.NEST, "𝒮")
    disc(sc.target.center, sc.target.radius, palette.TARGET, "𝒯")
    for fault in sc.faults:
        if fault.kind == "move-target" and fault.center:
            disc(
                fault.center,
                fault.radius or sc.target.radius,
                palette.TARGET,
                f"𝒯 from {fault.at:g} s",
                "dash",
            )
        elif fault.polygon:
            path = "M " + " L ".join(f"{x:g},{y:g}" for x, y in fault.polygon) + " Z"
            shapes.append(
                {
                    "type": "path",
                    "path": path,
                    "line": {"color": palette.FAULT, "dash": "dot"},
                    **ref,
                }
            )
            until = "" if math.isinf(fault.until) else f"–{fault.until:g}"
            x, y = np.asarray(fault.polygon, dtype=float).mean(axis=0)
            labels.append(
                {
                    "x": float(x),
                    "y": float(y),
                    "text": f"{fault.kind} {fault.at:g}{until} s",
                    "showarrow": False,
                    "font": {"size": 11, "color": palette.FAULT},
                    "xref": "x",
                    "yref": "y",
                }
            )
    return shapes, labels


def add_arena_traces(
    fig: Any, first: list[dict[str, Any]], frames_data: Frames, reach: float, height: float
) -> None:
    """Add the arena's changing traces to ``fig``, filled with the frame ``first``.

    Edges, guide vectors, encoded paths, beacons (by ω^{F₁} and by ω^{F₂}),
    foragers and the clock above the arena, in the order of ``TRACES``.
    """
    import plotly.graph_objects as go

    arena = {"row": 1, "col": 1}
    fig.add_trace(
        go.Scatter(
            mode="lines",
            line={"color": palette.EDGE_FAINT, "width": 1},
            hoverinfo="skip",
            name=legend.edges(reach).html,
            **first[TRACE_INDEX["edges"]],
        ),
        **arena,
    )
    for s, (colour, name) in enumerate(
        ((palette.GUIDE_F1, legend.GUIDE_F1), (palette.GUIDE_F2, legend.GUIDE_F2))
    ):
        d = first[TRACE_INDEX["u1"] + s]
        fig.add_trace(
            go.Scatter(
                x=d["x"],
                y=d["y"],
                mode="lines+markers",
                line={"color": colour, "width": 1.3},
                marker={"symbol": "arrow", "angleref": "previous", "color": colour, **d["marker"]},
                name=name.html,
                hoverinfo="skip",
            ),
            **arena,
        )
    for colour, key, name in (
        (palette.PATH_ST, "path_st", legend.PATH_ST),
        (palette.PATH_TS, "path_ts", legend.PATH_TS),
    ):
        fig.add_trace(
            go.Scatter(
                name=name.html,
                mode="lines+markers",
                line={"color": colour, "width": 2.5},
                marker={"size": 3, "color": colour},
                hoverinfo="skip",
                **first[TRACE_INDEX[key]],
            ),
            **arena,
        )
    _add_beacons(fig, first, frames_data)
    for code, colour, name in (
        (F1, palette.FORAGER_F1, legend.FORAGER_F1),
        (F2, palette.FORAGER_F2, legend.FORAGER_F2),
    ):
        d = first[TRACE_INDEX["foragers_f1"] + code - F1]
        fig.add_trace(
            go.Scatter(
                mode="markers",
                marker={"color": colour, "size": 7, "line": {"color": "white", "width": 0.5}},
                hovertemplate=hover_template(STATE_LABEL[code], frames_data.forager_values),
                name=name.html,
                **d,
            ),
            **arena,
        )
    fig.add_trace(
        go.Scatter(
            x=[0.0],
            y=[height + 0.05],
            mode="text",
            textposition="top right",
            textfont={"size": 13, "color": palette.TEXT},
            cliponaxis=False,
            hoverinfo="skip",
            showlegend=False,
            **first[TRACE_INDEX["clock"]],
        ),
        **arena,
    )


def _add_beacons(fig: Any, first: list[dict[str, Any]], frames_data: Frames) -> None:
    """Add the beacons twice, coloured by ω^{F₁} and by ω^{F₂} (the second hidden until switched)."""
    import plotly.graph_objects as go

    for s, key in enumerate(("w1", "w2")):
        d = first[TRACE_INDEX["beacons_w1"] + s]
        hover: dict[str, Any] = (
            {
                "customdata": d["customdata"],
                "name": legend.BEACON.html,
                "hovertemplate": hover_template(STATE_LABEL[BEACON]),
            }
            if s == 0
            else {
                "hoverinfo": "skip",
                "showlegend": False,
                "visible": False,
                "name": legend.BEACON.html,
            }
        )
        fig.add_trace(
            go.Scatter(
                x=d["x"],
                y=d["y"],
                mode="markers",
                marker={
                    **d["marker"],
                    "colorscale": "Viridis",
                    "cmin": 0.0,
                    "cmax": frames_data.w_top[s],
                    "line": {"color": "black", "width": 0.6},
                    "colorbar": {
                        "title": {"text": W_LABEL[key], "side": "top"},
                        "x": 0.6,
                        "xanchor": "left",
                        "len": 0.5,
                        "y": 0.5,
                        "thickness": 12,
                    },
                },
                legendgroup="beacons",
                **hover,
            ),
            row=1,
            col=1,
        )


def arena_axes(fig: Any, width: float, height: float) -> None:
    """Set the arena panel's axes: the arena with a margin, x and y to the same scale."""
    fig.update_xaxes(
        range=[-0.05, width + 0.05], title_text="x [m]", row=1, col=1, constrain="domain"
    )
    fig.update_yaxes(
        range=[-0.05, height + 0.05],
        title_text="y [m]",
        scaleanchor="x",
        scaleratio=1,
        row=1,
        col=1,
        constrain="domain",
    )
