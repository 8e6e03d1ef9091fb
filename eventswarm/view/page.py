"""An interactive page of one run: ``eventswarm view RUN_DIR``.

The page is one self-contained HTML file, built with Plotly (plotly.js is
embedded, so it works offline and can be sent by e-mail). On the left, the
arena at one snapshot: walls, obstacles, the nest 𝒮 and the target 𝒯 (and
the regions of the faults), foragers coloured by state, beacons coloured and
sized by ω^{F₁} or ω^{F₂} (a switch beside the slider) with their guide vectors
u^{F₁} (green) and u^{F₂} (red), the beacon graph's edges and both encoded
paths at that time, from :func:`eventswarm.graph.build.beacon_graph` and
:func:`eventswarm.graph.measures.encoded_path`. Hovering a robot shows its
id, state, ω and u. On the right, the time series of the run, with a line
at the shown time. The page opens at the last snapshot; a slider and
play/pause move through the snapshots: each snapshot is one Plotly animation
frame, so no JavaScript is written here. The colours are those of the
figures (:mod:`eventswarm.config.palette`).

The trace order of the figure is fixed (:data:`TRACES`): the browser tests
find the drawn robots by it.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from eventswarm.config import palette
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.rundir.files import RunInputError, RunResult
from eventswarm.view.frames import (
    DEFAULT_MAX_FRAMES,
    PANELS,
    STATE_LABEL,
    TIME,
    TRACE_INDEX,
    TRACES,
    W_LABEL,
    Frames,
    ViewError,
    ViewReport,
    frame_indices,
    hover_template,
    load_for_view,
)

__all__ = ["build_figure", "run_notes", "write_view"]


def _title(run: RunResult) -> str:
    sc = run.scenario
    return (
        f"<b>{sc.name}</b> (seed {run.seed}, {sc.policy}, N = {sc.swarm.n}, "
        f"T = {sc.run.duration:g} s)<br>"
        f"<span style='font-size:12px;color:#555555'>{run_notes(run)}</span>"
    )


def _fault_text(fault: Any) -> str:
    """One fault, in a few words: kind, when, where."""
    until = "" if math.isinf(fault.until) else f"–{fault.until:g}"
    if fault.kind == "kill-beacons":
        what = f"{fault.share:.0%} of the beacons" if fault.share else "the beacons in a region"
        return f"kill-beacons at {fault.at:g} s ({what})"
    if fault.kind == "failures":
        return f"failures {fault.at:g}{until or '–end'} s ({fault.rate:g} per robot and s)"
    if fault.kind == "blackout":
        where = "in a region" if fault.polygon else "everywhere"
        return f"blackout {fault.at:g}{until or '–end'} s ({where})"
    if fault.kind == "move-target":
        return f"𝒯 moves at {fault.at:g} s"
    return f"{fault.kind} at {fault.at:g} s"


def run_notes(run: RunResult) -> str:
    """Describe the body, the extensions and the faults of a run in one line.

    The encoded paths are those of the scenario's 𝒮 and 𝒯: after a
    ``move-target`` fault the line says so.
    """
    sc = run.scenario
    ext = sc.extensions
    parts = [f"{sc.motion.body} bodies", f"{sc.clock.mode} clocks"]
    if math.isfinite(ext.retire_after):
        parts.append(f"beacons retire after {ext.retire_after:g} s")
    if ext.move_gain > 0:
        parts.append(f"beacons move (gain {ext.move_gain:g})")
    parts.extend(_fault_text(f) for f in sc.faults)
    if any(f.kind == "move-target" for f in sc.faults):
        parts.append("encoded paths aim at the first 𝒯")
    return " · ".join(parts)


def _arena_shapes(run: RunResult) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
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


def build_figure(
    run: RunResult, reach: float = 1.0, max_frames: int = DEFAULT_MAX_FRAMES
) -> tuple[Any, int]:
    """Build the Plotly figure of a run: arena frames, switch, slider and time series.

    Parameters
    ----------
    run : RunResult
        A run with snapshots and a beacon record.
    reach : float
        Graph edges join beacons at most ``reach``·δ apart.
    max_frames : int
        Most snapshots to show (:func:`frame_indices`).

    Returns
    -------
    figure : plotly.graph_objects.Figure
        The figure, its last frame shown.
    frames : int
        Frames in it.

    Raises
    ------
    ViewError
        If Plotly is not installed.
    """
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError:
        raise ViewError(
            'the view needs Plotly: pip install "eventswarm[view]" (or pip install plotly)'
        ) from None
    sc = run.scenario
    snaps = run.snapshots
    keep = frame_indices(len(snaps["t"]), max_frames)
    frames_data = Frames(run, reach)
    rows = len(PANELS)
    fig = make_subplots(
        rows=rows,
        cols=2,
        column_widths=[0.64, 0.36],
        specs=[[{"rowspan": rows}, {}], *[[None, {}] for _ in range(rows - 1)]],
        subplot_titles=["", *(p[0] for p in PANELS)],
        horizontal_spacing=0.07,
        vertical_spacing=0.07,
    )
    # The page opens at the last snapshot, where the run has got to; play starts from the first.
    first, counts = frames_data.traces(int(keep[-1]))
    arena = {"row": 1, "col": 1}
    fig.add_trace(
        go.Scatter(
            mode="lines",
            line={"color": palette.EDGE_FAINT, "width": 1},
            hoverinfo="skip",
            name=f"graph edges ≤ {reach:g}δ",
            **first[TRACE_INDEX["edges"]],
        ),
        **arena,
    )
    for s, (colour, name) in enumerate(
        ((palette.GUIDE_F1, "u<sup>F₁</sup> (to 𝒮)"), (palette.GUIDE_F2, "u<sup>F₂</sup> (to 𝒯)"))
    ):
        d = first[TRACE_INDEX["u1"] + s]
        fig.add_trace(
            go.Scatter(
                x=d["x"],
                y=d["y"],
                mode="lines+markers",
                line={"color": colour, "width": 1.3},
                marker={"symbol": "arrow", "angleref": "previous", "color": colour, **d["marker"]},
                name=f"guide vectors {name}",
                hoverinfo="skip",
            ),
            **arena,
        )
    for colour, key, label in (
        (palette.PATH_ST, "path_st", "encoded path S→T"),
        (palette.PATH_TS, "path_ts", "encoded path T→S"),
    ):
        fig.add_trace(
            go.Scatter(
                name=label,
                mode="lines+markers",
                line={"color": colour, "width": 2.5},
                marker={"size": 3, "color": colour},
                hoverinfo="skip",
                **first[TRACE_INDEX[key]],
            ),
            **arena,
        )
    for s, key in enumerate(("w1", "w2")):
        d = first[TRACE_INDEX["beacons_w1"] + s]
        hover: dict[str, Any] = (
            {
                "customdata": d["customdata"],
                "name": "beacons",
                "hovertemplate": hover_template(STATE_LABEL[BEACON]),
            }
            if s == 0
            else {"hoverinfo": "skip", "showlegend": False, "visible": False, "name": "beacons"}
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
            **arena,
        )
    for code, colour in ((F1, palette.FORAGER_F1), (F2, palette.FORAGER_F2)):
        d = first[TRACE_INDEX["foragers_f1"] + code - F1]
        fig.add_trace(
            go.Scatter(
                mode="markers",
                marker={"color": colour, "size": 7, "line": {"color": "white", "width": 0.5}},
                hovertemplate=hover_template(STATE_LABEL[code], frames_data.forager_values),
                name=f"foragers {STATE_LABEL[code].split(' ', 1)[0]}",
                **d,
            ),
            **arena,
        )
    fig.add_trace(
        go.Scatter(
            x=[0.0],
            y=[sc.arena.height + 0.05],
            mode="text",
            textposition="top right",
            textfont={"size": 13, "color": "#2a3f5f"},
            cliponaxis=False,
            hoverinfo="skip",
            showlegend=False,
            **first[TRACE_INDEX["clock"]],
        ),
        **arena,
    )

    ts = run.timeseries
    duration = float(sc.run.duration)
    markers: list[tuple[float, float]] = []
    for r, (_, ylabel, lines) in enumerate(PANELS, start=1):
        lo, hi = math.inf, -math.inf
        for col, label, colour, fmt in lines:
            if col not in ts:
                continue
            y = pd.to_numeric(ts[col], errors="coerce").to_numpy(dtype=float)
            if np.isfinite(y).any():
                lo, hi = min(lo, float(np.nanmin(y))), max(hi, float(np.nanmax(y)))
            fig.add_trace(
                go.Scatter(
                    x=ts["t"].to_numpy(dtype=float),
                    y=y,
                    mode="lines",
                    name=label,
                    line={"color": colour, "width": 1.5},
                    legend=f"legend{r + 1}",
                    showlegend=len(lines) > 1,
                    hovertemplate=f"{label} %{{y:{fmt}}} at t = %{{x:{TIME}}} s<extra></extra>",
                ),
                row=r,
                col=2,
            )
        if not math.isfinite(lo):
            lo, hi = 0.0, 1.0
        if hi <= lo:
            hi = lo + 1.0
        markers.append((lo, hi))
        # Room above the lines for a panel's legend, which runs along its top.
        top = hi + (0.35 if len(lines) > 1 else 0.05) * (hi - lo)
        fig.update_xaxes(range=[0.0, duration], row=r, col=2)
        fig.update_yaxes(
            range=[lo - 0.05 * (hi - lo), top],
            title={"text": ylabel, "font": {"size": 11}, "standoff": 2},
            row=r,
            col=2,
        )
    n_static = len(fig.data)
    t0 = counts["t"]
    for r, (lo, hi) in enumerate(markers, start=1):
        fig.add_trace(
            go.Scatter(
                x=[t0, t0],
                y=[lo, hi],
                mode="lines",
                line={"color": "#d62728", "width": 1.5, "dash": "dot"},
                hoverinfo="skip",
                showlegend=False,
            ),
            row=r,
            col=2,
        )
    marker_idx = list(range(n_static, n_static + len(markers)))
    changing = list(range(len(TRACES))) + marker_idx

    frames = []
    for k in keep.tolist():
        data, c = frames_data.traces(k)
        data = data + [{"x": [c["t"], c["t"]]} for _ in markers]
        frames.append(
            go.Frame(
                name=str(k),
                data=[go.Scatter(**d) for d in data],
                traces=changing,
            )
        )
    fig.frames = frames

    a = sc.arena
    shapes, labels = _arena_shapes(run)
    fig.update_xaxes(
        range=[-0.05, a.width + 0.05], title_text="x [m]", row=1, col=1, constrain="domain"
    )
    fig.update_yaxes(
        range=[-0.05, a.height + 0.05],
        title_text="y [m]",
        scaleanchor="x",
        scaleratio=1,
        row=1,
        col=1,
        constrain="domain",
    )
    for r in range(1, rows + 1):
        fig.update_xaxes(title_text="t [s]" if r == rows else None, row=r, col=2)
    play = {
        "frame": {"duration": 120, "redraw": False},
        "fromcurrent": True,
        "transition": {"duration": 0},
        "mode": "immediate",
    }
    pause = {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"}
    step_args = {
        "frame": {"duration": 0, "redraw": False},
        "mode": "immediate",
        "transition": {"duration": 0},
    }
    i_w1, i_w2 = TRACE_INDEX["beacons_w1"], TRACE_INDEX["beacons_w2"]
    legends = {
        f"legend{r + 1}": {
            "orientation": "h",
            "x": fig.layout[f"xaxis{r + 1}"].domain[0],
            "xanchor": "left",
            "y": fig.layout[f"yaxis{r + 1}"].domain[1],
            "yanchor": "top",
            "font": {"size": 10},
            "bgcolor": "rgba(255,255,255,0.7)",
        }
        for r in range(1, rows + 1)
    }
    fig.update_layout(
        title={"text": _title(run), "x": 0.01, "y": 0.985, "font": {"size": 15}},
        template="plotly_white",
        width=1400,
        height=860,
        margin={"l": 60, "r": 20, "t": 110, "b": 185},
        hovermode="closest",
        shapes=shapes,
        annotations=[*fig.layout.annotations, *labels],
        legend={
            "orientation": "h",
            "x": 0.0,
            "y": -0.235,
            "yanchor": "top",
            "font": {"size": 11},
        },
        **legends,
        updatemenus=[
            {
                "type": "buttons",
                "direction": "left",
                "x": 0.0,
                "y": -0.135,
                "xanchor": "left",
                "yanchor": "top",
                "pad": {"t": 0, "r": 10},
                "showactive": False,
                "buttons": [
                    {"label": "▶ play", "method": "animate", "args": [None, play]},
                    {"label": "❚❚ pause", "method": "animate", "args": [[None], pause]},
                ],
            },
            {
                # In the row of play and pause, right of the slider, far from the arena:
                # a robot's hover label, drawn over every button, reaches beyond the arena.
                "type": "buttons",
                "direction": "left",
                "x": 0.655,
                "y": -0.135,
                "xanchor": "left",
                "yanchor": "top",
                "pad": {"t": 0, "r": 10},
                "active": 0,
                "buttons": [
                    {
                        "label": "beacons by ω<sup>F₁</sup>",
                        "method": "restyle",
                        "args": [
                            {
                                "visible": [True, False],
                                "marker.opacity": [1.0, 1.0],
                                "marker.showscale": [True, True],
                                "showlegend": [True, False],
                            },
                            [i_w1, i_w2],
                        ],
                    },
                    {
                        "label": "beacons by ω<sup>F₂</sup>",
                        "method": "restyle",
                        "args": [
                            {
                                "visible": [True, True],
                                "marker.opacity": [0.0, 1.0],
                                "marker.showscale": [False, True],
                                # The legend shows the beacons seen, not the transparent ones.
                                "showlegend": [False, True],
                            },
                            [i_w1, i_w2],
                        ],
                    },
                ],
            },
        ],
        sliders=[
            {
                "active": len(keep) - 1,
                "x": 0.12,
                "len": 0.52,
                "y": -0.1,
                "yanchor": "top",
                "pad": {"t": 0},
                "currentvalue": {
                    "prefix": "t = ",
                    "suffix": " s",
                    "font": {"size": 14, "color": "#2a3f5f"},
                },
                # One step per frame: their labels would overlap, so only the
                # current one is shown, above the slider.
                "font": {"color": "rgba(0,0,0,0)", "size": 1},
                "ticklen": 0,
                "minorticklen": 0,
                "steps": [
                    {
                        "label": f"{float(snaps['t'][k]):g}",
                        "method": "animate",
                        "args": [[str(k)], step_args],
                    }
                    for k in keep.tolist()
                ],
            }
        ],
    )
    return fig, len(frames)


def write_view(
    run: RunResult | str | Path,
    out: str | Path,
    reach: float = 1.0,
    max_frames: int = DEFAULT_MAX_FRAMES,
) -> ViewReport:
    """Write the interactive page of a run as one self-contained HTML file.

    Parameters
    ----------
    run : RunResult or path
        A run, or its run directory.
    out : str or Path
        The HTML file to write.
    reach : float
        Graph edges join beacons at most ``reach``·δ apart.
    max_frames : int
        Most snapshots to show; above, every k-th one (:func:`frame_indices`).

    Returns
    -------
    ViewReport

    Raises
    ------
    ViewError
        If the run cannot be shown, Plotly is missing, or ``max_frames`` < 2.
    """
    start = time.perf_counter()
    if max_frames < 2:
        raise ViewError(f"--max-frames {max_frames}: show at least 2 frames")
    if not isinstance(run, RunResult):
        run = load_for_view(run)
    try:
        fig, frames = build_figure(run, reach, max_frames)
    except RunInputError as exc:
        raise ViewError(str(exc)) from None
    out = Path(out)
    fig.write_html(
        out,
        include_plotlyjs=True,
        full_html=True,
        auto_play=False,
        config={"displaylogo": False, "responsive": False},
        div_id="view",
    )
    return ViewReport(
        path=out,
        frames=frames,
        snapshots=len(run.snapshots["t"]),
        size=out.stat().st_size,
        seconds=time.perf_counter() - start,
        snapshot_every=float(run.scenario.run.snapshot_every),
    )
