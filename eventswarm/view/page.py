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

from eventswarm.config import palette
from eventswarm.rundir.files import RunInputError, RunResult
from eventswarm.view.arena import add_arena_traces, arena_axes, arena_shapes
from eventswarm.view.controls import controls, panel_legends
from eventswarm.view.frames import (
    DEFAULT_MAX_FRAMES,
    PANELS,
    TRACES,
    Frames,
    ViewError,
    ViewReport,
    frame_indices,
    load_for_view,
)
from eventswarm.view.series import add_series, add_time_lines

__all__ = ["build_figure", "run_notes", "write_view"]


def _title(run: RunResult) -> str:
    sc = run.scenario
    return (
        f"<b>{sc.name}</b> (seed {run.seed}, {sc.policy}, N = {sc.swarm.n}, "
        f"T = {sc.run.duration:g} s)<br>"
        f"<span style='font-size:12px;color:{palette.TEXT_NOTE}'>{run_notes(run)}</span>"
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
    add_arena_traces(fig, first, frames_data, reach, sc.arena.height)
    ranges = add_series(fig, run.timeseries, float(sc.run.duration))
    changing = list(range(len(TRACES))) + add_time_lines(fig, ranges, counts["t"])

    frames = []
    for k in keep.tolist():
        data, c = frames_data.traces(k)
        data = data + [{"x": [c["t"], c["t"]]} for _ in ranges]
        frames.append(
            go.Frame(
                name=str(k),
                data=[go.Scatter(**d) for d in data],
                traces=changing,
            )
        )
    fig.frames = frames

    shapes, labels = arena_shapes(run)
    arena_axes(fig, sc.arena.width, sc.arena.height)
    for r in range(1, rows + 1):
        fig.update_xaxes(title_text="t [s]" if r == rows else None, row=r, col=2)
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
        **panel_legends(fig, rows),
        **controls(keep, snaps["t"]),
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
