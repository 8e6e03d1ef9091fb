"""Tests of eventswarm.metrics.trips: hand-computed cases, invariances and a brute-force oracle."""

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
from eventswarm.metrics.trips import (
    forager_time,
    navigation_delay,
    paper_navigation_delay,
    per_agent_navigation_delay,
    round_trips,
    t_conv,
)
from eventswarm.model.states import BEACON, F1, F2, INACTIVE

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


def _log(rows: list[tuple[float, int, int, int]]) -> tuple[np.ndarray, ...]:
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    return arr[:, 0], arr[:, 1].astype(int), arr[:, 2].astype(int), arr[:, 3].astype(int)


def test_t_conv_multiple_agents() -> None:
    times, robots, fs, ts = _log(
        [
            (0.0, 0, INACTIVE, F1),
            (1.0, 0, F1, F2),
            (2.0, 1, F2, F1),  # robot 1 back at S without having been at T: does not count
            (3.0, 1, F1, F2),
            (4.0, 2, F1, BEACON),
            (5.0, 0, F2, F1),  # robot 0 completes S -> T -> S
            (6.0, 1, F2, F1),
        ]
    )
    assert t_conv(times, robots, fs, ts) == 5.0


def test_t_conv_is_min_over_agents() -> None:
    times, robots, fs, ts = _log(
        [
            (1.0, 17, F1, F2),
            (2.0, 3, F2, F1),  # ignored: no earlier F1 -> F2 of robot 3
            (3.0, 3, F1, F2),
            (6.0, 3, F2, F1),  # robot 3 completes at 6
            (7.0, 17, F2, F1),  # robot 17 completes later
            (8.0, 3, F1, F2),
            (9.0, 3, F2, F1),
        ]
    )
    assert t_conv(times, robots, fs, ts) == 6.0


def test_t_conv_requires_own_outbound_switch() -> None:
    # robot 0 reaches S at t=2, but only robot 1 has been at T: nobody completed a trip.
    times, robots, fs, ts = _log([(1.0, 1, F1, F2), (2.0, 0, F2, F1), (3.0, 0, F1, F2)])
    assert t_conv(times, robots, fs, ts) is None
    # same agent: F2 -> F1 before its F1 -> F2 does not count, the later one does.
    times, robots, fs, ts = _log([(1.0, 4, F2, F1), (2.0, 4, F1, F2), (3.5, 4, F2, F1)])
    assert t_conv(times, robots, fs, ts) == 3.5


def test_t_conv_none_cases() -> None:
    assert t_conv([], [], [], []) is None
    times, robots, fs, ts = _log([(1.0, 0, F1, F2), (2.0, 0, F2, BEACON), (3.0, 1, F1, F2)])
    assert t_conv(times, robots, fs, ts) is None


def test_t_conv_validates() -> None:
    with pytest.raises(ValueError):
        t_conv([2.0, 1.0], [0, 0], [F1, F2], [F2, F1])
    with pytest.raises(ValueError):
        t_conv([1.0, 2.0], [0], [F1, F2], [F2, F1])


# ---------------------------------------------------------------------------------------------
# round trips, forager time
# ---------------------------------------------------------------------------------------------


def test_round_trips_window_is_inclusive_and_counts_forager_switches_only() -> None:
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 5.0, 6.0])
    fs = np.array([INACTIVE, F1, F2, F1, F2, F1, F2, F1])
    ts = np.array([F1, F2, F1, BEACON, F1, F2, F1, F2])
    # forager switches at t = 1, 2, 4, 4, 5, 6; t = 3 is F1 -> B, t = 0 is a release.
    assert round_trips(times, fs, ts, 2.0, 4.0) == 1.5  # t = 2, 4, 4
    assert round_trips(times, fs, ts, 2.0, 5.0) == 2.0
    assert round_trips(times, fs, ts, 0.0, 10.0) == 3.0
    assert round_trips(times, fs, ts, 2.5, 3.5) == 0.0
    assert round_trips([], [], [], 0.0, 1.0) == 0.0


def test_forager_time() -> None:
    inf = math.inf
    release = [0.0, 15.0, 0.0, inf, 5.0, 12.0, 0.0, 25.0]
    beacon = [inf, inf, 12.0, inf, 5.0, 18.0, 8.0, inf]
    # window [10, 20]: 10 + 5 + 2 + 0 (never released) + 0 (initial beacon) + 6 + 0 + 0
    assert forager_time(release, beacon, 10.0, 20.0) == pytest.approx(23.0)
    assert forager_time(release, beacon, 0.0, 0.0) == 0.0
    assert forager_time(release, beacon, 0.0, 30.0) == pytest.approx(30 + 15 + 12 + 6 + 8 + 5)
    assert forager_time([], [], 0.0, 1.0) == 0.0


def test_forager_time_validates() -> None:
    with pytest.raises(ValueError):
        forager_time([5.0], [4.0], 0.0, 10.0)
    with pytest.raises(ValueError):
        forager_time([0.0], [1.0], 2.0, 1.0)
    with pytest.raises(ValueError):
        forager_time([0.0], [1.0], 0.0, math.inf)


# ---------------------------------------------------------------------------------------------
# navigation delay
# ---------------------------------------------------------------------------------------------


def test_navigation_delay_numbers() -> None:
    d = navigation_delay(10, 100.0, 400.0, 30.0, 1500.0)
    assert d == {"all": pytest.approx(100.0), "foragers": pytest.approx(50.0)}


def test_navigation_delay_none_cases() -> None:
    assert navigation_delay(10, None, 400.0, 30.0, 1500.0) == {"all": None, "foragers": None}
    assert navigation_delay(10, 100.0, 400.0, 0.0, 1500.0) == {"all": None, "foragers": None}
    with pytest.raises(ValueError):
        navigation_delay(10, 500.0, 400.0, 3.0, 10.0)


def test_navigation_delay_pipeline() -> None:
    # Two foragers released at 0, robot 2 a beacon from the start; horizon T = 20.
    times, robots, fs, ts = _log(
        [
            (2.0, 0, F1, F2),
            (4.0, 0, F2, F1),  # t_conv
            (6.0, 0, F1, F2),
            (8.0, 1, F1, F2),
            (10.0, 0, F2, F1),
            (16.0, 1, F2, F1),
            (21.0, 0, F1, F2),  # after T
        ]
    )
    tc = t_conv(times, robots, fs, ts)
    assert tc == 4.0
    trips = round_trips(times, fs, ts, tc, 20.0)
    assert trips == 2.5  # switches at 4, 6, 8, 10, 16
    ft = forager_time([0.0, 0.0, 0.0], [math.inf, math.inf, 0.0], tc, 20.0)
    assert ft == 32.0
    d = navigation_delay(3, tc, 20.0, trips, ft)
    assert d["all"] == pytest.approx(3 * 16.0 / 2.5)
    assert d["foragers"] == pytest.approx(32.0 / 2.5)


def test_paper_navigation_delay_hand_value() -> None:
    times, robots, fs, ts = _log(
        [
            (-1.0, 1, F1, F2),  # before t0: not counted
            (10.0, 0, F1, F2),
            (20.0, 0, F2, F1),
            (30.0, 1, F2, F1),
            (40.0, 0, F1, F2),
            (50.0, 1, F1, BEACON),  # not a forager switch
            (100.0, 0, F2, F1),  # at T: counted
            (101.0, 1, INACTIVE, F1),
        ]
    )
    # robot 0: 4 switches = 2 trips -> 100/2 = 50; robot 1: 1 switch = 0.5 trip -> 200.
    d = paper_navigation_delay(times, robots, fs, ts, 2, 0.0, 100.0)
    assert d == pytest.approx((50.0 + 200.0) / 2)
    # ratio of sums over the same window differs: 2 * 100 / 2.5 = 80.
    assert navigation_delay(2, 0.0, 100.0, round_trips(times, fs, ts, 0.0, 100.0), 0.0)[
        "all"
    ] == pytest.approx(80.0)


def test_paper_navigation_delay_inf_when_an_agent_has_no_trip() -> None:
    times, robots, fs, ts = _log([(10.0, 0, F1, F2), (20.0, 0, F2, F1), (30.0, 1, F1, F2)])
    # robot 0: 1 trip -> 100; robot 1: one switch = 0.5 trip -> 200.
    assert paper_navigation_delay(times, robots, fs, ts, 2, 0.0, 100.0) == pytest.approx(150.0)
    # robot 2 (a beacon, absent from the log) makes the formula infinite.
    assert paper_navigation_delay(times, robots, fs, ts, 3, 0.0, 100.0) == math.inf
    # robot 1's only switch is outside the horizon.
    assert paper_navigation_delay(times, robots, fs, ts, 2, 0.0, 25.0) == math.inf
    with pytest.raises(ValueError):
        paper_navigation_delay(times, robots, fs, ts, 1, 0.0, 100.0)


def test_per_agent_navigation_delay_averages_the_agents_with_a_round_trip() -> None:
    times, robots, fs, ts = _log(
        [
            (5.0, 2, F1, F2),  # robot 2: half a trip only
            (10.0, 0, F1, F2),
            (20.0, 0, F2, F1),
            (30.0, 1, F1, F2),
            (40.0, 1, F2, F1),
            (50.0, 0, F1, F2),
            (60.0, 0, F2, F1),
            (70.0, 1, F1, F2),
            (80.0, 1, F2, F1),
            (90.0, 0, F1, F2),
            (95.0, 0, F2, F1),
        ]
    )
    # Over [10, 100]: robot 0 has 6 switches = 3 trips -> 90/3 = 30; robot 1 has
    # 4 = 2 trips -> 45; robot 2 half a trip and robot 3 none: not averaged.
    d, count = per_agent_navigation_delay(times, robots, fs, ts, 4, 10.0, 100.0)
    assert count == 2
    assert d == pytest.approx((30.0 + 45.0) / 2)
    # The ratio of sums over the same two agents: 2 · 90 / 5 = 36 < 37.5.
    assert 2 * 90.0 / 5 < d
    # From t0 = 35 robot 1 keeps 3 switches (1.5 trips) and robot 0 4 (2 trips).
    d, count = per_agent_navigation_delay(times, robots, fs, ts, 4, 35.0, 100.0)
    assert count == 2 and d == pytest.approx((65.0 / 2 + 65.0 / 1.5) / 2)
    assert per_agent_navigation_delay(times, robots, fs, ts, 4, 96.0, 100.0) == (None, 0)
    with pytest.raises(ValueError):
        per_agent_navigation_delay(times, robots, fs, ts, 2, 0.0, 100.0)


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


def test_forager_stints_from_release_and_retirement_to_beacon():
    # Robot 0: released at 1 s, beacon at 5 s, retired at 10 s, beacon again at
    # 15 s. Robot 1: released at 2 s, forages to the end. Robot 2: the initial
    # beacon, never a forager.
    from eventswarm.metrics.trips import forager_stints

    log = [
        (0.0, 2, INACTIVE, BEACON),
        (1.0, 0, INACTIVE, F1),
        (2.0, 1, INACTIVE, F1),
        (5.0, 0, F1, BEACON),
        (7.0, 1, F1, F2),
        (10.0, 0, BEACON, F1),
        (15.0, 0, F1, BEACON),
    ]
    t, r, a, b = (np.array(c) for c in zip(*log, strict=True))
    starts, ends = forager_stints(t, r, a, b, 3)
    np.testing.assert_array_equal(starts, [1.0, 2.0, 0.0, 10.0])
    np.testing.assert_array_equal(ends, [5.0, math.inf, 0.0, 15.0])
