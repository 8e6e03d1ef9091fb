"""The evolving beacon graph of a run, built with networkx from its run directory.

A run records every change of its beacon set (``beacons.parquet``: a robot
becoming a beacon and, with the extensions, moving, retiring or failing) with
its time and position, so the beacons and their positions are known exactly
at any time t. Their weights ω and guide vectors u come from the last
snapshot at or before t (``run.snapshot_every``).

:func:`beacon_graph` builds the graph at one time, :func:`graph_history` a
sequence of them, and :func:`summary` the analyses of
:mod:`eventswarm.graph.measures` as flat dotted keys (:data:`GRAPH_KEYS`),
the output of ``eventswarm graph --json``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from eventswarm.graph import measures
from eventswarm.model.states import BEACON
from eventswarm.rundir.files import RunInputError, RunResult, check_run, load_run
from eventswarm.space.arena import Arena

__all__ = [
    "GRAPH_KEYS",
    "beacon_graph",
    "beacons_at",
    "graph_history",
    "range_pairs",
    "snapshot_index",
    "summary",
]

#: Keys of :func:`summary`, in order: a stable contract (``docs/outputs.md``).
GRAPH_KEYS = (
    "t",
    "snapshot_t",
    "beacons",
    "edges",
    "components",
    "edges_blocked",
    "coverage",
    "gradient.spearman_f1",
    "gradient.spearman_f2",
    "gradient.falling_share_f1",
    "gradient.falling_share_f2",
    "path.reaches_target",
    "path.end",
    "path.length",
    "path.length_ratio",
    "path.reaches_nest",
    "path.return_end",
    "path.return_length",
    "path.return_length_ratio",
    "convergence.time",
    "convergence.settled",
    "convergence.delta_w",
    "convergence.delta_u",
)

#: Snapshot and record times within this of t count as "at t" [s]: times
#: are sums of periods and may differ from a user's decimal in the last bits.
_T_EPS = 1e-9


def _as_run(run: RunResult | str | Path) -> RunResult:
    if isinstance(run, RunResult):
        check_run(run)
        return run
    return load_run(run)


def beacons_at(record: pd.DataFrame, t: float) -> pd.DataFrame:
    """Replay the beacon record up to time ``t``: the beacon set and its positions.

    Parameters
    ----------
    record : pandas.DataFrame
        The beacon record (``RunResult.beacons``): columns ``t``, ``robot``,
        ``kind``, ``x``, ``y``, in the order of the changes.
    t : float
        Time [s]; changes at t itself count.

    Returns
    -------
    pandas.DataFrame
        One row per beacon at ``t``, indexed by robot id (sorted), with its
        position ``x``, ``y`` and the time ``created`` it became a beacon.

    Notes
    -----
    ``created`` adds a beacon, ``moved`` updates its position, ``retired``
    and ``killed`` remove it. O(m) for m changes up to t.
    """
    rows = record[record["t"] <= t + _T_EPS]
    live: dict[int, tuple[float, float, float]] = {}
    for time, robot, kind, x, y in zip(
        rows["t"].tolist(),
        rows["robot"].tolist(),
        rows["kind"].astype(str).tolist(),
        rows["x"].tolist(),
        rows["y"].tolist(),
        strict=True,
    ):
        if kind == "created":
            live[robot] = (x, y, time)
        elif kind == "moved":
            live[robot] = (x, y, live[robot][2])
        else:
            live.pop(robot, None)
    ids = sorted(live)
    return pd.DataFrame(
        {
            "x": [live[i][0] for i in ids],
            "y": [live[i][1] for i in ids],
            "created": [live[i][2] for i in ids],
        },
        index=pd.Index(ids, name="robot", dtype=np.int64),
    )


def range_pairs(xy: np.ndarray, radius: float) -> np.ndarray:
    """Pairs (i, j), i < j, of points within ``radius`` of each other, sorted.

    Parameters
    ----------
    xy : numpy.ndarray
        Points, shape ``(n, 2)``.
    radius : float
        Largest distance of a pair [m] (inclusive).

    Returns
    -------
    numpy.ndarray
        Shape ``(m, 2)``, integer indices into ``xy``. O(n log n + m) with a k-d tree.
    """
    if len(xy) < 2:
        return np.empty((0, 2), dtype=np.intp)
    pairs = cKDTree(xy).query_pairs(radius, output_type="ndarray")
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def snapshot_index(times: np.ndarray, t: float) -> int:
    """Index of the last snapshot at or before ``t`` (``times`` ascending, t ≥ times[0])."""
    return int(np.searchsorted(times, t + _T_EPS, side="right")) - 1


def _check_time(run: RunResult, t: float | None) -> float:
    times = run.snapshots["t"]
    end = float(run.scenario.run.duration)
    if t is None:
        return float(times[-1])
    if not (math.isfinite(t) and float(times[0]) - _T_EPS <= t <= end + _T_EPS):
        raise RunInputError(
            f"--at {t:g} is outside the run: choose a time in [{float(times[0]):g}, {end:g}] s"
        )
    return float(t)


def beacon_graph(
    run: RunResult | str | Path, t: float | None = None, reach: float = 1.0, blocked: bool = False
) -> nx.Graph:
    """Build the beacon graph of a run at time ``t``.

    Parameters
    ----------
    run : RunResult or path
        A run, or its run directory.
    t : float, optional
        Time [s], in [first snapshot, T]; default: the last snapshot (T).
    reach : float
        Edges join beacons at most ``reach``·δ apart (default 1: beacons that
        could hear each other) whose segment stays in free space.
    blocked : bool
        Also keep the pairs within range whose segment crosses an obstacle,
        as edges of kind ``"blocked"`` (for export and display; the measures
        of :mod:`eventswarm.graph.measures` leave them out).

    Returns
    -------
    networkx.Graph
        Nodes are robot ids of the beacons at ``t`` (from the beacon record),
        with attributes ``x``, ``y`` [m], ``w1``, ``w2`` (ω^{F₁}, ω^{F₂}),
        ``u1x``, ``u1y``, ``u2x``, ``u2y`` (u^{F₁}, u^{F₂}), ``created`` [s],
        ``in_nest``, ``in_target`` (lies in 𝒮 / 𝒯) and ``covers_nest``,
        ``covers_target`` (within δ of a point of 𝒮 / 𝒯, so heard from
        inside it). ω and u are those of the last snapshot at or before t
        (zero for a beacon created after it); positions are those at t, so
        with moving beacons and t between snapshots a beacon's ω and u are
        up to ``run.snapshot_every`` older than its position. Edges carry
        their ``length`` [m] and ``kind``: ``"clear"`` (the segment between
        the two beacons stays in free space: robots can travel it) or
        ``"blocked"`` (it crosses an obstacle; only with ``blocked=True``).
        The radio reaches through obstacles, but the graph describes where
        robots can go. Graph attributes (all scalars, so that GraphML can
        hold them): ``t``, ``snapshot_t``, ``range`` (δ), ``reach``,
        ``blocked_edges`` (pairs in range left out or marked as blocked), ``v0``, ``tau``,
        ``w_min``, ``nest_x``, ``nest_y``, ``nest_r``, ``target_x``,
        ``target_y``, ``target_r``.

    Raises
    ------
    RunInputError
        If ``t`` is outside the run, or the run lacks snapshots or its record.
    """
    run = _as_run(run)
    t = _check_time(run, t)
    snaps = run.snapshots
    k = snapshot_index(snaps["t"], t)
    assert run.beacons is not None
    live = beacons_at(run.beacons, t)
    sc = run.scenario
    delta = float(sc.radio.range)
    graph = nx.Graph(**_graph_attributes(sc, t, float(snaps["t"][k]), reach))
    ids = live.index.to_numpy()
    xy = live[["x", "y"]].to_numpy(dtype=float).reshape(-1, 2)
    _add_beacons(graph, sc, live, xy, snaps["weights"][k][ids], snaps["guides"][k][ids])
    pairs = range_pairs(xy, reach * delta)
    lengths = np.hypot(*(xy[pairs[:, 0]] - xy[pairs[:, 1]]).T) if len(pairs) else np.empty(0)
    clear = Arena.from_scenario(sc).segments_free(xy[pairs[:, 0]], xy[pairs[:, 1]])
    graph.graph["blocked_edges"] = int(np.count_nonzero(~clear))
    graph.add_edges_from(
        (int(ids[a]), int(ids[b]), {"length": float(d), "kind": "clear" if ok else "blocked"})
        for (a, b), d, ok in zip(pairs.tolist(), lengths.tolist(), clear.tolist(), strict=True)
        if ok or blocked
    )
    return graph


def _graph_attributes(sc: Any, t: float, snapshot_t: float, reach: float) -> dict[str, float]:
    """Return the graph attributes of :func:`beacon_graph` but ``blocked_edges`` (scalars)."""
    return {
        "t": t,
        "snapshot_t": snapshot_t,
        "range": float(sc.radio.range),
        "reach": float(reach),
        "v0": float(sc.motion.v0),
        "tau": float(sc.clock.tau),
        "w_min": float(sc.algorithm.w_min),
        "nest_x": float(sc.nest.center[0]),
        "nest_y": float(sc.nest.center[1]),
        "nest_r": float(sc.nest.radius),
        "target_x": float(sc.target.center[0]),
        "target_y": float(sc.target.center[1]),
        "target_r": float(sc.target.radius),
    }


def _add_beacons(
    graph: nx.Graph, sc: Any, live: Any, xy: np.ndarray, w: np.ndarray, u: np.ndarray
) -> None:
    """Add the beacons ``live`` (at ``xy``, with ω ``w`` and u ``u``) as the nodes of ``graph``."""
    delta = float(sc.radio.range)
    ids = live.index.to_numpy()
    d_nest = np.hypot(*(xy - np.asarray(sc.nest.center)).T) if len(ids) else np.empty(0)
    d_target = np.hypot(*(xy - np.asarray(sc.target.center)).T) if len(ids) else np.empty(0)
    for j, i in enumerate(ids.tolist()):
        graph.add_node(
            i,
            x=float(xy[j, 0]),
            y=float(xy[j, 1]),
            w1=float(w[j, 0]),
            w2=float(w[j, 1]),
            u1x=float(u[j, 0, 0]),
            u1y=float(u[j, 0, 1]),
            u2x=float(u[j, 1, 0]),
            u2y=float(u[j, 1, 1]),
            created=float(live["created"].iloc[j]),
            in_nest=bool(d_nest[j] <= sc.nest.radius),
            in_target=bool(d_target[j] <= sc.target.radius),
            covers_nest=bool(d_nest[j] <= sc.nest.radius + delta),
            covers_target=bool(d_target[j] <= sc.target.radius + delta),
        )


def graph_history(
    run: RunResult | str | Path, times: Sequence[float] | None = None, reach: float = 1.0
) -> list[nx.Graph]:
    """Build the beacon graph at several times (default: every snapshot time).

    Parameters
    ----------
    run : RunResult or path
        A run, or its run directory.
    times : sequence of float, optional
        Times [s]; default the snapshot times.
    reach : float
        As in :func:`beacon_graph`.

    Returns
    -------
    list of networkx.Graph
        One graph per time, each with its time in ``graph.graph["t"]``.
    """
    run = _as_run(run)
    ts = run.snapshots["t"].tolist() if times is None else list(times)
    return [beacon_graph(run, t, reach) for t in ts]


def _none_if_nan(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def summary(
    run: RunResult | str | Path,
    t: float | None = None,
    reach: float = 1.0,
    tol_w: float = measures.TOL_W,
    tol_u: float = measures.TOL_U,
) -> dict[str, Any]:
    """Analyse the beacon graph of a run at ``t``, as flat dotted keys.

    Parameters
    ----------
    run : RunResult or path
        A run, or its run directory.
    t : float, optional
        Time [s]; default the end of the run.
    reach : float
        As in :func:`beacon_graph`.
    tol_w, tol_u : float
        Tolerances of :func:`eventswarm.graph.measures.convergence`.

    Returns
    -------
    dict
        The keys of :data:`GRAPH_KEYS` (``docs/outputs.md``); ``None`` where a
        value is undefined.
    """
    run = _as_run(run)
    graph = beacon_graph(run, t, reach)
    arena = Arena.from_scenario(run.scenario)
    grad = measures.gradient(graph)
    forth = measures.encoded_path(graph, arena, "nest")
    back = measures.encoded_path(graph, arena, "target")
    snaps = run.snapshots
    upto = snapshot_index(snaps["t"], graph.graph["t"]) + 1
    conv = measures.convergence(
        snaps["t"][:upto],
        snaps["state"][:upto] == BEACON,
        snaps["weights"][:upto],
        snaps["guides"][:upto],
        tol_w,
        tol_u,
    )
    out: dict[str, Any] = {
        "t": graph.graph["t"],
        "snapshot_t": graph.graph["snapshot_t"],
        "beacons": graph.number_of_nodes(),
        "edges": graph.number_of_edges(),
        "components": nx.number_connected_components(graph),
        "edges_blocked": graph.graph["blocked_edges"],
        "coverage": measures.coverage(graph, arena),
        "gradient.spearman_f1": _none_if_nan(grad["spearman_f1"]),
        "gradient.spearman_f2": _none_if_nan(grad["spearman_f2"]),
        "gradient.falling_share_f1": _none_if_nan(grad["falling_share_f1"]),
        "gradient.falling_share_f2": _none_if_nan(grad["falling_share_f2"]),
        "path.reaches_target": forth.reached,
        "path.end": forth.end,
        "path.length": _none_if_nan(forth.length),
        "path.length_ratio": _none_if_nan(forth.length_ratio),
        "path.reaches_nest": back.reached,
        "path.return_end": back.end,
        "path.return_length": _none_if_nan(back.length),
        "path.return_length_ratio": _none_if_nan(back.length_ratio),
        "convergence.time": conv.time,
        "convergence.settled": conv.settled,
        "convergence.delta_w": _none_if_nan(float(conv.delta_w[-1]) if len(conv.delta_w) else None),
        "convergence.delta_u": _none_if_nan(float(conv.delta_u[-1]) if len(conv.delta_u) else None),
    }
    assert tuple(out) == GRAPH_KEYS
    return out
