"""The motion step as one compiled kernel over the swarm's arrays.

:func:`motion_step` does what :class:`~eventswarm.space.motion.Motion` documents, in
this order, for every moving body:

1. **avoidance**: sum the unit normals of the contacts closer than the sensing
   gap: the nearest wall or obstacle point when the body is within
   ``radius + sense`` of it, and (disc bodies) every other body within
   ``diameter + sense``; if the body moves towards the summed normal, reflect
   its heading about the tangent;
2. **move** by ``speed · dt`` along the heading, unless the new position would
   leave free space (clearance ``radius``) or, for point bodies, the straight
   move would touch an obstacle;
3. **disc contacts**: undo, round after round, the moves of bodies that now
   overlap another body, until no two discs are closer than a diameter.

Disc contacts are found on a cell grid (:mod:`eventswarm.space.cellgrid`) built once
for the step: one search, before the move, finds the pairs within
``diameter + sense`` for step 1 and every pair that could overlap after the
move (closer than a diameter plus twice the longest step) for step 3. The
kernel allocates only small arrays of the swarm's size.
"""

from __future__ import annotations

import math

import numpy as np

from eventswarm.core.jit import kernel
from eventswarm.core.numeric import SLACK, hypot
from eventswarm.space.cellgrid import close_pairs
from eventswarm.space.geometry import contains, may_be_near, nearest_boundary, segments_touch

__all__ = ["motion_step"]


@kernel()
def _undo_overlaps(
    pos: np.ndarray,
    pa: np.ndarray,
    pb: np.ndarray,
    m: int,
    moved: np.ndarray,
    old: np.ndarray,
    limit: float,
) -> None:
    """Send moved discs that overlap another back to ``old``, until no pair is closer than ``limit``.

    ``pa[:m]``, ``pb[:m]`` must hold every pair that can come closer than
    ``limit``. A round finds the overlapping pairs first and then undoes
    their moves. Every undone body goes back to where it was before the
    step, where it overlapped nobody's old position; each round undoes at
    least one move, so this ends.
    """
    over = np.empty(m, dtype=np.int64)
    while True:
        c = 0
        for k in range(m):
            a, b = pa[k], pb[k]
            if (moved[a] or moved[b]) and hypot(
                pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
            ) < limit:
                over[c] = k
                c += 1
        if c == 0:
            return
        for k in over[:c]:
            for a in (pa[k], pb[k]):
                if moved[a]:
                    pos[a, 0], pos[a, 1] = old[a, 0], old[a, 1]
                    moved[a] = False


def _warm_step() -> tuple[object, ...]:
    pos = np.array([[0.5, 0.5], [0.53, 0.5], [0.1, 0.9], [0.95, 0.05]])
    edges = np.array([[0.7, 0.7], [0.8, 0.7], [0.8, 0.8], [0.7, 0.8]])
    edges = np.column_stack((edges, np.roll(edges, -1, axis=0)))
    starts = np.array([0, 4], dtype=np.int64)
    boxes = np.array([[0.7, 0.7, 0.8, 0.8]])
    return (
        pos,
        np.zeros(4),
        np.full(4, 0.25),
        np.ones(4, dtype=np.bool_),
        0.05,
        0.02,
        0.02,
        0.04,
        True,
        1.0,
        1.0,
        edges,
        starts,
        boxes,
    )


@kernel(warm=_warm_step)
def motion_step(
    pos: np.ndarray,
    heading: np.ndarray,
    speed: np.ndarray,
    active: np.ndarray,
    dt: float,
    radius: float,
    sense: float,
    diameter: float,
    disc: bool,
    width: float,
    height: float,
    edges: np.ndarray,
    starts: np.ndarray,
    boxes: np.ndarray,
) -> float:
    """Advance every moving body by one step of ``dt`` (in place); return the largest step length.

    Parameters
    ----------
    pos, heading, speed, active : ndarray
        Positions (n, 2), headings α, speeds and presence of the bodies;
        ``pos`` and ``heading`` are updated.
    dt : float
        The step [s].
    radius, sense, diameter : float
        Body radius (0 for points), sensing gap and disc diameter [m].
    disc : bool
        Disc bodies (avoid each other and never overlap) or points.
    width, height, edges, starts, boxes
        The arena (see :mod:`eventswarm.space.geometry`).
    """
    n = pos.shape[0]
    movers = np.flatnonzero(active & (speed > 0.0))
    if movers.size == 0:
        return 0.0
    nx = np.zeros(n)
    ny = np.zeros(n)
    wall_reach = radius + sense
    longest = 0.0
    for i in movers:
        longest = max(longest, speed[i] * dt)
        if not may_be_near(pos[i, 0], pos[i, 1], wall_reach, width, height, boxes):
            # Most bodies are in the open: no edge to measure.
            continue
        qx, qy, d = nearest_boundary(pos[i, 0], pos[i, 1], width, height, edges)
        if d < wall_reach and d > 0.0:
            nx[i] += (pos[i, 0] - qx) / d
            ny[i] += (pos[i, 1] - qy) / d
    ids = np.flatnonzero(active)
    # A hair under the diameter: bodies exactly touching do not overlap, and
    # this keeps rounding from undoing a touching move forever.
    limit = diameter * (1.0 - SLACK)
    pa = pb = np.empty(0, dtype=np.int64)
    m = 0
    if disc:
        # One pair search serves the contacts and the overlaps after the
        # move: two bodies closer than `limit` after it were closer than
        # `limit` plus two steps before (1 nm covers rounding).
        reach = diameter + sense
        pa, pb, pd = close_pairs(pos, ids, reach, max(reach, limit + 2.0 * longest + SLACK))
        m = pa.size
        for k in range(m):
            a, b, d = pa[k], pb[k], pd[k]
            if d > 0.0 and d <= reach:
                ux, uy = (pos[a, 0] - pos[b, 0]) / d, (pos[a, 1] - pos[b, 1]) / d
                nx[a] += ux
                ny[a] += uy
                nx[b] -= ux
                ny[b] -= uy

    old = np.empty((n, 2))
    moved = np.zeros(n, dtype=np.bool_)
    for i in movers:
        length = hypot(nx[i], ny[i])
        if length > 0.0:
            ux, uy = nx[i] / length, ny[i] / length
            ex, ey = math.cos(heading[i]), math.sin(heading[i])
            dot = ex * ux + ey * uy
            if dot < 0.0:
                heading[i] = math.atan2(ey - 2.0 * dot * uy, ex - 2.0 * dot * ux)
        step = speed[i] * dt
        x, y = pos[i, 0], pos[i, 1]
        bx = x + step * math.cos(heading[i])
        by = y + step * math.sin(heading[i])
        ok = contains(bx, by, radius, width, height, edges, starts, boxes)
        if ok and not disc:
            # A point can step over an obstacle thinner than its step; a disc
            # cannot (its step is shorter than its diameter).
            x0, x1, y0, y1 = min(x, bx), max(x, bx), min(y, by), max(y, by)
            for k in range(edges.shape[0]):
                # Segments that touch have overlapping boxes: most edges are
                # rejected by four comparisons.
                if (
                    max(edges[k, 0], edges[k, 2]) < x0
                    or min(edges[k, 0], edges[k, 2]) > x1
                    or max(edges[k, 1], edges[k, 3]) < y0
                    or min(edges[k, 1], edges[k, 3]) > y1
                ):
                    continue
                if segments_touch(x, y, bx, by, edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]):
                    ok = False
                    break
        old[i, 0], old[i, 1] = x, y
        if ok:
            pos[i, 0], pos[i, 1] = bx, by
            moved[i] = True
    if disc:
        _undo_overlaps(pos, pa, pb, m, moved, old, limit)
    return longest
