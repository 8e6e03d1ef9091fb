"""Tests of eventswarm.metrics.entropy: hand-computed cases, invariances and brute-force oracles."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import trapezoid
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import cdist

from eventswarm.metrics import entropy as metrics_module
from eventswarm.metrics.entropy import entropy_normaliser, social_entropy

LOG3 = math.log2(3.0)

# ---------------------------------------------------------------------------------------------
# social entropy: hand-computed values
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("d", [0.05, 0.5, 1.0, 7.25])
def test_two_points_one_bit_times_excess_distance(d: float) -> None:
    pts = [[0.3, -1.0], [0.3 + d * 0.6, -1.0 + d * 0.8]]
    assert social_entropy(pts, h_min=0.04) == pytest.approx(d - 0.04, rel=1e-12)


@pytest.mark.parametrize("d", [0.0, 0.01, 0.04])
def test_two_points_within_h_min_is_zero(d: float) -> None:
    assert social_entropy([[0.0, 0.0], [d, 0.0]], h_min=0.04) == 0.0


def test_default_h_min_is_robot_diameter() -> None:
    assert social_entropy([[0.0, 0.0], [1.0, 0.0]]) == pytest.approx(0.96)


def test_three_collinear_points() -> None:
    # x = 0, 1, 3: singletons (log2 3 bits) on [0.04, 1); {0,1},{3} on [1, 2); one cluster after.
    h_pair = -(2 / 3 * math.log2(2 / 3) + 1 / 3 * math.log2(1 / 3))
    assert h_pair == pytest.approx(LOG3 - 2 / 3)
    expected = LOG3 * (1.0 - 0.04) + h_pair * (2.0 - 1.0)
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    assert social_entropy(pts, h_min=0.04) == pytest.approx(expected, rel=1e-12)
    assert social_entropy(pts, h_min=0.0) == pytest.approx(LOG3 + h_pair, rel=1e-12)
    # h_min between the merges: only the pair-level entropy on [1.5, 2) remains.
    assert social_entropy(pts, h_min=1.5) == pytest.approx(0.5 * h_pair, rel=1e-12)
    assert social_entropy(pts, h_min=2.0) == 0.0


def test_first_merge_below_h_min() -> None:
    # x = 0, 0.01, 1: the tight pair is merged before h_min, so H = H({2, 1}) on [0.04, 0.99).
    pts = [[0.0, 0.0], [0.01, 0.0], [1.0, 0.0]]
    assert social_entropy(pts, h_min=0.04) == pytest.approx(0.95 * (LOG3 - 2 / 3), rel=1e-12)


def test_two_tight_pairs() -> None:
    # Pairs 0.1 apart, nearest inter-pair distance 9.9:
    # 2 bits (4 singletons) on [0.04, 0.1), 1 bit (two pairs) on [0.1, 9.9).
    pts = [[0.0, 0.0], [0.1, 0.0], [10.0, 0.0], [10.0, 0.1]]
    assert social_entropy(pts, h_min=0.04) == pytest.approx(2 * 0.06 + 1 * 9.8, rel=1e-12)
    # Pairs tighter than h_min: 1 bit on [0.04, 5).
    pts2 = [[0.0, 0.0], [0.01, 0.0], [5.01, 0.0], [5.02, 0.0]]
    assert social_entropy(pts2, h_min=0.04) == pytest.approx(5.0 - 0.04, rel=1e-12)


def test_tied_merge_heights() -> None:
    tri = [[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]]
    assert social_entropy(tri, h_min=0.04) == pytest.approx(LOG3 * 0.96, rel=1e-12)
    square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    assert social_entropy(square, h_min=0.0) == pytest.approx(2.0, rel=1e-12)


def test_degenerate_inputs() -> None:
    assert social_entropy(np.zeros((7, 2))) == 0.0
    assert social_entropy(np.full((5, 2), 3.3), h_min=0.0) == 0.0
    assert social_entropy([[1.0, 2.0]]) == 0.0
    assert social_entropy(np.empty((0, 2))) == 0.0
    assert social_entropy([]) == 0.0


def test_invalid_inputs() -> None:
    with pytest.raises(ValueError):
        social_entropy([[0.0, 0.0], [np.nan, 1.0]])
    with pytest.raises(ValueError):
        social_entropy([[0.0, 0.0], [1.0, 1.0]], h_min=-0.1)
    with pytest.raises(ValueError):
        social_entropy([0.0, 1.0, 2.0])


# ---------------------------------------------------------------------------------------------
# social entropy: invariances (hypothesis)
# ---------------------------------------------------------------------------------------------

point_sets = st.integers(min_value=2, max_value=25).flatmap(
    lambda n: arrays(
        np.float64,
        (n, 2),
        elements=st.floats(min_value=-5.0, max_value=5.0, allow_nan=False, width=64),
    )
)


@settings(max_examples=60, deadline=None)
@given(
    pts=point_sets,
    angle=st.floats(min_value=-math.pi, max_value=math.pi),
    shift=st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
    seed=st.integers(0, 2**32 - 1),
)
def test_rigid_motion_and_permutation_invariance(
    pts: np.ndarray, angle: float, shift: tuple[float, float], seed: int
) -> None:
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    moved = pts @ rot.T + np.array(shift)
    perm = np.random.default_rng(seed).permutation(len(pts))
    ref = social_entropy(pts)
    tol = 1e-9 * (1.0 + abs(ref))
    assert social_entropy(moved) == pytest.approx(ref, abs=tol)
    assert social_entropy(pts[perm]) == pytest.approx(ref, abs=tol)
    assert ref >= 0.0


@settings(max_examples=60, deadline=None)
@given(pts=point_sets, k=st.floats(min_value=0.01, max_value=100.0))
def test_scaling_with_zero_h_min(pts: np.ndarray, k: float) -> None:
    ref = social_entropy(pts, h_min=0.0)
    assert social_entropy(k * pts, h_min=0.0) == pytest.approx(k * ref, rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(pts=point_sets, h1=st.floats(0.0, 3.0), h2=st.floats(0.0, 3.0))
def test_monotone_in_h_min(pts: np.ndarray, h1: float, h2: float) -> None:
    lo, hi = min(h1, h2), max(h1, h2)
    n = len(pts)
    s_lo, s_hi = social_entropy(pts, h_min=lo), social_entropy(pts, h_min=hi)
    # S decreases with h_min, and by at most log2(n) bits per metre.
    assert s_hi <= s_lo + 1e-12
    assert s_lo - s_hi <= math.log2(n) * (hi - lo) + 1e-9


# ---------------------------------------------------------------------------------------------
# social entropy: brute-force oracle
# ---------------------------------------------------------------------------------------------


def _oracle_entropy(pts: np.ndarray, h_min: float, samples: int = 3001) -> float:
    """Integrate H(h) by the trapezoid rule, H from connected components at each h."""
    n = len(pts)
    dist = cdist(pts, pts)
    hs = np.linspace(h_min, max(dist.max(), h_min) * 1.0001 + 1e-9, samples)
    hvals = np.empty_like(hs)
    for j, h in enumerate(hs):
        _, labels = connected_components(csr_matrix(dist <= h), directed=False)
        p = np.bincount(labels) / n
        hvals[j] = -np.sum(p * np.log2(p))
    return float(trapezoid(hvals, hs))


@pytest.mark.parametrize("seed", range(5))
def test_matches_brute_force_oracle(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(3, 13))
    pts = rng.uniform(0.0, 1.0, size=(n, 2))
    if seed % 2:  # add a tight cluster so that some merges fall below h_min
        pts[: n // 2] = pts[0] + rng.normal(scale=0.01, size=(n // 2, 2))
    h_min = 0.04
    exact = social_entropy(pts, h_min=h_min)
    assert exact > 0.0
    assert exact == pytest.approx(_oracle_entropy(pts, h_min), rel=1e-3)


# ---------------------------------------------------------------------------------------------
# entropy normaliser
# ---------------------------------------------------------------------------------------------


def test_entropy_normaliser_is_mean_over_samples() -> None:
    layouts = [
        np.array([[0.0, 0.0], [1.0, 0.0]]),  # S = 0.96
        np.array([[0.0, 0.0], [3.0, 0.0]]),  # S = 2.96
    ]
    calls: list[int] = []

    def sampler(n: int) -> np.ndarray:
        calls.append(n)
        return layouts[(len(calls) - 1) % 2]

    assert entropy_normaliser(sampler, 2, samples=4) == pytest.approx((0.96 + 2.96) / 2)
    assert calls == [2, 2, 2, 2]
    assert entropy_normaliser(lambda n: layouts[1], 2, samples=1, h_min=1.0) == pytest.approx(2.0)


def test_entropy_normaliser_uniform_exceeds_clustered() -> None:
    rng = np.random.default_rng(7)
    n = 40
    norm = entropy_normaliser(lambda k: rng.uniform(0, 2.7, size=(k, 2)), n, samples=4)
    clustered = social_entropy(rng.normal(scale=0.2, size=(n, 2)))
    assert norm > clustered > 0.0


def test_entropy_normaliser_validates() -> None:
    with pytest.raises(ValueError):
        entropy_normaliser(lambda n: np.zeros((n, 2)), 3, samples=0)
    with pytest.raises(ValueError):
        entropy_normaliser(lambda n: np.zeros((n + 1, 2)), 3)


# ---------------------------------------------------------------------------------------------
# t_conv
# ---------------------------------------------------------------------------------------------


# ---------------------------------------------------------------------------------------------
# round trips, forager time
# ---------------------------------------------------------------------------------------------


# ---------------------------------------------------------------------------------------------
# navigation delay
# ---------------------------------------------------------------------------------------------


def _entropy_by_linkage(pts: np.ndarray, h_min: float) -> float:
    """Independent oracle: H(h) from scipy's single-linkage clusters, integrated between merge heights."""
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import pdist

    n = len(pts)
    z = linkage(pdist(pts), method="single")
    edges = np.unique(np.concatenate([[h_min], np.maximum(z[:, 2], h_min)]))
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        labels = fcluster(z, t=lo, criterion="distance")
        p = np.bincount(labels)[1:] / n
        p = p[p > 0]
        total += float(-(p * np.log2(p)).sum()) * (hi - lo)
    return total


@pytest.mark.parametrize("n", [3, 4, 25, 180, 1500])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_social_entropy_by_delaunay_equals_single_linkage(
    n: int, seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Small layouts too: the Delaunay path is forced from three points on.
    monkeypatch.setattr(metrics_module, "_DELAUNAY_MIN", 3)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, 3.0, size=(n, 2))
    # Clumps of near points, as foragers on a trail are.
    pts[: n // 2] = pts[0] + rng.normal(0.0, 0.02, size=(n // 2, 2))
    for h_min in (0.0, 0.04):
        assert social_entropy(pts, h_min=h_min) == pytest.approx(
            _entropy_by_linkage(pts, h_min), rel=1e-9, abs=1e-12
        )


def test_social_entropy_of_degenerate_layouts_matches_single_linkage(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(metrics_module, "_DELAUNAY_MIN", 3)
    line = np.column_stack((np.linspace(0.0, 1.0, 9) ** 2, np.zeros(9)))
    repeated = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    for pts in (line, repeated):
        assert social_entropy(pts, h_min=0.0) == pytest.approx(
            _entropy_by_linkage(pts, 0.0), rel=1e-9
        )


def _linkage_heights(pts: np.ndarray) -> np.ndarray:
    """Independent oracle: scipy's single-linkage merge heights."""
    from scipy.cluster.hierarchy import linkage
    from scipy.spatial.distance import pdist

    return linkage(pdist(pts), method="single")[:, 2]


def _count_delaunay(monkeypatch: pytest.MonkeyPatch) -> tuple[list[int], Callable]:
    """Record the sizes of the layouts whose merges take the Delaunay path; return them and that path."""
    fallbacks: list[int] = []
    delaunay = metrics_module._delaunay_merges
    monkeypatch.setattr(
        metrics_module, "_delaunay_merges", lambda x: fallbacks.append(len(x)) or delaunay(x)
    )
    return fallbacks, delaunay


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_merges_of_uniform_layouts_by_threshold_graph_equal_single_linkage(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(seed)
    # A rectangle with a hole, as the arenas with an obstacle.
    pts = rng.uniform(0.0, [6.0, 3.0], size=(4000, 2))
    pts = pts[~((np.abs(pts[:, 0] - 3.0) < 0.5) & (pts[:, 1] > 1.0))][:1500]
    fallbacks, delaunay = _count_delaunay(monkeypatch)
    heights, a, b = metrics_module._merges(pts)
    assert fallbacks == [], "a uniform layout should not need the Delaunay edges"
    np.testing.assert_allclose(heights, _linkage_heights(pts), rtol=1e-12)
    assert np.all(np.diff(heights) >= 0.0)
    # The last merge joins every point into one cluster.
    assert a[-1] + b[-1] == len(pts)
    # The same merges as the Delaunay path, whose entropy is checked against single linkage.
    for x, y in zip((heights, a, b), delaunay(pts), strict=True):
        np.testing.assert_array_equal(x, y)


def _trail(rng: np.random.Generator, n: int, stragglers: int) -> np.ndarray:
    """Points as foragers lie: dense along a path, clumps at its ends, a few far away."""
    t = rng.random(n)
    trail = np.column_stack((0.5 + 5.0 * t, 1.0 + 0.8 * np.sin(3.0 * t)))
    trail += rng.normal(0.0, 0.05, size=(n, 2))
    trail[: n // 5] = [0.5, 1.0] + rng.normal(0.0, 0.03, size=(n // 5, 2))
    far = rng.uniform(0.0, [6.0, 3.0], size=(stragglers, 2))
    return np.concatenate((trail, far))


@pytest.mark.parametrize(("seed", "stragglers"), [(0, 0), (1, 5), (2, 40), (3, 150)])
def test_merges_of_a_trail_with_stragglers_equal_single_linkage(
    seed: int, stragglers: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    pts = _trail(np.random.default_rng(seed), 1200, stragglers)
    fallbacks, delaunay = _count_delaunay(monkeypatch)
    heights, a, b = metrics_module._merges(pts)
    assert fallbacks == [], "clusters left apart by the threshold graph are joined by queries"
    np.testing.assert_allclose(heights, _linkage_heights(pts), rtol=1e-12)
    assert a[-1] + b[-1] == len(pts)
    for x, y in zip((heights, a, b), delaunay(pts), strict=True):
        np.testing.assert_array_equal(x, y)


def test_merges_of_far_clumps_are_joined_by_their_shortest_edge() -> None:
    rng = np.random.default_rng(5)
    # Two far clumps: no radius from the bounding box's density links them.
    pts = np.concatenate((rng.normal(0.0, 0.05, (400, 2)), rng.normal(10.0, 0.05, (400, 2))))
    heights, a, b = metrics_module._merges(pts)
    np.testing.assert_allclose(heights, _linkage_heights(pts), rtol=1e-12)
    assert a[-1] == b[-1] == 400


def test_merges_of_large_clusters_apart_fall_back_to_delaunay(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(6)
    # Two clumps of 1,000: joining them by queries would cost ~10^6 neighbours.
    pts = np.concatenate((rng.normal(0.0, 0.05, (1000, 2)), rng.normal(10.0, 0.05, (1000, 2))))
    fallbacks, delaunay = _count_delaunay(monkeypatch)
    heights, _, _ = metrics_module._merges(pts)
    assert fallbacks == [2000]
    np.testing.assert_allclose(heights, _linkage_heights(pts), rtol=1e-12)


def test_entropy_normaliser_of_large_layouts_equals_linkage_entropy() -> None:
    rng = np.random.default_rng(11)
    layouts = [rng.uniform(0.0, [5.0, 4.0], size=(700, 2)) for _ in range(2)]
    it = iter(layouts)
    expected = np.mean([_entropy_by_linkage(p, 0.04) for p in layouts])
    assert entropy_normaliser(lambda n: next(it), 700, samples=2) == pytest.approx(
        expected, rel=1e-9
    )


def test_merges_of_degenerate_large_layouts_equal_single_linkage(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # All pairs of coincident points are within any radius: such layouts must not
    # reach the threshold graph at all.
    def no_tree(x: np.ndarray) -> None:
        raise AssertionError("a degenerate layout reached the k-d tree")

    monkeypatch.setattr(metrics_module, "cKDTree", no_tree)
    line = np.column_stack((np.linspace(0.0, 1.0, 700) ** 2, np.zeros(700)))
    heights, _, _ = metrics_module._merges(line)
    np.testing.assert_allclose(heights, _linkage_heights(line), rtol=1e-12)
    heights, a, b = metrics_module._merges(np.zeros((700, 2)))
    assert np.all(heights == 0.0) and a[-1] + b[-1] == 700


def test_edges_are_ordered_as_a_stable_sort_would_order_them() -> None:
    from eventswarm.metrics.entropy import _by_length

    rng = np.random.default_rng(4)
    distinct = rng.random(20_000)
    np.testing.assert_array_equal(_by_length(distinct), np.argsort(distinct, kind="stable"))
    # Equal lengths keep the order of their edges, as Kruskal's merges depend on it.
    ties = rng.integers(0, 50, size=20_000).astype(float)
    np.testing.assert_array_equal(_by_length(ties), np.argsort(ties, kind="stable"))
