"""Compiled planar geometry on edge arrays: the arena as the motion kernels see it.

The arena is the rectangle ``[0, width] × [0, height]`` minus its obstacles.
For the kernels the obstacles are arrays (see :meth:`eventswarm.space.arena.Arena.edge_arrays`):

``edges`` (E, 4)
    every obstacle edge as ``(x0, y0, x1, y1)``, polygon after polygon;
``starts`` (P + 1,)
    polygon ``p`` owns edges ``starts[p] : starts[p + 1]``;
``boxes`` (P, 4)
    the bounding box ``(xmin, ymin, xmax, ymax)`` of each polygon.

Free space is closed: a point on an obstacle's boundary is free, a point
strictly inside is not. Distances are exact (the distance to the nearest
edge), so a point accepted with a clearance ``c`` is at least ``c`` from every
obstacle. :func:`contains` is the one definition of free space: the motion
step tests its moves with it, and :meth:`Arena.contains
<eventswarm.space.arena.Arena.contains>` (placement, sampling) tests points
with :func:`contains_points`, which calls it.

Every function is a numba kernel (see :mod:`eventswarm.core.jit`) on plain floats.
"""

from __future__ import annotations

import math

import numpy as np

from eventswarm.core.jit import kernel
from eventswarm.core.numeric import hypot

__all__ = [
    "contains_points",
    "contains",
    "may_be_near",
    "nearest_boundary",
    "point_in_polygon",
    "segment_point",
    "segments_touch",
]


@kernel()
def segment_point(
    px: float, py: float, x0: float, y0: float, x1: float, y1: float
) -> tuple[float, float, float]:
    """Nearest point ``(qx, qy)`` of the segment (x0, y0)–(x1, y1) to (px, py), and its distance."""
    dx, dy = x1 - x0, y1 - y0
    den = dx * dx + dy * dy
    t = 0.0
    if den > 0.0:
        t = ((px - x0) * dx + (py - y0) * dy) / den
        t = min(1.0, max(0.0, t))
    qx, qy = x0 + t * dx, y0 + t * dy
    return qx, qy, hypot(px - qx, py - qy)


@kernel()
def point_in_polygon(px: float, py: float, edges: np.ndarray, a: int, b: int) -> bool:
    """Even-odd test of (px, py) against the polygon of edges ``a : b`` (boundary undecided)."""
    inside = False
    for k in range(a, b):
        x0, y0, x1, y1 = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]
        if (y0 > py) != (y1 > py):
            xc = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
            if px < xc:
                inside = not inside
    return inside


@kernel()
def contains(
    px: float,
    py: float,
    clearance: float,
    width: float,
    height: float,
    edges: np.ndarray,
    starts: np.ndarray,
    boxes: np.ndarray,
) -> bool:
    """Whether (px, py) is in free space at distance ≥ ``clearance`` from every wall and obstacle."""
    c = clearance
    if not (px >= c and px <= width - c and py >= c and py <= height - c):
        return False
    for p in range(boxes.shape[0]):
        if (
            px < boxes[p, 0] - c
            or px > boxes[p, 2] + c
            or py < boxes[p, 1] - c
            or py > boxes[p, 3] + c
        ):
            continue
        dmin = math.inf
        for k in range(starts[p], starts[p + 1]):
            d = segment_point(px, py, edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3])[2]
            dmin = min(dmin, d)
        if dmin < c:
            return False
        if dmin > 0.0 and point_in_polygon(px, py, edges, starts[p], starts[p + 1]):
            return False
    return True


@kernel()
def contains_points(
    xs: np.ndarray,
    ys: np.ndarray,
    clearance: float,
    width: float,
    height: float,
    edges: np.ndarray,
    starts: np.ndarray,
    boxes: np.ndarray,
) -> np.ndarray:
    """:func:`contains` for every point (xs[k], ys[k]); returns an array of bools."""
    out = np.empty(xs.shape[0], dtype=np.bool_)
    for k in range(xs.shape[0]):
        out[k] = contains(xs[k], ys[k], clearance, width, height, edges, starts, boxes)
    return out


@kernel()
def may_be_near(
    px: float, py: float, c: float, width: float, height: float, boxes: np.ndarray
) -> bool:
    """Whether a wall or an obstacle may be closer than ``c`` to (px, py): False means none is.

    Four comparisons per polygon's bounding box: a point farther than ``c``
    from a polygon's box is farther than ``c`` from its edges.
    """
    if px < c or px > width - c or py < c or py > height - c:
        return True
    for p in range(boxes.shape[0]):
        if not (
            px < boxes[p, 0] - c
            or px > boxes[p, 2] + c
            or py < boxes[p, 1] - c
            or py > boxes[p, 3] + c
        ):
            return True
    return False


@kernel()
def nearest_boundary(
    px: float, py: float, width: float, height: float, edges: np.ndarray
) -> tuple[float, float, float]:
    """Nearest point of a wall or an obstacle edge to (px, py), and its distance."""
    # The nearest wall point is the projection on the nearest side; ties go
    # to the first of left, right, bottom, top.
    qx, qy, d = 0.0, py, px
    if width - px < d:
        qx, qy, d = width, py, width - px
    if py < d:
        qx, qy, d = px, 0.0, py
    if height - py < d:
        qx, qy, d = px, height, height - py
    for k in range(edges.shape[0]):
        ex, ey, de = segment_point(px, py, edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3])
        if de < d:
            qx, qy, d = ex, ey, de
    return qx, qy, d


@kernel()
def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@kernel()
def _on_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> bool:
    """Whether c, collinear with a–b, lies within the segment's box."""
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@kernel()
def segments_touch(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, dx: float, dy: float
) -> bool:
    """Whether the closed segments a–b and c–d have a point in common."""
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and (
        (d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)
    ):
        return True
    if d1 == 0.0 and _on_segment(cx, cy, dx, dy, ax, ay):
        return True
    if d2 == 0.0 and _on_segment(cx, cy, dx, dy, bx, by):
        return True
    if d3 == 0.0 and _on_segment(ax, ay, bx, by, cx, cy):
        return True
    return d4 == 0.0 and _on_segment(ax, ay, bx, by, dx, dy)
