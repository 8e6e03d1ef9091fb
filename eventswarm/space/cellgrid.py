"""Range queries on a uniform cell grid, compiled.

Bodies are sorted into square cells at least as wide as the query radius
(a counting sort, O(n + cells)); the bodies within r of a point are then among
those of the 3 × 3 cells around it, so a query costs O(neighbours) at any
swarm size. The grid spans the bounding box of the bodies it holds, with at
most 1024 cells a side.

For small swarms a plain compiled scan of every body is cheaper than building
a grid: :func:`scan_query` is that scan. :func:`query` is the one range query
(on the grid, or by the scan when the grid is empty), :func:`neighbours` its
face for Python.

Results are sorted by id, so that what a query returns does not depend on the
layout of the grid.
"""

from __future__ import annotations

import math

import numpy as np

from eventswarm.core.jit import kernel
from eventswarm.core.numeric import hypot

__all__ = [
    "NO_GRID",
    "build_grid",
    "close_pairs",
    "grid_query",
    "neighbours",
    "pairs_into",
    "query",
    "scan_query",
]

#: Cells along the longer side of the grid at most.
MAX_SIDE = 1024


def _warm_positions() -> tuple[np.ndarray, np.ndarray]:
    pos = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 1.0]])
    return pos, np.arange(3, dtype=np.int64)


@kernel(warm=lambda: (*_warm_positions(), 0.2))
def build_grid(
    pos: np.ndarray, ids: np.ndarray, r: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sort the bodies ``ids`` into cells of side ≥ ``r``.

    Returns
    -------
    start : ndarray of int64, shape (cells + 1,)
        Bodies of cell c are ``order[start[c] : start[c + 1]]``.
    order : ndarray of int64
        The ids, by cell and, within a cell, in increasing order of ``ids``.
    frame : ndarray of float, shape (5,)
        ``(x0, y0, cell side, cells along x, cells along y)``.
    """
    m = ids.size
    x0 = y0 = math.inf
    x1 = y1 = -math.inf
    for k in range(m):
        x, y = pos[ids[k], 0], pos[ids[k], 1]
        x0, y0, x1, y1 = min(x0, x), min(y0, y), max(x1, x), max(y1, y)
    if m == 0:
        x0 = y0 = x1 = y1 = 0.0
    extent = max(x1 - x0, y1 - y0)
    cell = max(r, extent / MAX_SIDE, 1e-12)
    ncx = min(MAX_SIDE, int((x1 - x0) / cell) + 1)
    ncy = min(MAX_SIDE, int((y1 - y0) / cell) + 1)
    cellof = np.empty(m, dtype=np.int64)
    start = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for k in range(m):
        cx = min(ncx - 1, int((pos[ids[k], 0] - x0) / cell))
        cy = min(ncy - 1, int((pos[ids[k], 1] - y0) / cell))
        c = cy * ncx + cx
        cellof[k] = c
        start[c + 1] += 1
    for c in range(ncx * ncy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(m, dtype=np.int64)
    for k in range(m):
        c = cellof[k]
        order[fill[c]] = ids[k]
        fill[c] += 1
    frame = np.array([x0, y0, cell, float(ncx), float(ncy)])
    return start, order, frame


@kernel(inline=True)
def _distance_within(pos: np.ndarray, j: int, px: float, py: float, r: float) -> float:
    """Distance from body ``j`` to (px, py) if it is at most ``r``, else −1."""
    dx, dy = pos[j, 0] - px, pos[j, 1] - py
    # The box test first: hypot is the costly part of a query.
    if abs(dx) > r or abs(dy) > r:
        return -1.0
    d = hypot(dx, dy)
    return d if d <= r else -1.0


@kernel(inline=True)
def grid_query(
    pos: np.ndarray,
    i: int,
    r: float,
    start: np.ndarray,
    order: np.ndarray,
    frame: np.ndarray,
    found: np.ndarray,
    dist: np.ndarray,
) -> int:
    """Write into ``found`` and ``dist`` the bodies of the grid other than ``i`` within ``r`` (inclusive) of body ``i``, by id; return how many.

    ``found`` and ``dist`` need room for twice the bodies of the grid (the
    second half is scratch for the sort).
    """
    x0, y0, cell = frame[0], frame[1], frame[2]
    ncx, ncy = int(frame[3]), int(frame[4])
    px, py = pos[i, 0], pos[i, 1]
    cx = int(math.floor((px - x0) / cell))
    cy = int(math.floor((py - y0) / cell))
    reach = max(1, int(math.ceil(r / cell)))
    gx0, gx1 = max(0, cx - reach), min(ncx - 1, cx + reach)
    m = 0
    if gx0 <= gx1:
        for gy in range(max(0, cy - reach), min(ncy - 1, cy + reach) + 1):
            # The cells of a row are consecutive in `order`: one run per row.
            for k in range(start[gy * ncx + gx0], start[gy * ncx + gx1 + 1]):
                j = order[k]
                d = _distance_within(pos, j, px, py, r)
                if j != i and d >= 0.0:
                    found[m] = j
                    dist[m] = d
                    m += 1
    _sort_by_id(found, dist, m)
    return m


@kernel(inline=True)
def _sort_by_id(found: np.ndarray, dist: np.ndarray, m: int) -> None:
    """Sort ``found[:m]`` (distinct ids) and ``dist[:m]`` with it, using ``found[m:2m]`` and ``dist[m:2m]`` as scratch."""
    if m > 256:
        # Crowds: a Shell sort, its gaps growing by 9/4 (1, 3, 7, 16, 37, ...).
        for a in range(m):
            found[m + a] = found[a]
            dist[m + a] = dist[a]
        gap = 1
        while gap * 9 // 4 + 1 < m:
            gap = gap * 9 // 4 + 1
        while True:
            for a in range(m + gap, 2 * m):
                j, d = found[a], dist[a]
                b = a
                while b - gap >= m and found[b - gap] > j:
                    found[b], dist[b] = found[b - gap], dist[b - gap]
                    b -= gap
                found[b], dist[b] = j, d
            if gap == 1:
                break
            gap = max(1, gap * 4 // 9)
    else:
        # A body's rank is the number of smaller ids: branch-free counting,
        # which the compiler vectorises, beats comparison sorts for the few
        # dozen bodies a query finds.
        for a in range(m):
            j = found[a]
            rank = 0
            for b in range(m):
                rank += found[b] < j
            found[m + rank] = j
            dist[m + rank] = dist[a]
    # Element loops, not slice assignments: the shape check of an array assigned
    # to a slice compiles numba's formatting of its error message, a tenth of
    # the first compile.
    for a in range(m):
        found[a] = found[m + a]
        dist[a] = dist[m + a]


@kernel(inline=True)
def scan_query(
    pos: np.ndarray, active: np.ndarray, i: int, r: float, found: np.ndarray, dist: np.ndarray
) -> int:
    """Write into ``found`` and ``dist`` the active bodies other than ``i`` within ``r`` (inclusive) of body ``i``, by a scan of all; return how many."""
    n = pos.shape[0]
    px, py = pos[i, 0], pos[i, 1]
    m = 0
    for j in range(n):
        if j == i or not active[j]:
            continue
        d = _distance_within(pos, j, px, py, r)
        if d >= 0.0:
            found[m] = j
            dist[m] = d
            m += 1
    return m


@kernel(inline=True)
def query(
    pos: np.ndarray,
    active: np.ndarray,
    i: int,
    r: float,
    start: np.ndarray,
    order: np.ndarray,
    frame: np.ndarray,
    found: np.ndarray,
    dist: np.ndarray,
) -> int:
    """Write into ``found`` and ``dist`` the active bodies other than ``i`` within ``r`` (inclusive) of body ``i``, by id; return how many.

    The one range query: on the grid (``start``, ``order``, ``frame``, from
    :func:`build_grid` over the active bodies), or by a scan of every body
    when the grid is empty (``start.size == 0``). ``found`` and ``dist``
    need room for twice the bodies.
    """
    if start.size == 0:
        return scan_query(pos, active, i, r, found, dist)
    return grid_query(pos, i, r, start, order, frame, found, dist)


#: The grid of no cells: :func:`query` and :func:`neighbours` then scan every body.
NO_GRID = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(5))


# From Python (the motion's queries, tests, analysis): a run queries through
# eventswarm.radio.rules.neighbours, so this is not warmed up, and compiles (once)
# when first called.
@kernel()
def neighbours(
    pos: np.ndarray,
    active: np.ndarray,
    i: int,
    r: float,
    start: np.ndarray,
    order: np.ndarray,
    frame: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the active bodies other than ``i`` within ``r`` (inclusive) of body ``i``: ids (sorted) and distances (see :func:`query`)."""
    n = pos.shape[0]
    found = np.empty(2 * n, dtype=np.int64)
    dist = np.empty(2 * n)
    m = query(pos, active, i, r, start, order, frame, found, dist)
    return found[:m].copy(), dist[:m].copy()


@kernel()
def pairs_into(
    pos: np.ndarray,
    ids: np.ndarray,
    reach: float,
    start: np.ndarray,
    order: np.ndarray,
    frame: np.ndarray,
    pa: np.ndarray,
    pb: np.ndarray,
    pd: np.ndarray,
) -> int:
    """Write every pair (a, b), a < b, of the bodies ``ids`` at distance ≤ ``reach`` into ``pa``, ``pb``, ``pd``.

    The grid (``start``, ``order``, ``frame``, from :func:`build_grid` of the
    same ``ids``) may have cells narrower than ``reach``. Pairs come by ``a``
    in the order of ``ids``, then by cell, then in the order of the grid, so
    the pairs of a grid within a smaller reach keep their order among those
    of a larger one. Returns how many pairs there are; those beyond the size
    of the arrays are counted, not written.
    """
    x0, y0, cell = frame[0], frame[1], frame[2]
    ncx, ncy = int(frame[3]), int(frame[4])
    s = max(1, int(math.ceil(reach / cell)))
    cap = pa.size
    m = 0
    for a in ids:
        cx = min(ncx - 1, int((pos[a, 0] - x0) / cell))
        cy = min(ncy - 1, int((pos[a, 1] - y0) / cell))
        gx0, gx1 = max(0, cx - s), min(ncx - 1, cx + s)
        for gy in range(max(0, cy - s), min(ncy - 1, cy + s) + 1):
            # The cells of a row are consecutive in `order`: one run of
            # bodies per row, in the order of a cell-by-cell visit.
            for k in range(start[gy * ncx + gx0], start[gy * ncx + gx1 + 1]):
                b = order[k]
                if b <= a:
                    continue
                dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
                if abs(dx) > reach or abs(dy) > reach:
                    continue
                d = hypot(dx, dy)
                if d <= reach:
                    if m < cap:
                        pa[m], pb[m], pd[m] = a, b, d
                    m += 1
    return m


@kernel()
def close_pairs(
    pos: np.ndarray, ids: np.ndarray, cell: float, reach: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (a, b), a < b, of the bodies ``ids`` at distance ≤ ``reach``: a, b and the distance.

    Found on a grid of cells of side ``cell`` (see :func:`pairs_into`).
    """
    start, order, frame = build_grid(pos, ids, cell)
    cap = 8 * ids.size + 16
    while True:
        pa = np.empty(cap, dtype=np.int64)
        pb = np.empty(cap, dtype=np.int64)
        pd = np.empty(cap)
        m = pairs_into(pos, ids, reach, start, order, frame, pa, pb, pd)
        if m <= cap:
            return pa[:m], pb[:m], pd[:m]
        # Dense crowds: room for every pair, and count again.
        cap = m
