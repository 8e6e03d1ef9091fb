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

from eventswarm.graph import measures as ga
from eventswarm.model.states import BEACON
from eventswarm.run import RunResult, read_run
from eventswarm.space.arena import Arena

__all__ = [
    "BEACON_COLUMNS",
    "GRAPH_KEYS",
    "RunInputError",
    "beacon_graph",
    "beacons_at",
    "check_contents",
    "check_run",
    "check_run_dir",
    "graph_history",
    "load_run",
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


class RunInputError(ValueError):
    """A run directory, or a time asked of it, that the beacon graph cannot use."""


def check_run_dir(path: str | Path) -> Path:
    """Check that ``path`` is a run directory whose files are those its manifest lists.

    What every viewer (``graph``, ``animate``, ``view``, ``plot RUN``) checks
    first, before it reads a file: the manifest's word on the directory
    (:func:`eventswarm.rundir.problem`), so a garbled or foreign file is named
    in one line instead of failing deep in its reader. A directory without
    eventswarm's manifest (a foreign one, or one written by a version before
    manifests named their run) is not read: its ``config.toml`` runs it again.

    Raises
    ------
    RunInputError
        If ``path`` is not a run directory, or differs from its manifest.
    """
    from eventswarm.rundir import MANIFEST, problem, read_identity

    path = Path(path)
    if not path.is_dir():
        raise RunInputError(f"{path} is not a run directory (no such directory)")
    if not (path / "config.toml").is_file() or not (path / "metrics.json").is_file():
        raise RunInputError(f"{path} is not a run directory (no config.toml and metrics.json)")
    if (why := problem(path)) is not None:
        if not (path / MANIFEST).exists() or read_identity(path) is None:
            raise RunInputError(
                f"{path} is not a run directory written by eventswarm ({why}); "
                f"`eventswarm run {path / 'config.toml'}` runs it again"
            )
        raise RunInputError(f"{path} is damaged: {why}")
    return path


def load_run(path: str | Path) -> RunResult:
    """Read a run directory for the beacon graph, checking what it needs.

    Parameters
    ----------
    path : str or Path
        A run directory written by ``eventswarm run``.

    Returns
    -------
    RunResult

    Raises
    ------
    RunInputError
        If ``path`` is not a run directory, has no snapshots or no beacon record,
        or is damaged (a file that differs from its manifest, cannot be read,
        or holds what a run does not write).
    """
    path = check_run_dir(path)
    if not (path / "snapshots.npz").is_file():
        raise RunInputError(
            f"{path} has no snapshots.npz (the swarm over time): sweeps leave it out unless run "
            "with `eventswarm sweep --snapshots`; for smooth playback in `view` and `animate`, "
            "run with `--set run.snapshot_every=1`"
        )
    if not (path / "beacons.parquet").is_file():
        raise RunInputError(
            f"{path} has no beacon record (beacons.parquet): rerun it with this version"
        )
    try:
        run = read_run(path)
    except Exception as exc:  # a truncated file raises whatever its reader raises
        raise RunInputError(f"{path}: cannot read it: {type(exc).__name__}: {exc}") from None
    check_contents(run, str(path))
    return run


#: Columns of the beacon record (``beacons.parquet``) that the graph replays.
BEACON_COLUMNS = ("t", "robot", "kind", "x", "y")
#: Arrays of ``snapshots.npz`` and their shapes after the time axis (n robots).
_SNAPSHOT_SHAPES = {"pos": (2,), "state": (), "weights": (2,), "guides": (2, 2)}


def check_run(run: RunResult, name: str = "the run") -> None:
    """Raise :class:`RunInputError` if ``run`` has no snapshots or no beacon record."""
    snaps = run.snapshots
    if snaps.get("t") is None or len(snaps["t"]) == 0 or "state" not in snaps:
        raise RunInputError(f"{name} has no snapshots")
    if run.beacons is None:
        raise RunInputError(
            f"{name} has no beacon record (beacons.parquet): rerun it with this version"
        )


def check_contents(run: RunResult, name: str = "the run") -> None:
    """Raise :class:`RunInputError` if a run read from disk holds what no run writes.

    What a garbled or foreign file can hold and a manifest cannot vouch for
    (a directory without one): every array of a snapshot present, with one
    row per snapshot and one entry per robot; times finite and ascending;
    positions, weights and guide vectors finite (a run never records NaN
    there); a time series with its column ``t``; a beacon record with the
    columns :data:`BEACON_COLUMNS`. Called by :func:`load_run`, once per read:
    a run simulated in this process is not checked again.
    """
    check_run(run, name)
    snaps = run.snapshots
    t = np.asarray(snaps["t"])
    if t.ndim != 1 or not np.issubdtype(t.dtype, np.number):
        raise RunInputError(
            f"{name}: snapshots.npz is not a run's snapshots (its times are not a list)"
        )
    n = np.shape(snaps["state"])[1:2]
    for key, tail in _SNAPSHOT_SHAPES.items():
        arr = snaps.get(key)
        if (
            arr is None
            or np.shape(arr) != (len(t), *n, *tail)
            or not np.issubdtype(np.asarray(arr).dtype, np.number)
        ):
            raise RunInputError(f"{name}: snapshots.npz is not a run's snapshots ({key!r})")
        if key != "state" and not np.isfinite(arr).all():
            raise RunInputError(f"{name}: snapshots.npz is damaged: {key} is not finite")
    if not np.isfinite(t).all() or np.any(np.diff(t) < 0):
        raise RunInputError(
            f"{name}: snapshots.npz is damaged: its times are not finite and ascending"
        )
    if run.timeseries is None or "t" not in run.timeseries.columns:
        raise RunInputError(f"{name}: timeseries.parquet is not a run's time series (no column t)")
    assert run.beacons is not None  # check_run
    lacking = [c for c in BEACON_COLUMNS if c not in run.beacons.columns]
    if lacking:
        raise RunInputError(
            f"{name}: beacons.parquet is not a beacon record (no column {', '.join(lacking)})"
        )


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
    graph = nx.Graph(
        t=t,
        snapshot_t=float(snaps["t"][k]),
        range=delta,
        reach=float(reach),
        v0=float(sc.motion.v0),
        tau=float(sc.clock.tau),
        w_min=float(sc.algorithm.w_min),
        nest_x=float(sc.nest.center[0]),
        nest_y=float(sc.nest.center[1]),
        nest_r=float(sc.nest.radius),
        target_x=float(sc.target.center[0]),
        target_y=float(sc.target.center[1]),
        target_r=float(sc.target.radius),
    )
    ids = live.index.to_numpy()
    xy = live[["x", "y"]].to_numpy(dtype=float).reshape(-1, 2)
    w = snaps["weights"][k][ids]
    u = snaps["guides"][k][ids]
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
    tol_w: float = ga.TOL_W,
    tol_u: float = ga.TOL_U,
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
    grad = ga.gradient(graph)
    forth = ga.encoded_path(graph, arena, "nest")
    back = ga.encoded_path(graph, arena, "target")
    snaps = run.snapshots
    upto = snapshot_index(snaps["t"], graph.graph["t"]) + 1
    conv = ga.convergence(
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
        "coverage": ga.coverage(graph, arena),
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
