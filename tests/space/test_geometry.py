"""Tests of the compiled planar geometry (eventswarm.space.geometry) against shapely as the oracle.

The kernels see the arena as edge arrays; shapely computes the same predicates from
the polygons, independently. Points whose distance lies within 1e-9 of a threshold
are left out, as both sides round differently there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from eventswarm.config.params import ArenaParams, Obstacle, RegionParams
from eventswarm.space.arena import Arena
from eventswarm.space.geometry import contains, may_be_near, nearest_boundary, segments_touch

NEST = RegionParams(center=(0.1, 0.1), radius=0.05)
TARGET = RegionParams(center=(0.4, 0.4), radius=0.05)
U_SHAPE = Obstacle(
    (
        (0.55, 0.3),
        (1.0, 0.3),
        (1.0, 0.8),
        (0.9, 0.8),
        (0.9, 0.45),
        (0.65, 0.45),
        (0.65, 0.8),
        (0.55, 0.8),
    )
)
TRIANGLE = Obstacle(((0.1, 0.6), (0.4, 0.95), (0.2, 0.95)))
HANGING = Obstacle(((0.3, 0.85), (0.42, 0.85), (0.42, 1.1), (0.3, 1.1)))  # crosses the top wall
ARENA = Arena(
    ArenaParams(width=1.2, height=1.0, obstacles=(U_SHAPE, TRIANGLE, HANGING)), NEST, TARGET
)
EDGES, STARTS, BOXES = ARENA.edge_arrays()
W, H = ARENA.width, ARENA.height
POLYS = [Polygon(o.polygon) for o in (U_SHAPE, TRIANGLE, HANGING)]
TOL = 1e-9


def _oracle_clearance(x: float, y: float) -> float:
    """Distance to the nearest wall or obstacle, negative inside an obstacle or outside the box."""
    p = Point(x, y)
    walls = min(x, W - x, y, H - y)
    if any(poly.contains(p) for poly in POLYS):
        return -1.0
    return min(walls, *(poly.exterior.distance(p) for poly in POLYS))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_contains_matches_exact_distances(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform((-0.05, -0.05), (W + 0.05, H + 0.05), size=(3000, 2))
    checked = 0
    for (x, y), c in zip(pts, rng.choice([0.0, 0.02, 0.04, 0.1], size=len(pts)), strict=True):
        d = _oracle_clearance(float(x), float(y))
        if abs(d - c) < TOL:
            continue
        want = d >= c
        assert contains(float(x), float(y), float(c), W, H, EDGES, STARTS, BOXES) == want, (
            x,
            y,
            c,
            d,
        )
        checked += 1
    assert checked > 2900


def test_points_on_an_obstacle_boundary_are_free() -> None:
    # Vertices, points on axis-aligned edges (exact in binary) and the inner corner of the notch.
    for x, y in ((0.55, 0.3), (0.775, 0.3), (0.65, 0.45), (0.36, 0.85), (0.1, 0.6)):
        assert contains(x, y, 0.0, W, H, EDGES, STARTS, BOXES)
    assert not contains(0.6, 0.5, 0.0, W, H, EDGES, STARTS, BOXES)  # inside the U's left arm


@pytest.mark.parametrize("seed", [0, 1])
def test_nearest_boundary_matches_shapely(seed: int) -> None:
    rng = np.random.default_rng(seed)
    free = box(0.0, 0.0, W, H).difference(shapely.union_all(POLYS))
    boundary = free.boundary
    for x, y in ARENA.sample_free(rng, 500):
        qx, qy, d = nearest_boundary(float(x), float(y), W, H, EDGES)
        want = boundary.distance(Point(x, y))
        assert d == pytest.approx(want, abs=1e-12)
        assert math.hypot(qx - x, qy - y) == pytest.approx(d, abs=1e-12)
        # The point found is on the boundary of free space (or of an obstacle beyond a wall).
        assert (
            min(
                boundary.distance(Point(qx, qy)),
                *(poly.exterior.distance(Point(qx, qy)) for poly in POLYS),
            )
            < 1e-9
        )


@pytest.mark.parametrize("seed", [0, 1])
def test_may_be_near_never_misses_a_close_wall_or_obstacle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    free = box(0.0, 0.0, W, H).difference(shapely.union_all(POLYS))
    boundary = free.boundary
    far = 0
    for x, y in ARENA.sample_free(rng, 1500):
        c = float(rng.choice([0.02, 0.06, 0.15]))
        d = boundary.distance(Point(x, y))
        if d < c:
            assert may_be_near(float(x), float(y), c, W, H, BOXES), (x, y, c, d)
        elif not may_be_near(float(x), float(y), c, W, H, BOXES):
            far += 1
    # It does rule most of the open floor out, or it would save nothing.
    assert far > 300


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_segments_touch_matches_shapely(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(2000):
        # Coordinates on a coarse grid, so that collinear and touching cases occur.
        a, b, c, d = (rng.integers(0, 6, 2) / 4.0 for _ in range(4))
        want = (
            LineString([a, b]).intersects(LineString([c, d]))
            if (a != b).any() and (c != d).any()
            else None
        )
        if want is None:
            continue
        got = segments_touch(*a, *b, *c, *d)
        assert got == want, (a, b, c, d)
