"""Tests of eventswarm.space.arena against hand-computed geometry."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

from eventswarm.config.params import ArenaParams, Obstacle, RegionParams, Scenario
from eventswarm.space.arena import Arena

NEST = RegionParams(center=(0.5, 1.25), radius=0.3)
TARGET = RegionParams(center=(2.5, 1.25), radius=0.3)

# An L whose notch (the concave corner at (1.3, 1.3)) opens up and to the right.
L_SHAPE = ((1.0, 1.0), (2.0, 1.0), (2.0, 1.3), (1.3, 1.3), (1.3, 2.0), (1.0, 2.0))


def rect(x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    return Obstacle(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def make(
    *obstacles: Obstacle,
    width: float = 3.0,
    height: float = 2.5,
    nest: RegionParams = NEST,
    target: RegionParams = TARGET,
) -> Arena:
    return Arena(ArenaParams(width=width, height=height, obstacles=obstacles), nest, target)


@pytest.fixture(scope="module")
def l_arena() -> Arena:
    return make(Obstacle(L_SHAPE))


def segment_free(arena: Arena, a, b) -> bool:
    """Whether the segment a-b stays in free space: it may touch an obstacle's boundary, not enter it."""
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if np.array_equal(pa, pb):
        return bool(arena.free.intersects(Point(pa)))
    return bool(arena.free.covers(LineString([pa, pb])))


def polyline_length(p: np.ndarray) -> float:
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


# --------------------------------------------------------------- construction


def test_attributes_and_free_space_area(l_arena: Arena) -> None:
    assert l_arena.width == 3.0 and l_arena.height == 2.5
    np.testing.assert_array_equal(l_arena.nest_center, [0.5, 1.25])
    np.testing.assert_array_equal(l_arena.target_center, [2.5, 1.25])
    assert l_arena.nest_center.shape == (2,)
    assert l_arena.nest_radius == 0.3 and l_arena.target_radius == 0.3
    assert len(l_arena.obstacles) == 1
    # L = 1.0 x 0.3 bar + 0.3 x 0.7 upright.
    assert l_arena.free.area == pytest.approx(7.5 - 0.51, abs=1e-12)


def test_from_scenario() -> None:
    sc = Scenario(arena=ArenaParams(width=4.0, height=2.0, obstacles=(rect(1, 0.5, 2, 1.5),)))
    a = Arena.from_scenario(sc)
    assert (a.width, a.height) == (4.0, 2.0)
    assert a.free.area == pytest.approx(8.0 - 1.0)
    np.testing.assert_array_equal(a.target_center, sc.target.center)


def test_invalid_obstacle_rejected() -> None:
    bowtie = Obstacle(((1, 1), (2, 2), (2, 1), (1, 2)))
    with pytest.raises(ValueError, match="obstacle 0"):
        make(bowtie)


# ------------------------------------------------------------ point queries


def test_contains_hand_cases(l_arena: Arena) -> None:
    pts = np.array(
        [
            [0.05, 1.0],  # 0.05 from the left wall
            [1.1, 1.5],  # inside the upright of the L
            [1.7, 1.5],  # in the notch: 0.2 above the bar, 0.4 right of the upright
            [2.1, 0.9],  # diagonal to the L's convex corner (2, 1): 0.1414
            [-0.1, 1.0],  # outside the rectangle
            [3.5, 1.0],
            [0.0, 1.0],  # on the wall: free space is closed
            [1.0, 1.5],  # on the obstacle boundary
        ]
    )
    np.testing.assert_array_equal(
        l_arena.contains(pts), [True, False, True, True, False, False, True, True]
    )
    np.testing.assert_array_equal(
        l_arena.contains(pts, 0.04), [True, False, True, True, False, False, False, False]
    )
    np.testing.assert_array_equal(
        l_arena.contains(pts, 0.06), [False, False, True, True, False, False, False, False]
    )
    # Rounded (not mitred) erosion: a mitre would already reject (2.1, 0.9) at 0.1.
    np.testing.assert_array_equal(
        l_arena.contains(pts, 0.14), [False, False, True, True, False, False, False, False]
    )
    np.testing.assert_array_equal(
        l_arena.contains(pts, 0.145), [False, False, True, False, False, False, False, False]
    )
    # The notch point is only 0.2 from the bar.
    np.testing.assert_array_equal(l_arena.contains(pts, 0.25), [False] * 8)


def test_contains_shapes(l_arena: Arena) -> None:
    assert l_arena.contains(np.empty((0, 2))).shape == (0,)
    # Subnormal clearances must not make GEOS return an empty erosion.
    assert l_arena.contains(np.array([[1.7, 1.5]]), 5e-324)[0]
    one = l_arena.contains(np.array([1.7, 1.5]), 0.1)
    assert one.shape == (1,) and one.dtype == bool and one[0]
    with pytest.raises(ValueError):
        l_arena.contains(np.zeros((3, 3)))
    with pytest.raises(ValueError):
        l_arena.contains(np.zeros((1, 2)), -0.1)


def test_sampling_caches_erosion(l_arena: Arena) -> None:
    geom = l_arena._free_eroded(0.0123)
    assert l_arena._free_eroded(0.0123) is geom


def test_contains_is_the_motions_free_space(l_arena: Arena) -> None:
    # The oracle: shapely's exact distance to the boundary of free space (no
    # polygonal erosion, which admitted points up to about 3e-4 c too close
    # near convex corners).
    import shapely

    rng = np.random.default_rng(0)
    pts = rng.uniform([0.0, 0.0], [l_arena.width, l_arena.height], (4000, 2))
    c = 0.05
    points = shapely.points(pts)
    inside = shapely.intersects(l_arena.free, points)
    exact = inside & (shapely.distance(l_arena.free.boundary, points) >= c)
    np.testing.assert_array_equal(l_arena.contains(pts, c), exact)
    np.testing.assert_array_equal(l_arena.contains(pts), inside)


def test_clearance_hand_values(l_arena: Arena) -> None:
    pts = np.array([[0.05, 1.0], [1.7, 1.5], [1.6, 1.6], [2.1, 0.9], [1.5, 0.4], [1.1, 1.5]])
    expected = [0.05, 0.2, 0.3, math.hypot(0.1, 0.1), 0.4, 0.0]
    np.testing.assert_allclose(l_arena.clearance(pts), expected, atol=1e-12)


def test_nearest_boundary_hand_values(l_arena: Arena) -> None:
    pts = np.array([[0.05, 1.0], [1.7, 1.5], [2.1, 0.9], [1.5, 0.4], [2.9, 2.45]])
    expected = [[0.0, 1.0], [1.7, 1.3], [2.0, 1.0], [1.5, 0.0], [2.9, 2.5]]
    np.testing.assert_allclose(l_arena.nearest_boundary(pts), expected, atol=1e-12)
    assert l_arena.nearest_boundary(np.empty((0, 2))).shape == (0, 2)


# ------------------------------------------------------------- segment_free


@pytest.mark.parametrize(
    ("a", "b", "free"),
    [
        ((0.5, 1.5), (2.5, 1.5), False),  # straight through the upright
        ((1.3, 1.3), (1.0, 1.0), False),  # vertex to vertex through the interior
        ((0.5, 0.5), (1.5, 1.5), False),  # touches (1, 1) and then enters
        ((0.5, 1.5), (1.5, 0.5), True),  # touches the vertex (1, 1) only
        ((0.5, 1.0), (2.5, 1.0), True),  # runs along the bottom edge
        ((1.3, 1.3), (1.3, 2.2), True),  # along the notch side of the upright and beyond
        ((1.5, 1.6), (1.8, 1.4), True),  # inside the convex hull, in the notch
        ((1.6, 1.6), (1.3, 1.3), True),  # into the notch's concave corner
        ((2.5, 1.0), (3.5, 1.0), False),  # leaves the rectangle
        ((0.0, 0.0), (3.0, 0.0), True),  # along a wall
        ((1.1, 1.5), (1.1, 1.5), False),  # a degenerate segment inside the obstacle
    ],
)
def test_segment_free(l_arena: Arena, a: tuple, b: tuple, free: bool) -> None:
    assert segment_free(l_arena, a, b) is free
    assert segment_free(l_arena, b, a) is free


# ----------------------------------------------------------------- sampling


def binomial_ok(k: int, n: int, p: float, sigmas: float = 4.0) -> bool:
    return abs(k / n - p) <= sigmas * math.sqrt(p * (1 - p) / n)


def test_sample_free_uniform() -> None:
    a = make(rect(2.0, 0.5, 2.6, 1.5))  # entirely in the right half, below y = 1.5
    n = 4000
    p = a.sample_free(np.random.default_rng(1), n)
    assert p.shape == (n, 2)
    assert a.contains(p).all()
    # left half 3.75 m² of 7.5 - 0.6 = 6.9 m²
    assert binomial_ok(int((p[:, 0] < 1.5).sum()), n, 3.75 / 6.9)
    # below y = 1.25: 3.75 - 0.6 * 0.75 = 3.3 m²
    assert binomial_ok(int((p[:, 1] < 1.25).sum()), n, 3.3 / 6.9)


def test_sample_free_with_clearance_uniform() -> None:
    c = 0.05
    a = make(rect(2.0, 0.5, 2.6, 1.5))
    n = 4000
    p = a.sample_free(np.random.default_rng(2), n, clearance=c)
    assert a.contains(p, c).all()
    assert (a.clearance(p) >= c * (1 - 1e-3)).all()
    # Eroded left half: 1.45 x 2.4; right half loses the dilated obstacle
    # (rectangle + four side strips + four quarter discs).
    left = 1.45 * 2.4
    dilated = 0.6 * 1.0 + 2 * c * (0.6 + 1.0) + math.pi * c**2
    right = 1.45 * 2.4 - dilated
    assert binomial_ok(int((p[:, 0] < 1.5).sum()), n, left / (left + right))


def test_sample_free_reproducible_and_errors() -> None:
    a = make(Obstacle(L_SHAPE))
    p1 = a.sample_free(np.random.default_rng(7), 50, 0.02)
    p2 = a.sample_free(np.random.default_rng(7), 50, 0.02)
    np.testing.assert_array_equal(p1, p2)
    assert a.sample_free(np.random.default_rng(0), 0).shape == (0, 2)
    with pytest.raises(ValueError):
        a.sample_free(np.random.default_rng(0), 5, clearance=1.3)  # wider than half the height


def test_sample_disc_clipped_by_wall() -> None:
    a = make()
    center, r, d = np.array([0.1, 1.0]), 0.3, 0.1
    n = 4000
    p = a.sample_disc(np.random.default_rng(3), center, r, n)
    assert p.shape == (n, 2)
    assert (np.hypot(*(p - center).T) <= r + 1e-12).all()
    assert a.contains(p).all()
    # The wall x = 0 cuts a circular segment at distance d from the centre.
    segment = r**2 * math.acos(d / r) - d * math.sqrt(r**2 - d**2)
    p_right = (math.pi * r**2 / 2) / (math.pi * r**2 - segment)
    assert binomial_ok(int((p[:, 0] >= 0.1).sum()), n, p_right)


def test_sample_disc_clearance_and_errors(l_arena: Arena) -> None:
    center = np.array([1.6, 1.6])
    p = l_arena.sample_disc(np.random.default_rng(4), center, 0.4, 500, clearance=0.05)
    assert (np.hypot(*(p - center).T) <= 0.4 + 1e-12).all()
    assert l_arena.contains(p, 0.05).all()
    with pytest.raises(ValueError):
        l_arena.sample_disc(np.random.default_rng(0), np.array([1.1, 1.5]), 0.1, 5)


# ------------------------------------------------------------ shortest path


def test_shortest_path_no_obstacle() -> None:
    a = make()
    length, poly = a.shortest_path()
    assert length == pytest.approx(2.0 - 0.3 - 0.3, rel=1e-14)
    np.testing.assert_allclose(poly, [[0.8, 1.25], [2.2, 1.25]], atol=1e-14)
    assert a.lower_bound_round_trip(0.25) == pytest.approx(2 * 1.4 / 0.25, rel=1e-14)


def test_shortest_path_central_rectangle() -> None:
    # Blocks y in [0.9, 2.0]: the bottom corners (0.35 below the centres) win
    # over the top ones (0.75 above).
    a = make(rect(1.2, 0.9, 1.8, 2.0))
    length, poly = a.shortest_path()
    leg = math.hypot(0.7, 0.35)
    assert length == pytest.approx(leg + 0.6 + leg - 0.6, rel=1e-12)
    u = np.array([0.7, -0.35]) / leg
    expected = [
        a.nest_center + 0.3 * u,
        [1.2, 0.9],
        [1.8, 0.9],
        a.target_center + 0.3 * u * [-1, 1],
    ]
    np.testing.assert_allclose(poly, expected, atol=1e-12)
    assert polyline_length(poly) == pytest.approx(length, rel=1e-12)
    assert a.lower_bound_round_trip(0.25) == pytest.approx(2 * length / 0.25, rel=1e-14)
    with pytest.raises(ValueError):
        a.lower_bound_round_trip(0.0)


def test_shortest_path_u_shape() -> None:
    # A cup opening to the left with the nest inside: the path must leave by
    # the mouth, climb the end of the (thinner) top arm and go over it.
    u_shape = Obstacle(
        (
            (1.5, 0.3),
            (3.0, 0.3),
            (3.0, 2.5),
            (1.5, 2.5),
            (1.5, 2.0),
            (2.7, 2.0),
            (2.7, 1.0),
            (1.5, 1.0),
        )
    )
    a = make(
        u_shape,
        width=4.0,
        height=3.0,
        nest=RegionParams(center=(2.1, 1.5), radius=0.2),
        target=RegionParams(center=(3.5, 1.5), radius=0.2),
    )
    length, poly = a.shortest_path()
    top = math.hypot(0.6, 0.5) + 0.5 + 1.5 + math.hypot(0.5, 1.0)
    bottom = math.hypot(0.6, 0.5) + 0.7 + 1.5 + math.hypot(0.5, 1.2)
    assert top < bottom
    assert length == pytest.approx(top - 0.4, rel=1e-12)
    np.testing.assert_allclose(poly[1:-1], [[1.5, 2.0], [1.5, 2.5], [3.0, 2.5]], atol=1e-12)
    assert polyline_length(poly) == pytest.approx(length, rel=1e-12)
    assert all(segment_free(a, p, q) for p, q in zip(poly[:-1], poly[1:], strict=True))


@pytest.mark.parametrize("y_below", [0.0, -1.0])
def test_shortest_path_wall_barrier(y_below: float) -> None:
    # A barrier standing on the bottom wall (or poking through it) up to y = 2.
    a = make(rect(1.4, y_below, 1.6, 2.0))
    length, poly = a.shortest_path()
    leg = math.hypot(0.9, 0.75)
    assert length == pytest.approx(2 * leg + 0.2 - 0.6, rel=1e-12)
    np.testing.assert_allclose(poly[1:-1], [[1.4, 2.0], [1.6, 2.0]], atol=1e-12)


def test_shortest_path_blocked_and_bad_centre() -> None:
    with pytest.raises(ValueError, match="no obstacle-free path"):
        make(rect(1.4, 0.0, 1.6, 2.5)).shortest_path()
    with pytest.raises(ValueError, match="nest centre"):
        make(rect(0.4, 1.1, 0.6, 1.4)).shortest_path()


def test_shortest_path_overlapping_discs_and_cache() -> None:
    a = make(
        nest=RegionParams(center=(1.0, 1.0), radius=0.5),
        target=RegionParams(center=(1.6, 1.0), radius=0.5),
    )
    first = a.shortest_path()
    length, poly = first
    assert length == 0.0
    assert poly.shape == (2, 2)
    np.testing.assert_allclose(poly[0], poly[1])
    assert (np.hypot(*(poly - a.nest_center).T) <= a.nest_radius).all()
    assert (np.hypot(*(poly - a.target_center).T) <= a.target_radius).all()
    assert a.shortest_path() is first
    assert not poly.flags.writeable
    assert a.lower_bound_round_trip(0.25) == 0.0


def test_shortest_path_warns_if_disc_not_free() -> None:
    a = make(rect(0.7, 1.0, 0.9, 1.5))  # clips the nest disc, centre still free
    with pytest.warns(UserWarning, match="nest disc"):
        a.shortest_path()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make(rect(1.2, 0.9, 1.8, 2.0)).shortest_path()


# ------------------------------------------------------------- properties


@settings(max_examples=60, deadline=None)
@given(
    x0=st.floats(1.0, 1.9),
    w=st.floats(0.01, 1.0),
    y0=st.floats(0.1, 2.3),
    h=st.floats(0.01, 2.3),
)
def test_shortest_path_single_rectangle_oracle(x0: float, w: float, y0: float, h: float) -> None:
    x1, y1 = min(x0 + w, 2.0), min(y0 + h, 2.4)
    a = make(rect(x0, y0, x1, y1))
    length, poly = a.shortest_path()
    cy = 1.25
    if y0 < cy < y1:
        # Around the top or the bottom edge, bending at its two corners.
        def around(y: float) -> float:
            return math.hypot(x0 - 0.5, y - cy) + (x1 - x0) + math.hypot(2.5 - x1, y - cy)

        expected = min(around(y0), around(y1)) - 0.6
    else:
        expected = 1.4
    assert length == pytest.approx(expected, rel=1e-9)
    assert polyline_length(poly) == pytest.approx(length, rel=1e-9)
    assert math.hypot(*(poly[0] - a.nest_center)) == pytest.approx(0.3)
    assert math.hypot(*(poly[-1] - a.target_center)) == pytest.approx(0.3)
    assert all(segment_free(a, p, q) for p, q in zip(poly[:-1], poly[1:], strict=True))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), c=st.floats(0.0, 0.3))
def test_contains_agrees_with_clearance(l_arena: Arena, seed: int, c: float) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform([-0.1, -0.1], [3.1, 2.6], size=(200, 2))
    inside = l_arena.contains(pts, c)
    d = l_arena.clearance(pts)
    free = l_arena.contains(pts)
    # The polygonal erosion may let through points up to ~3e-4 c too close.
    assert inside[free & (d > c + 1e-9)].all()
    assert not inside[d < c * (1 - 1e-3) - 1e-9].any()
    near = l_arena.nearest_boundary(pts)
    np.testing.assert_allclose(np.hypot(*(pts - near).T)[free], d[free], atol=1e-9)
