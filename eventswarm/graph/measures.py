r"""Analyses of the beacon graph: gradients, the encoded path, convergence, coverage.

Every function here is pure: it reads a graph built by
:func:`eventswarm.graph.build.beacon_graph` (or by hand, with the same node
and graph attributes), or arrays of snapshots, and returns numbers. The
paper (Section V) states that "the weights converge on average to a fixed
point forming a gradient outwards from 𝒮 and 𝒯"; these functions measure
that claim on a run.

Node attributes used: ``x``, ``y``, ``w1``, ``w2`` (ω^{F₁}, ω^{F₂}), ``u1x``,
``u1y``, ``u2x``, ``u2y`` (u^{F₁}, u^{F₂}), ``covers_nest``,
``covers_target``. Graph attributes used by :func:`encoded_path`: ``range``
(δ), ``v0``, ``tau`` (τ), ``w_min``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import networkx as nx
import numpy as np
import pandas as pd
import shapely
from scipy.stats import spearmanr

from eventswarm.model.equations import guidance
from eventswarm.space.arena import Arena

__all__ = [
    "HOLD",
    "SMOOTH",
    "TOL_U",
    "TOL_W",
    "Convergence",
    "EncodedPath",
    "convergence",
    "coverage",
    "encoded_path",
    "evolution",
    "falling_share",
    "gradient",
    "hop_distances",
    "passable",
    "settle_time",
    "spearman_gradient",
    "trailing_mean",
]

#: Default tolerance of the relative rate of change of ω [1/s], applied to its
#: trailing mean over :data:`SMOOTH`: the largest change of a beacon's weight
#: between two snapshots, per second, as a share of the largest weight. It is
#: 1.2 times the largest trailing mean after t = 1000 s in 16 runs of 2000 s
#: (both arenas, both bodies, seeds 0–3; ``analysis/convergence_tolerance.py``),
#: so that a swarm whose weights only fluctuate stays below it.
TOL_W = 0.006
#: Default tolerance of the relative rate of change of u [1/s], chosen as for
#: ω with the length of the longest guide vector. Guide vectors average noisy
#: velocities and stay noisier than weights.
TOL_U = 0.012
#: Window of the trailing mean of the rates [s]: a rate spikes whenever one
#: beacon is visited by an unusual forager, so a single interval says little.
SMOOTH = 100.0
#: How long the smoothed rates must have stayed below their tolerances by the
#: end of the series for the weights to count as settled [s]; a shorter stretch
#: cannot be told from a lull.
HOLD = 200.0

Region = Literal["nest", "target"]
_COVERS = {"nest": "covers_nest", "target": "covers_target"}


def passable(graph: nx.Graph) -> nx.Graph:
    """Return a read-only view of ``graph`` without its edges of kind ``"blocked"``.

    Edges that cross an obstacle (``beacon_graph(..., blocked=True)``) join
    beacons a robot cannot travel between in a straight line, so the
    measures of the graph leave them out.
    """

    def clear(a: int, b: int) -> bool:
        return bool(graph.edges[a, b].get("kind", "clear") != "blocked")

    return nx.subgraph_view(graph, filter_edge=clear)


def hop_distances(graph: nx.Graph, region: Region) -> dict[int, int]:
    """Hop distance of every beacon from the beacons covering a region.

    Parameters
    ----------
    graph : networkx.Graph
        A beacon graph; edges of kind ``"blocked"`` are not followed.
    region : {"nest", "target"}
        𝒮 or 𝒯. The sources (hop 0) are the beacons with ``covers_nest``
        (resp. ``covers_target``): those within δ of a point of the region,
        which a forager inside it can hear, and whose weight it rewards.

    Returns
    -------
    dict
        Node → hops, for the beacons connected to a source; others are absent.

    Notes
    -----
    Breadth-first search from all sources at once, O(V + E).
    """
    sources = sorted(n for n, c in graph.nodes(data=_COVERS[region]) if c)
    if not sources:
        return {}
    layers = nx.bfs_layers(passable(graph), sources)
    return {n: hop for hop, layer in enumerate(layers) for n in layer}


def _slot(region: Region) -> str:
    # ω^{F₁} is rewarded in 𝒮 (γ for F₁ foragers there), ω^{F₂} in 𝒯.
    return "w1" if region == "nest" else "w2"


def spearman_gradient(graph: nx.Graph, region: Region) -> float:
    r"""Spearman rank correlation of a weight with hop distance from its source region.

    ρ_s between ω^{F₁} and the hop distance from 𝒮 (``region="nest"``), or
    between ω^{F₂} and the hop distance from 𝒯 (``region="target"``), over
    the beacons connected to the region. A gradient outwards from the region
    gives a negative value.

    Returns
    -------
    float
        In [−1, 1]; NaN with fewer than three such beacons, or if the weights
        or the hops are all equal.
    """
    hops = hop_distances(graph, region)
    nodes = sorted(hops)
    w = np.array([graph.nodes[n][_slot(region)] for n in nodes], dtype=float)
    h = np.array([hops[n] for n in nodes], dtype=float)
    if len(nodes) < 3 or np.all(w == w[0]) or np.all(h == h[0]):
        return math.nan
    return float(spearmanr(w, h).statistic)


def falling_share(graph: nx.Graph, region: Region) -> float:
    """Share of edges along which the weight falls away from its source region.

    Over the edges whose two ends are connected to the region and lie at
    different hop distances from it: the share whose end nearer the region
    has the strictly larger weight (ω^{F₁} for 𝒮, ω^{F₂} for 𝒯). Edges of
    kind ``"blocked"`` do not count.

    Returns
    -------
    float
        In [0, 1]; NaN if no edge qualifies.
    """
    hops = hop_distances(graph, region)
    key = _slot(region)
    falls = total = 0
    for a, b in passable(graph).edges():
        if a not in hops or b not in hops or hops[a] == hops[b]:
            continue
        near, far = (a, b) if hops[a] < hops[b] else (b, a)
        total += 1
        falls += graph.nodes[near][key] > graph.nodes[far][key]
    return falls / total if total else math.nan


def gradient(graph: nx.Graph) -> dict[str, float]:
    """Measure the gradient of both weights.

    Returns
    -------
    dict
        ``spearman_f1``, ``spearman_f2`` (:func:`spearman_gradient` for 𝒮
        and 𝒯) and ``falling_share_f1``, ``falling_share_f2``
        (:func:`falling_share`).
    """
    return {
        "spearman_f1": spearman_gradient(graph, "nest"),
        "spearman_f2": spearman_gradient(graph, "target"),
        "falling_share_f1": falling_share(graph, "nest"),
        "falling_share_f2": falling_share(graph, "target"),
    }


@dataclass(frozen=True)
class EncodedPath:
    """The walk that follows the guidance encoded by the beacons.

    Attributes
    ----------
    points : numpy.ndarray
        The walk's positions, shape ``(k, 2)``, from the start.
    reached : bool
        Whether it reached the goal region.
    end : str
        Why it stopped: ``reached``, ``no_beacon`` (none within δ),
        ``undefined`` (guidance undefined: every weight below ``w_min``, or a
        zero sum), ``blocked`` (the step would cross a wall or an obstacle
        even after sliding along it),
        ``loop`` (it came back within half a step of a point it had visited
        two or more steps before) or ``step_limit``.
    length : float
        Length [m] of the walk outside both regions, from where it last
        leaves the start region to where it enters the goal; NaN if it did
        not arrive.
    length_ratio : float
        ``length`` / L, with L the shortest obstacle-avoiding path between
        the regions (``lower_bound.path_length``); at least 1. NaN if it did
        not arrive or L = 0.
    """

    points: np.ndarray
    reached: bool
    end: str
    length: float
    length_ratio: float


def _crossing(p: np.ndarray, q: np.ndarray, c: np.ndarray, r: float, leaving: bool) -> np.ndarray:
    """Where the segment p → q crosses the circle (c, r): leaving or entering the disc."""
    d = q - p
    f = p - c
    # Products written out, not ``@``: a BLAS dot picks its kernel (FMA or not) by processor.
    a = float(d[0] * d[0] + d[1] * d[1])
    b = 2.0 * float(d[0] * f[0] + d[1] * f[1])
    c0 = float(f[0] * f[0] + f[1] * f[1]) - r * r
    root = math.sqrt(max(b * b - 4.0 * a * c0, 0.0))
    s = (-b + root) / (2.0 * a) if leaving else (-b - root) / (2.0 * a)
    return p + min(1.0, max(0.0, s)) * d


def encoded_path(
    graph: nx.Graph, arena: Arena, start: Region = "nest", max_steps: int | None = None
) -> EncodedPath:
    r"""Follow the guidance the beacons encode, from the centre of one region to the other.

    A noise-free forager without exploration: from the centre of 𝒮 (state
    F₁, so reading ω^{F₂} and u^{F₂}) or of 𝒯 (state F₂, reading ω^{F₁} and
    u^{F₁}), at each step it takes the beacons within δ, computes the guidance
    v̂ with :func:`eventswarm.model.equations.guidance` (μ = 1, no ε) and moves by
    v̂τ, a step of v₀τ, until it is in the other region. A step that would
    cross a wall or an obstacle slides along it instead, as a body pushed
    against it: its component into the nearest boundary is removed.

    Parameters
    ----------
    graph : networkx.Graph
        A beacon graph, with graph attributes ``range``, ``v0``, ``tau``,
        ``w_min``.
    arena : Arena
        The arena: regions, obstacles and the shortest path L.
    start : {"nest", "target"}
        Where the walk starts; it aims for the other region.
    max_steps : int, optional
        Step limit; default ⌈10 (L + r_S + r_T) / (v₀τ)⌉, i.e. ten times the
        distance between the centres around the obstacles.

    Returns
    -------
    EncodedPath
        See its attributes for the definitions of ``end`` and ``length``.

    Notes
    -----
    O(steps × V): every step scans the beacons.
    """
    g = graph.graph
    delta, v0, tau, w_min = float(g["range"]), float(g["v0"]), float(g["tau"]), float(g["w_min"])
    step = v0 * tau
    nodes = sorted(graph.nodes)
    data = graph.nodes
    xy = np.array([(data[n]["x"], data[n]["y"]) for n in nodes], dtype=float).reshape(-1, 2)
    s = "2" if start == "nest" else "1"
    w = [float(data[n]["w" + s]) for n in nodes]
    u = [(float(data[n][f"u{s}x"]), float(data[n][f"u{s}y"])) for n in nodes]
    if start == "nest":
        c0, r0, c1, r1 = (
            arena.nest_center,
            arena.nest_radius,
            arena.target_center,
            arena.target_radius,
        )
    else:
        c0, r0, c1, r1 = (
            arena.target_center,
            arena.target_radius,
            arena.nest_center,
            arena.nest_radius,
        )
    shortest = arena.shortest_path()[0]
    if max_steps is None:
        max_steps = math.ceil(10.0 * (shortest + r0 + r1) / step)

    pts = [np.array(c0, dtype=float)]
    end = "step_limit"
    for _ in range(max_steps):
        x = pts[-1]
        if math.hypot(*(x - c1)) <= r1:
            end = "reached"
            break
        near = np.flatnonzero(np.hypot(*(xy - x).T) <= delta) if len(xy) else np.empty(0, dtype=int)
        if near.size == 0:
            end = "no_beacon"
            break
        v = guidance([w[j] for j in near], [u[j] for j in near], v0, w_min)
        if v is None:
            end = "undefined"
            break
        nxt = x + tau * np.asarray(v)
        if not arena.segment_free(x, nxt):
            slid = _slide(arena, x, nxt)
            if slid is None:
                end = "blocked"
                break
            nxt = slid
        pts.append(nxt)
        if len(pts) > 2 and np.min(np.hypot(*(np.asarray(pts[:-2]) - nxt).T)) < 0.5 * step:
            end = "loop"
            break
    else:
        if math.hypot(*(pts[-1] - c1)) <= r1:
            end = "reached"
    points = np.asarray(pts)
    if end != "reached":
        return EncodedPath(points, False, end, math.nan, math.nan)
    return EncodedPath(points, True, end, *_clipped_length(points, c0, r0, c1, r1, shortest))


def _slide(arena: Arena, x: np.ndarray, nxt: np.ndarray) -> np.ndarray | None:
    """Remove the component of the step x → nxt into the nearest boundary; None if still blocked."""
    # A body pushed against a wall or an obstacle keeps only its motion along it.
    q = arena.nearest_boundary(x[None, :])[0]
    normal = x - q
    size = math.hypot(*normal)
    if size == 0.0:
        return None
    normal /= size
    d = nxt - x
    into = float(d[0] * normal[0] + d[1] * normal[1])  # not ``@``: see _crossing
    if into < 0.0:
        d = d - into * normal
    moved = x + d
    if math.hypot(*d) < 1e-6 * math.hypot(*(nxt - x)) or not arena.segment_free(x, moved):
        return None
    return moved


def _clipped_length(
    points: np.ndarray, c0: np.ndarray, r0: float, c1: np.ndarray, r1: float, shortest: float
) -> tuple[float, float]:
    if len(points) < 2:
        # Started inside the goal: the regions overlap.
        return 0.0, math.nan
    inside = np.flatnonzero(np.hypot(*(points - c0).T) <= r0)
    j = int(inside[-1]) if inside.size else 0
    if j == len(points) - 1:
        # Ended in both regions at once: they overlap there.
        return 0.0, math.nan
    exit_pt = (
        _crossing(points[j], points[j + 1], c0, r0, leaving=True) if inside.size else points[0]
    )
    entry = _crossing(points[-2], points[-1], c1, r1, leaving=False)
    if j + 1 == len(points) - 1:
        length = float(np.hypot(*(entry - exit_pt)))
    else:
        line = np.vstack((exit_pt, points[j + 1 : -1], entry))
        length = float(np.hypot(*np.diff(line, axis=0).T).sum())
    return length, (length / shortest if shortest > 0.0 else math.nan)


@dataclass(frozen=True)
class Convergence:
    """How fast the weights and guide vectors still change, snapshot to snapshot, and whether they settled.

    Attributes
    ----------
    t : numpy.ndarray
        End time of each interval between consecutive snapshots [s], shape ``(S − 1,)``.
    delta_w : numpy.ndarray
        Largest |ω^s_b(t_k) − ω^s_b(t_{k−1})| over both states s and the
        beacons b present at both snapshots, divided by t_k − t_{k−1} and by
        the largest |ω| at t_k [1/s]; NaN where no beacon is present at both
        snapshots or every weight at t_k is 0.
    delta_u : numpy.ndarray
        The same for ‖u^s_b(t_k) − u^s_b(t_{k−1})‖, relative to the longest u at t_k [1/s].
    smooth_w, smooth_u : numpy.ndarray
        Their trailing means over the intervals ending in (t_k − smooth, t_k]
        (:func:`trailing_mean`); NaN until the window is covered.
    time : float or None
        When both smoothed rates fell below their tolerances for good: the
        first t_k after which ``smooth_w < tol_w`` and ``smooth_u < tol_u`` in
        every interval (:func:`settle_time`), if that stretch lasts at least
        ``hold`` to the last snapshot; None otherwise.
    settled : bool
        Whether ``time`` is defined: False means the weights had not settled
        by the end of the series, or not for long enough to tell (censored).
    """

    t: np.ndarray
    delta_w: np.ndarray
    delta_u: np.ndarray
    smooth_w: np.ndarray
    smooth_u: np.ndarray
    time: float | None
    settled: bool


def trailing_mean(t: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    """Mean of ``x`` over the samples at times in (t_k − window, t_k], for each k.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, ascending, shape ``(K,)`` (the end times of the intervals).
    x : numpy.ndarray
        Values, shape ``(K,)``; a NaN makes every mean that includes it NaN.
    window : float
        Length of the window [s].

    Returns
    -------
    numpy.ndarray
        Shape ``(K,)``; NaN where the window reaches back before the first
        interval (its start, t_0 minus one interval, is after t_k − window).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    out = np.full(len(x), np.nan)
    if len(x) == 0:
        return out
    start = t[0] - (t[1] - t[0] if len(t) > 1 else 0.0)
    sums = np.concatenate(([0.0], np.cumsum(x)))
    first = np.searchsorted(t, t - window, side="right")
    for k in range(len(x)):
        if t[k] - window >= start - 1e-9:
            out[k] = (sums[k + 1] - sums[first[k]]) / (k + 1 - first[k])
    return out


def settle_time(t: np.ndarray, changes: np.ndarray, tol: float) -> float | None:
    """First time after which a series of changes stays below a tolerance.

    Parameters
    ----------
    t : numpy.ndarray
        Snapshot times t_0 < … < t_{S−1}, shape ``(S,)``.
    changes : numpy.ndarray
        Change over each interval (t_{k−1}, t_k], shape ``(S − 1,)``.
    tol : float
        Tolerance.

    Returns
    -------
    float or None
        t_j for the smallest j such that every change over an interval after
        t_j is below ``tol`` (t_0 if all are); None if the last one is not, or
        there is no interval.
    """
    changes = np.asarray(changes, dtype=float)
    if changes.size == 0 or not changes[-1] < tol:
        return None
    over = np.flatnonzero(~(changes < tol))
    return float(t[over[-1] + 1]) if over.size else float(t[0])


def _relative_rate(diff: np.ndarray, scale: float, dt: float) -> float:
    if diff.size == 0 or scale <= 0.0:
        # No beacon to compare, or nothing to compare against: a relative
        # change is undefined, and an empty or all-zero field has not settled.
        return math.nan
    return float(diff.max()) / dt / scale


def convergence(
    t: np.ndarray,
    present: np.ndarray,
    weights: np.ndarray,
    guides: np.ndarray,
    tol_w: float = TOL_W,
    tol_u: float = TOL_U,
    smooth: float = SMOOTH,
    hold: float = HOLD,
) -> Convergence:
    """Largest change of ω and of u between snapshots, and whether and when it settles.

    Parameters
    ----------
    t : numpy.ndarray
        Snapshot times, shape ``(S,)``.
    present : numpy.ndarray
        Whether each robot is a beacon at each snapshot, shape ``(S, N)``.
    weights : numpy.ndarray
        (ω^{F₁}, ω^{F₂}) per snapshot and robot, shape ``(S, N, 2)``.
    guides : numpy.ndarray
        (u^{F₁}, u^{F₂}) per snapshot and robot, shape ``(S, N, 2, 2)``.
    tol_w, tol_u : float
        Tolerances of the smoothed relative rates [1/s] (defaults :data:`TOL_W`, :data:`TOL_U`).
    smooth : float
        Window of their trailing means [s] (default :data:`SMOOTH`).
    hold : float
        How long they must have stayed below the tolerances by the last
        snapshot [s] (default :data:`HOLD`).

    Returns
    -------
    Convergence
        See its attributes for the definitions.
    """
    dw, du = [], []
    for k in range(1, len(t)):
        both = present[k] & present[k - 1]
        dt = float(t[k] - t[k - 1])
        now_w = np.abs(weights[k][present[k]])
        now_u = np.hypot(guides[k][present[k]][..., 0], guides[k][present[k]][..., 1])
        diff_w = np.abs(weights[k][both] - weights[k - 1][both])
        step_u = guides[k][both] - guides[k - 1][both]
        diff_u = np.hypot(step_u[..., 0], step_u[..., 1])
        dw.append(_relative_rate(diff_w, float(now_w.max()) if now_w.size else 0.0, dt))
        du.append(_relative_rate(diff_u, float(now_u.max()) if now_u.size else 0.0, dt))
    ends = np.asarray(t[1:], dtype=float)
    delta_w, delta_u = np.asarray(dw, dtype=float), np.asarray(du, dtype=float)
    smooth_w, smooth_u = trailing_mean(ends, delta_w, smooth), trailing_mean(ends, delta_u, smooth)
    # One series that is below 1 exactly where both are below their tolerances.
    both_ok = np.maximum(smooth_w / tol_w, smooth_u / tol_u)
    time = settle_time(t, both_ok, 1.0)
    settled = time is not None and float(t[-1]) - time >= hold - 1e-9
    return Convergence(
        ends, delta_w, delta_u, smooth_w, smooth_u, time if settled else None, settled
    )


def coverage(graph: nx.Graph, arena: Arena) -> float:
    """Share of the free space within range δ of a beacon.

    Parameters
    ----------
    graph : networkx.Graph
        A beacon graph (graph attribute ``range``).
    arena : Arena
        Its arena.

    Returns
    -------
    float
        Area of (free space ∩ union of the discs of radius δ around the
        beacons) / area of free space, in [0, 1]. The discs are polygons of
        64 sides (area within 0.2 % of a circle's).
    """
    if graph.number_of_nodes() == 0:
        return 0.0
    xy = np.array([(d["x"], d["y"]) for _, d in sorted(graph.nodes(data=True))], dtype=float)
    discs = shapely.buffer(shapely.points(xy), float(graph.graph["range"]), quad_segs=16)
    covered = shapely.intersection(shapely.union_all(discs), arena.free)
    return float(covered.area) / arena.free_area


def evolution(history: Sequence[nx.Graph], arena: Arena) -> pd.DataFrame:
    """How the beacon graph grows: one row per graph of a history.

    Parameters
    ----------
    history : sequence of networkx.Graph
        Beacon graphs, e.g. :func:`eventswarm.graph.build.graph_history`.
    arena : Arena
        Their arena.

    Returns
    -------
    pandas.DataFrame
        Columns ``t`` (graph attribute), ``beacons``, ``edges``,
        ``components`` (connected components) and ``coverage``
        (:func:`coverage`).
    """
    return pd.DataFrame(
        {
            "t": [float(g.graph["t"]) for g in history],
            "beacons": [g.number_of_nodes() for g in history],
            "edges": [passable(g).number_of_edges() for g in history],
            "components": [nx.number_connected_components(passable(g)) for g in history],
            "coverage": [coverage(g, arena) for g in history],
        }
    )
