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
from eventswarm.core.state import PF, PI, RunState, warm_state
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


@kernel()
def _wall_normals(s: RunState, movers: np.ndarray, nx: np.ndarray, ny: np.ndarray) -> None:
    """Add to (nx, ny) the unit normal of the nearest wall or obstacle point of each mover within ``radius + sense``."""
    # The state's arrays read once: a field read in the loop would count a
    # reference up and down for every body.
    pos, edges, boxes = s.pos, s.edges, s.edge_boxes
    width, height = s.pf[PF.WIDTH], s.pf[PF.HEIGHT]
    wall_reach = s.pf[PF.BODY_RADIUS] + s.pf[PF.SENSE]
    for i in movers:
        if not may_be_near(pos[i, 0], pos[i, 1], wall_reach, width, height, boxes):
            # Most bodies are in the open: no edge to measure.
            continue
        qx, qy, d = nearest_boundary(pos[i, 0], pos[i, 1], width, height, edges)
        if d < wall_reach and d > 0.0:
            nx[i] += (pos[i, 0] - qx) / d
            ny[i] += (pos[i, 1] - qy) / d


@kernel()
def _disc_normals(
    s: RunState, limit: float, longest: float, nx: np.ndarray, ny: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Add to (nx, ny) the unit normals of the disc contacts; return every pair that could overlap after the move.

    One pair search serves the contacts and the overlaps after the move: two
    bodies closer than ``limit`` after it were closer than ``limit`` plus two
    steps before (1 nm covers rounding).
    """
    pos = s.pos
    reach = s.pf[PF.DIAMETER] + s.pf[PF.SENSE]
    ids = np.flatnonzero(s.active)
    pa, pb, pd = close_pairs(pos, ids, reach, max(reach, limit + 2.0 * longest + SLACK))
    for k in range(pa.size):
        a, b, d = pa[k], pb[k], pd[k]
        if d > 0.0 and d <= reach:
            ux, uy = (pos[a, 0] - pos[b, 0]) / d, (pos[a, 1] - pos[b, 1]) / d
            nx[a] += ux
            ny[a] += uy
            nx[b] -= ux
            ny[b] -= uy
    return pa, pb


@kernel()
def _crosses_obstacle(edges: np.ndarray, x: float, y: float, bx: float, by: float) -> bool:
    """Whether the straight move from (x, y) to (bx, by) touches an obstacle edge."""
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
            return True
    return False


@kernel()
def _move(
    s: RunState,
    movers: np.ndarray,
    dt: float,
    nx: np.ndarray,
    ny: np.ndarray,
    old: np.ndarray,
    moved: np.ndarray,
) -> None:
    """Turn each mover away from its contacts (a reflection about their tangent), then move it if it may."""
    pos, heading, speed = s.pos, s.heading, s.speed
    edges, starts, boxes = s.edges, s.edge_starts, s.edge_boxes
    radius, width, height = s.pf[PF.BODY_RADIUS], s.pf[PF.WIDTH], s.pf[PF.HEIGHT]
    disc = s.pi[PI.DISC] != 0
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
            ok = not _crosses_obstacle(edges, x, y, bx, by)
        old[i, 0], old[i, 1] = x, y
        if ok:
            pos[i, 0], pos[i, 1] = bx, by
            moved[i] = True


@kernel(warm=lambda: (warm_state(), 0.05))
def motion_step(s: RunState, dt: float) -> float:
    """Advance every moving body of the state by one step of ``dt`` (in place); return the largest step length.

    Reads the bodies (``pos``, ``heading``, ``speed``, ``active``), the arena
    (``pf[PF.WIDTH]``, ``pf[PF.HEIGHT]``, ``edges``, ``edge_starts``,
    ``edge_boxes``: see :mod:`eventswarm.space.geometry`) and the body model
    (``pf[PF.BODY_RADIUS]``, ``pf[PF.SENSE]``, ``pf[PF.DIAMETER]``,
    ``pi[PI.DISC]``) from the state; updates ``pos`` and ``heading``.
    """
    n = s.pos.shape[0]
    speed = s.speed
    movers = np.flatnonzero(s.active & (speed > 0.0))
    if movers.size == 0:
        return 0.0
    nx = np.zeros(n)
    ny = np.zeros(n)
    longest = 0.0
    for i in movers:
        longest = max(longest, speed[i] * dt)
    _wall_normals(s, movers, nx, ny)
    # A hair under the diameter: bodies exactly touching do not overlap, and
    # this keeps rounding from undoing a touching move forever.
    limit = s.pf[PF.DIAMETER] * (1.0 - SLACK)
    disc = s.pi[PI.DISC] != 0
    pa = pb = np.empty(0, dtype=np.int64)
    if disc:
        pa, pb = _disc_normals(s, limit, longest, nx, ny)
    old = np.empty((n, 2))
    moved = np.zeros(n, dtype=np.bool_)
    _move(s, movers, dt, nx, ny, old, moved)
    if disc:
        _undo_overlaps(s.pos, pa, pb, pa.size, moved, old, limit)
    return longest
