"""What one frame of the page shows: the robots, guide vectors, beacon graph and paths at one snapshot.

The page (:mod:`eventswarm.view.page`) is a Plotly figure whose first traces
change from frame to frame (:data:`TRACES`); :class:`Frames` computes their
data for every snapshot kept (:func:`frame_indices`) from a run read with
:func:`load_for_view`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eventswarm.config import palette
from eventswarm.graph.build import beacon_graph
from eventswarm.graph.measures import EncodedPath, encoded_path
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.rundir.files import RunInputError, RunResult, load_run
from eventswarm.space.arena import Arena

__all__ = [
    "DEFAULT_MAX_FRAMES",
    "SIZE_BUDGET",
    "TRACES",
    "ViewError",
    "ViewReport",
    "frame_indices",
    "load_for_view",
]

#: Snapshots shown at most by default: above it, every k-th snapshot is kept
#: (the first and the last always), and the command says so.
DEFAULT_MAX_FRAMES = 500
#: The page's size budget [bytes]: ``paper-obstacle`` with a snapshot every
#: second (401 frames) stays below it; a larger page gets a warning.
SIZE_BUDGET = 10_000_000

#: Names of the traces, in the figure's order. The first ones change with
#: the frame; the time series after them do not, except their time markers.
TRACES = (
    "edges",
    "u1",
    "u2",
    "path_st",
    "path_ts",
    "beacons_w1",
    "beacons_w2",
    "foragers_f1",
    "foragers_f2",
    "clock",
)
TRACE_INDEX = {name: k for k, name in enumerate(TRACES)}

#: Number formats of the hover text (d3-format): every measured value to 4
#: significant digits, trailing zeros dropped; counts whole; times to 0.1 s,
#: as the clock above the arena shows them.
REAL, COUNT, TIME = ".4~g", ",.0f", ".1f"

#: Time-series panels: title, y-axis label, then (column, label, colour, format) of each line.
PANELS: tuple[tuple[str, str, tuple[tuple[str, str, str, str], ...]], ...] = (
    ("round trips", "round trips", (("round_trips", "round trips", palette.SERIES, REAL),)),
    (
        "robots by state",
        "robots",
        (
            ("beacons", "beacons B", palette.BEACON, COUNT),
            ("foragers_f1", "foragers F₁", palette.FORAGER_F1, COUNT),
            ("foragers_f2", "foragers F₂", palette.FORAGER_F2, COUNT),
        ),
    ),
    (
        "social entropy (of random)",
        "H / H<sub>random</sub>",
        (("entropy_normalised", "entropy", palette.ENTROPY, REAL),),
    ),
    (
        "radio (so far)",
        "packets",
        (
            ("radio.sent", "sent", palette.SERIES, COUNT),
            ("radio.delivered", "delivered", palette.RADIO_DELIVERED, COUNT),
            ("radio.capped", "capped", palette.RADIO_CAPPED, COUNT),
            ("radio.collided", "collided", palette.RADIO_COLLIDED, COUNT),
            ("radio.lost", "lost", palette.RADIO_LOST, COUNT),
        ),
    ),
)

STATE_LABEL = {BEACON: "B (beacon)", F1: "F₁ (to 𝒯)", F2: "F₂ (to 𝒮)"}
W_LABEL = {"w1": "ω<sup>F₁</sup>", "w2": "ω<sup>F₂</sup>"}


class ViewError(ValueError):
    """A run the view cannot show, or a missing optional dependency."""


@dataclass(frozen=True)
class ViewReport:
    """What :func:`write_view` wrote.

    Attributes
    ----------
    path : Path
        The HTML file.
    frames : int
        Animation frames (snapshots shown).
    snapshots : int
        Snapshots in the run.
    size : int
        Size of the file [bytes].
    seconds : float
        Time taken to build and write it [s].
    snapshot_every : float
        The run's snapshot period [s].
    """

    path: Path
    frames: int
    snapshots: int
    size: int
    seconds: float
    snapshot_every: float

    @property
    def thinned(self) -> bool:
        """Whether some snapshots were left out."""
        return self.frames < self.snapshots

    @property
    def over_budget(self) -> bool:
        """Whether the page is larger than :data:`SIZE_BUDGET`."""
        return self.size > SIZE_BUDGET


def load_for_view(path: str | Path) -> RunResult:
    """Read a run directory for the view, with a plain error for what it lacks.

    Parameters
    ----------
    path : str or Path
        A run directory.

    Returns
    -------
    RunResult

    Raises
    ------
    ViewError
        If ``path`` is not a run directory, is damaged, or has no snapshots
        or beacon record (:func:`eventswarm.rundir.files.load_run`).
    """
    try:
        return load_run(path)
    except RunInputError as exc:
        raise ViewError(str(exc)) from None


def frame_indices(count: int, max_frames: int) -> np.ndarray:
    """Snapshots to show: all of them, or every k-th one, the last always.

    Parameters
    ----------
    count : int
        Snapshots in the run (≥ 1).
    max_frames : int
        Most frames to show (≥ 2).

    Returns
    -------
    numpy.ndarray
        Ascending snapshot indices, at most ``max_frames``, starting at 0 and
        ending at ``count - 1``.
    """
    if count <= max_frames:
        return np.arange(count)
    step = math.ceil((count - 1) / (max_frames - 1))
    idx = np.arange(0, count, step)
    if idx[-1] != count - 1:
        idx = np.append(idx, count - 1) if len(idx) < max_frames else np.append(idx[:-1], count - 1)
    return idx


def _segments(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polyline coordinates of segments a[i] → b[i], separated by NaN gaps."""
    n = len(a)
    xy = np.full((n, 3, 2), np.nan, dtype=np.float32)
    xy[:, 0] = a
    xy[:, 1] = b
    flat = xy.reshape(-1, 2)
    return flat[:, 0], flat[:, 1]


def placeholder(trace: dict[str, Any]) -> dict[str, Any]:
    """Give a trace with no point one undrawn (NaN) point.

    Plotly leaves a trace without points out of the legend, and frames are
    played without redrawing it (which is what keeps playback fast): a trace
    empty in the frame the page opens at, like the foragers F₂ early on, would never get its
    entry.
    """
    if "x" not in trace or len(trace["x"]):
        return trace
    out = dict(trace, x=np.full(1, np.nan, np.float32), y=np.full(1, np.nan, np.float32))
    if "customdata" in trace:
        out["customdata"] = np.full((1, trace["customdata"].shape[1]), np.nan, np.float32)
    if "marker" in trace:
        out["marker"] = {k: np.zeros(1, np.float32) for k in trace["marker"]}
    return out


def _path_text(path: EncodedPath) -> str:
    if path.reached:
        return f"reached, {path.length:.2f} m"
    return f"not reached ({path.end})"


def _clock(counts: dict[str, Any], reach: float) -> str:
    """Return the text above the arena: time, counts, edges and encoded paths of a frame."""
    b = counts["beacons"]
    return (
        f"<b>t = {counts['t']:.1f} s</b>: {b} beacon{'' if b == 1 else 's'}, "
        f"{counts['f1']} F₁, {counts['f2']} F₂, {counts['edges']} edges ≤ {reach:g}δ<br>"
        f"encoded path {counts['path']}"
    )


class Frames:
    """The changing traces of every frame, from the run's snapshots and beacon graph."""

    def __init__(self, run: RunResult, reach: float) -> None:
        self.run = run
        self.reach = reach
        self.arena = Arena.from_scenario(run.scenario)
        snaps = run.snapshots
        self.snaps = snaps
        beacon = snaps["state"] == BEACON
        w = snaps["weights"]
        # One scale for the whole run, so that growth shows as growth.
        self.w_top = [
            float(w[..., s][beacon].max()) if beacon.any() and w[..., s][beacon].max() > 0 else 1.0
            for s in (0, 1)
        ]
        g = np.hypot(snaps["guides"][..., 0], snaps["guides"][..., 1])
        g_top = float(g[beacon].max()) if beacon.any() and g[beacon].max() > 0 else 1.0
        a = run.scenario.arena
        # The longest guide vector is drawn 6 % of the arena's larger side long.
        self.u_scale = 0.06 * max(a.width, a.height) / g_top
        # Foragers hold no ω and u in this model; if so in every snapshot of
        # the run, their hover data is only their id, which keeps the page small.
        foragers = (snaps["state"] == F1) | (snaps["state"] == F2)
        self.forager_values = bool(w[foragers].any() or snaps["guides"][foragers].any())

    def robots(self, k: int, mask: np.ndarray, values: bool = True) -> dict[str, Any]:
        """Positions and hover data of the robots ``mask`` of snapshot ``k``.

        The hover data (``customdata``) is, per robot, its id, ω^{F₁},
        ω^{F₂}, u^{F₁} and u^{F₂}, or its id alone without ``values``.
        """
        snaps = self.snaps
        ids = np.flatnonzero(mask)
        pos = snaps["pos"][k][ids].astype(np.float32)
        w = snaps["weights"][k][ids]
        if values:
            u = snaps["guides"][k][ids].reshape(-1, 4)
            custom = np.column_stack([ids, w, u]).astype(np.float32)
        else:
            custom = ids.astype(np.float32).reshape(-1, 1)
        return {"x": pos[:, 0], "y": pos[:, 1], "customdata": custom, "w": w}

    def traces(self, k: int) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        """Return the changing traces of snapshot ``k`` (in :data:`TRACES` order) and its counts."""
        snaps = self.snaps
        t = float(snaps["t"][k])
        state = snaps["state"][k]
        graph = beacon_graph(self.run, t, self.reach)
        forth = encoded_path(graph, self.arena, "nest")
        back = encoded_path(graph, self.arena, "target")
        out: list[dict[str, Any]] = []
        nodes = graph.nodes
        ex, ey = _segments(
            np.array([(nodes[a]["x"], nodes[a]["y"]) for a, _ in graph.edges()]).reshape(-1, 2),
            np.array([(nodes[b]["x"], nodes[b]["y"]) for _, b in graph.edges()]).reshape(-1, 2),
        )
        out.append({"x": ex, "y": ey})
        beacon = state == BEACON
        at = snaps["pos"][k][beacon]
        for s in (0, 1):
            tip = at + snaps["guides"][k][beacon, s, :] * self.u_scale
            x, y = _segments(at, tip)
            size = np.tile(np.array([0, 7, 0], dtype=np.uint8), len(at))
            out.append({"x": x, "y": y, "marker": {"size": size}})
        for path in (forth, back):
            pts = path.points.astype(np.float32).reshape(-1, 2)
            out.append({"x": pts[:, 0], "y": pts[:, 1]})
        b = self.robots(k, beacon)
        for s in (0, 1):
            w = b["w"][:, s]
            trace = {
                "x": b["x"],
                "y": b["y"],
                "marker": {
                    "color": w.astype(np.float32),
                    "size": (5.0 + 11.0 * w / self.w_top[s]).astype(np.float32),
                },
            }
            # The ω^{F₁} trace carries the hover data of both (it stays on,
            # transparent, while the ω^{F₂} one is shown): no copy of it.
            if s == 0:
                trace["customdata"] = b["customdata"]
            out.append(trace)
        counts = {"t": t, "beacons": int(beacon.sum()), "edges": graph.number_of_edges()}
        for code, key in ((F1, "f1"), (F2, "f2")):
            f = self.robots(k, state == code, self.forager_values)
            out.append({"x": f["x"], "y": f["y"], "customdata": f["customdata"]})
            counts[key] = len(f["x"])
        counts["path"] = f"S→T {_path_text(forth)} | T→S {_path_text(back)}"
        out.append({"text": [_clock(counts, self.reach)]})
        return [placeholder(d) for d in out], counts


def hover_template(state: str, values: bool = True) -> str:
    """Hover template of a robot; without ``values`` its ω and u are all zero.

    Every value in the formats :data:`REAL` (ω, u, the position) and
    :data:`COUNT` (the id).
    """
    if values:
        held = (
            f"ω<sup>F₁</sup> %{{customdata[1]:{REAL}}}, ω<sup>F₂</sup> %{{customdata[2]:{REAL}}}<br>"
            f"u<sup>F₁</sup> (%{{customdata[3]:{REAL}}}, %{{customdata[4]:{REAL}}})<br>"
            f"u<sup>F₂</sup> (%{{customdata[5]:{REAL}}}, %{{customdata[6]:{REAL}}})<br>"
        )
    else:
        held = (
            "ω<sup>F₁</sup> 0, ω<sup>F₂</sup> 0<br>u<sup>F₁</sup> (0, 0)<br>"
            "u<sup>F₂</sup> (0, 0) (foragers hold none)<br>"
        )
    return (
        f"robot %{{customdata[0]:{COUNT}}}<br>state {state}<br>{held}"
        f"x %{{x:{REAL}}} m, y %{{y:{REAL}}} m<extra></extra>"
    )
