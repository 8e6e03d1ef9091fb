"""Tests of eventswarm.model.equations against the equations of Section III of the paper.

Each group of tests names the LaTeX label of the equation it checks. Hand-computed
cases pin the formula (sign, mean vs sum, max vs mean, |μ|, ...); hypothesis
properties check it on arbitrary inputs against a direct transcription of the paper.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eventswarm.model.equations import (
    exploration_heading,
    guidance,
    guide_update,
    noisy_velocity,
    noisy_weight,
    reward,
    reward_gamma,
    transition,
    turnaround,
    weight_update,
    wrap_angle,
)
from eventswarm.model.states import BEACON, F1, F2, opposite

TWO_PI = 2.0 * math.pi

# Local settings (not a global profile, which would leak into the other test modules).
_fast = settings(max_examples=80, deadline=None)

# Strategies ------------------------------------------------------------------------------------
finite = st.floats(min_value=-100.0, max_value=100.0, allow_nan=False, allow_infinity=False)
nonneg = st.floats(min_value=0.0, max_value=100.0, allow_nan=False, allow_infinity=False)
rhos = st.floats(min_value=0.0, max_value=1.0)
vec = st.tuples(finite, finite)
angles = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)


def _mod_2pi_distance(a: float, b: float) -> float:
    """Distance between two angles on the circle, in [0, π]."""
    d = math.fmod(a - b, TWO_PI)
    d = abs(d)
    return min(d, TWO_PI - d)


# ---------------------------------------------------------------------------------------------
# eq:statetrans
# ---------------------------------------------------------------------------------------------


class TestTransition:
    """The cases below cover all 24 (state, heard, in 𝒮, in 𝒯) combinations, each read off the paper's text."""

    @pytest.mark.parametrize("state", [F1, F2])
    @pytest.mark.parametrize("in_nest, in_target", list(itertools.product([False, True], repeat=2)))
    def test_no_beacon_heard_beats_everything(self, state, in_nest, in_target):
        # First case of eq:statetrans takes precedence over being in 𝒮 or 𝒯.
        assert transition(state, False, in_nest, in_target) == BEACON

    def test_f1_in_target_becomes_f2(self):
        assert transition(F1, True, False, True) == F2

    def test_f2_in_nest_becomes_f1(self):
        assert transition(F2, True, True, False) == F1

    def test_f1_in_nest_stays_f1(self):
        assert transition(F1, True, True, False) == F1

    def test_f2_in_target_stays_f2(self):
        assert transition(F2, True, False, True) == F2

    @pytest.mark.parametrize("state", [F1, F2])
    def test_forager_elsewhere_keeps_state(self, state):
        assert transition(state, True, False, False) == state

    def test_overlapping_regions(self):
        # If 𝒮 and 𝒯 overlap, each forager switches to the other state.
        assert transition(F1, True, True, True) == F2
        assert transition(F2, True, True, True) == F1

    @pytest.mark.parametrize(
        "heard, in_nest, in_target", list(itertools.product([False, True], repeat=3))
    )
    def test_beacon_stays_beacon(self, heard, in_nest, in_target):
        assert transition(BEACON, heard, in_nest, in_target) == BEACON

    @pytest.mark.parametrize("state", [F1, F2])
    @pytest.mark.parametrize("in_nest, in_target", list(itertools.product([False, True], repeat=2)))
    def test_result_is_a_valid_state(self, state, in_nest, in_target):
        for heard in (False, True):
            assert transition(state, heard, in_nest, in_target) in (BEACON, F1, F2)


def test_opposite_state():
    # s̄ of the guidance equation: F1 <-> F2.
    assert opposite(F1) == F2
    assert opposite(F2) == F1
    assert opposite(opposite(F1)) == F1


# ---------------------------------------------------------------------------------------------
# γ (equation after eq:rew) and eq:rew
# ---------------------------------------------------------------------------------------------


class TestRewardGamma:
    @pytest.mark.parametrize(
        "state, in_nest, in_target, expected",
        [
            (F1, True, False, 2.5),  # F1 in 𝒮: rewarded
            (F1, False, True, 0.0),  # F1 in 𝒯: not rewarded (it switches instead)
            (F2, False, True, 2.5),  # F2 in 𝒯: rewarded
            (F2, True, False, 0.0),  # F2 in 𝒮: not rewarded
            (F1, False, False, 0.0),
            (F2, False, False, 0.0),
            (F1, True, True, 2.5),
            (F2, True, True, 2.5),
        ],
    )
    def test_cases(self, state, in_nest, in_target, expected):
        assert reward_gamma(state, in_nest, in_target, 2.5) == expected

    @_fast
    @given(
        r=nonneg, state=st.sampled_from([F1, F2]), in_nest=st.booleans(), in_target=st.booleans()
    )
    def test_property(self, r, state, in_nest, in_target):
        rewarded = (state == F1 and in_nest) or (state == F2 and in_target)
        assert reward_gamma(state, in_nest, in_target, r) == (r if rewarded else 0.0)


class TestReward:
    def test_gamma_plus_lambda_max(self):
        w = [0.5, 2.0, 1.5]
        # F1 in 𝒮: γ = r = 1, max = 2 -> 1 + 0.9 * 2.
        assert reward(F1, True, False, w, 0.9, 1.0) == pytest.approx(2.8, abs=1e-12)
        # F2 in 𝒮: γ = 0.
        assert reward(F2, True, False, w, 0.9, 1.0) == pytest.approx(1.8, abs=1e-12)
        # F2 in 𝒯: γ = r.
        assert reward(F2, False, True, w, 0.5, 3.0) == pytest.approx(4.0, abs=1e-12)

    def test_max_not_mean_nor_sum_nor_first_nor_last(self):
        w = [1.0, 7.0, 3.0]  # mean 11/3, sum 11, first 1, last 3
        assert reward(F1, False, False, w, 1.0, 10.0) == pytest.approx(7.0, abs=1e-12)

    def test_single_weight(self):
        assert reward(F1, False, False, [4.0], 0.25, 1.0) == pytest.approx(1.0, abs=1e-12)

    def test_empty_max_term_is_zero(self):
        assert reward(F1, True, False, [], 0.9, 1.5) == 1.5
        assert reward(F1, False, False, [], 0.9, 1.5) == 0.0
        assert reward(F2, False, True, [], 0.9, 1.5) == 1.5

    def test_accepts_an_array(self):
        assert reward(F1, False, False, np.array([1.0, 2.0]), 0.5, 1.0) == pytest.approx(1.0)

    def test_lambda_zero_gives_gamma(self):
        assert reward(F2, False, True, [5.0, 9.0], 0.0, 1.0) == 1.0

    @_fast
    @given(
        state=st.sampled_from([F1, F2]),
        in_nest=st.booleans(),
        in_target=st.booleans(),
        weights=st.lists(nonneg, max_size=8),
        lam=rhos,
        r=nonneg,
    )
    def test_property(self, state, in_nest, in_target, weights, lam, r):
        gamma = r if (state == F1 and in_nest) or (state == F2 and in_target) else 0.0
        expected = gamma + lam * (max(weights) if weights else 0.0)
        assert reward(state, in_nest, in_target, weights, lam, r) == pytest.approx(
            expected, rel=1e-12, abs=1e-12
        )
        # Δ ∈ ℝ₊ for non-negative weights, λ and r.
        assert reward(state, in_nest, in_target, weights, lam, r) >= 0.0


# ---------------------------------------------------------------------------------------------
# eq:wupdate
# ---------------------------------------------------------------------------------------------


class TestWeightUpdate:
    def test_hand_numbers(self):
        # mean(1, 4, 7) = 4 ; 0.7 * 2 + 0.3 * 4 = 2.6 (a sum would give 5.0)
        assert weight_update(2.0, [1.0, 4.0, 7.0], 0.3) == pytest.approx(2.6, abs=1e-12)
        # mean(0.5, 1.5) = 1 ; 0.9 * 10 + 0.1 * 1 = 9.1
        assert weight_update(10.0, [0.5, 1.5], 0.1) == pytest.approx(9.1, abs=1e-12)
        assert weight_update(0.0, [3.0], 0.5) == pytest.approx(1.5, abs=1e-12)

    def test_empty_deltas_keep_weight(self):
        # "Otherwise, ω(k+1) = ω(k)": no decay towards 0 with no forager heard.
        assert weight_update(3.25, [], 0.3) == 3.25
        assert weight_update(3.25, (), 1.0) == 3.25
        assert weight_update(0.0, [], 0.5) == 0.0

    def test_rho_extremes(self):
        assert weight_update(5.0, [1.0, 2.0], 0.0) == 5.0
        assert weight_update(5.0, [1.0, 2.0], 1.0) == pytest.approx(1.5, abs=1e-12)

    @_fast
    @given(w=nonneg, deltas=st.lists(nonneg, min_size=1, max_size=10), rho=rhos)
    def test_property(self, w, deltas, rho):
        mean = sum(deltas) / len(deltas)
        new = weight_update(w, deltas, rho)
        assert new == pytest.approx((1 - rho) * w + rho * mean, rel=1e-12, abs=1e-12)
        # A convex combination of the old weight and the mean reward.
        lo, hi = min(w, mean), max(w, mean)
        assert lo - 1e-9 <= new <= hi + 1e-9

    @_fast
    @given(w=nonneg, deltas=st.lists(nonneg, min_size=1, max_size=6), rho=rhos)
    def test_order_of_deltas_irrelevant(self, w, deltas, rho):
        assert weight_update(w, deltas, rho) == pytest.approx(
            weight_update(w, list(reversed(deltas)), rho), rel=1e-12, abs=1e-12
        )

    @_fast
    @given(
        w0=st.floats(min_value=0.0, max_value=10.0),
        deltas=st.lists(st.floats(min_value=0.0, max_value=10.0), min_size=1, max_size=5),
        rho=rhos,
        k=st.integers(min_value=0, max_value=60),
    )
    def test_fixed_point_closed_form(self, w0, deltas, rho, k):
        # Iterating eq:wupdate with constant deltas: ω_k = d + (1-ρ)^k (ω_0 - d), d = mean.
        d = sum(deltas) / len(deltas)
        w = w0
        for _ in range(k):
            w = weight_update(w, deltas, rho)
        assert abs(w - (d + (1.0 - rho) ** k * (w0 - d))) <= 1e-12

    @_fast
    @given(
        w0=st.floats(min_value=0.0, max_value=10.0),
        deltas=st.lists(st.floats(min_value=0.0, max_value=10.0), min_size=1, max_size=5),
        rho=st.floats(min_value=0.2, max_value=1.0),
    )
    def test_fixed_point_converges(self, w0, deltas, rho):
        d = sum(deltas) / len(deltas)
        w = w0
        for _ in range(200):
            w = weight_update(w, deltas, rho)
        assert abs(w - d) <= 1e-9
        # d is a fixed point.
        assert weight_update(d, deltas, rho) == pytest.approx(d, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# eq:nupdate
# ---------------------------------------------------------------------------------------------


class TestGuideUpdate:
    def test_hand_numbers_minus_sign(self):
        # mean v = ((3+5)/2, (4-2)/2) = (4, 1)
        # u' = 0.75 * (1, 2) - 0.25 * (4, 1) = (-0.25, 1.25)
        ux, uy = guide_update((1.0, 2.0), [(3.0, 4.0), (5.0, -2.0)], 0.25)
        assert ux == pytest.approx(-0.25, abs=1e-12)
        assert uy == pytest.approx(1.25, abs=1e-12)

    def test_from_zero_points_against_velocity(self):
        # u initialised at 0: one forager moving +x gives u pointing −x.
        ux, uy = guide_update((0.0, 0.0), [(2.0, 0.0)], 0.5)
        assert ux == pytest.approx(-1.0, abs=1e-12)
        assert uy == pytest.approx(0.0, abs=1e-12)

    def test_mean_not_sum(self):
        ux, uy = guide_update((0.0, 0.0), [(1.0, 1.0), (1.0, 1.0), (1.0, 1.0)], 1.0)
        assert (ux, uy) == pytest.approx((-1.0, -1.0), abs=1e-12)

    def test_empty_velocities_keep_guide(self):
        assert tuple(guide_update((0.3, -0.7), [], 0.4)) == (0.3, -0.7)
        assert tuple(guide_update((0.3, -0.7), (), 1.0)) == (0.3, -0.7)

    def test_rho_zero_keeps_guide(self):
        assert tuple(guide_update((0.3, -0.7), [(5.0, 5.0)], 0.0)) == pytest.approx((0.3, -0.7))

    @_fast
    @given(u=vec, velocities=st.lists(vec, min_size=1, max_size=8), rho=rhos)
    def test_property(self, u, velocities, rho):
        m = len(velocities)
        mx = sum(v[0] for v in velocities) / m
        my = sum(v[1] for v in velocities) / m
        ux, uy = guide_update(u, velocities, rho)
        assert ux == pytest.approx((1 - rho) * u[0] - rho * mx, rel=1e-9, abs=1e-9)
        assert uy == pytest.approx((1 - rho) * u[1] - rho * my, rel=1e-9, abs=1e-9)

    @_fast
    @given(
        velocities=st.lists(vec, min_size=1, max_size=5),
        rho=rhos,
        k=st.integers(min_value=0, max_value=40),
    )
    def test_fixed_point_is_minus_mean_velocity(self, velocities, rho, k):
        m = len(velocities)
        mx = sum(v[0] for v in velocities) / m
        my = sum(v[1] for v in velocities) / m
        u = (0.0, 0.0)
        for _ in range(k):
            u = guide_update(u, velocities, rho)
        f = (1.0 - rho) ** k
        assert u[0] == pytest.approx(-mx * (1 - f), abs=1e-9)
        assert u[1] == pytest.approx(-my * (1 - f), abs=1e-9)


# ---------------------------------------------------------------------------------------------
# Disturbances (equation after eq:dynbeac)
# ---------------------------------------------------------------------------------------------


class TestNoise:
    def test_noisy_weight_hand(self):
        assert noisy_weight(2.0, 1.5) == pytest.approx(3.0)
        assert noisy_weight(2.0, -0.5) == pytest.approx(1.0)  # |μ|: positive weight
        assert noisy_weight(2.0, 1.0) == 2.0
        assert noisy_weight(0.0, -3.0) == 0.0

    def test_noisy_velocity_hand(self):
        assert noisy_velocity((3.0, -4.0), 2.0) == pytest.approx((6.0, -8.0))
        # D(μ, μ): the sign of μ is kept (no |·| on velocities).
        assert noisy_velocity((3.0, -4.0), -0.5) == pytest.approx((-1.5, 2.0))
        assert noisy_velocity((3.0, -4.0), 1.0) == (3.0, -4.0)

    @_fast
    @given(w=nonneg, mu=finite)
    def test_noisy_weight_property(self, w, mu):
        nw = noisy_weight(w, mu)
        assert nw >= 0.0
        assert nw == pytest.approx(abs(mu) * w, rel=1e-12, abs=1e-300)
        assert nw == noisy_weight(w, -mu)

    @_fast
    @given(v=vec, mu=finite)
    def test_noisy_velocity_property(self, v, mu):
        nx, ny = noisy_velocity(v, mu)
        # Same factor μ on both components (a scaling, not a rotation).
        assert nx == pytest.approx(mu * v[0], rel=1e-12, abs=1e-300)
        assert ny == pytest.approx(mu * v[1], rel=1e-12, abs=1e-300)
        # Collinear with v.
        assert nx * v[1] - ny * v[0] == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# Guidance vector v̂ (equation before eq:prv)
# ---------------------------------------------------------------------------------------------


class TestGuidance:
    def test_hand_numbers(self):
        # Σ w u = 1 * (1, 0) + 3 * (0, 1) = (1, 3); normalised and scaled by v0 = 2.
        gx, gy = guidance([1.0, 3.0], [(1.0, 0.0), (0.0, 1.0)], 2.0, 0.0)
        assert gx == pytest.approx(2.0 / math.sqrt(10.0), abs=1e-12)
        assert gy == pytest.approx(6.0 / math.sqrt(10.0), abs=1e-12)

    def test_weighted_not_unweighted(self):
        # Unweighted sum of guides would be (1, 1), i.e. 45°.
        gx, gy = guidance([0.1, 10.0], [(1.0, 0.0), (0.0, 1.0)], 1.0, 0.0)
        assert math.atan2(gy, gx) == pytest.approx(math.atan2(10.0, 0.1), abs=1e-12)

    def test_normalised_to_v0_regardless_of_magnitudes(self):
        gx, gy = guidance([5.0], [(30.0, -40.0)], 0.2, 0.0)
        assert (gx, gy) == pytest.approx((0.12, -0.16), abs=1e-12)

    def test_long_guides_dominate(self):
        # Σ w u uses the guide's length, not only its direction.
        gx, gy = guidance([1.0, 1.0], [(10.0, 0.0), (0.0, 1.0)], 1.0, 0.0)
        assert math.atan2(gy, gx) == pytest.approx(math.atan2(1.0, 10.0), abs=1e-12)

    def test_below_w_min_is_none(self):
        assert guidance([0.2, 0.3], [(1.0, 0.0), (0.0, 1.0)], 1.0, 0.6) is None

    def test_largest_weight_not_total(self):
        # The authors' test: the largest weight, not the sum (Σ ω = 0.8 ≥ 0.5, each ω < 0.5).
        assert guidance([0.4, 0.4], [(1.0, 0.0), (1.0, 0.0)], 1.0, 0.5) is None
        assert guidance([0.1, 0.6], [(1.0, 0.0), (1.0, 0.0)], 1.0, 0.5) is not None

    def test_largest_equal_w_min_is_defined(self):
        g = guidance([0.5, 0.25], [(1.0, 0.0), (1.0, 0.0)], 1.0, 0.5)
        assert g == pytest.approx((1.0, 0.0))

    def test_zero_weighted_sum_is_none(self):
        assert guidance([1.0, 1.0], [(1.0, 0.0), (-1.0, 0.0)], 1.0, 0.0) is None
        assert guidance([2.0], [(0.0, 0.0)], 1.0, 0.0) is None
        assert guidance([0.0, 0.0], [(1.0, 0.0), (0.0, 1.0)], 1.0, 0.0) is None

    def test_empty_is_none(self):
        assert guidance([], [], 1.0, 0.0) is None
        assert guidance([], [], 1.0, -1.0) is None

    def test_uses_opposite_state(self):
        # A forager in state s follows ω^{s̄} u^{s̄}: with per-state beacon data, F1 follows
        # the F2 guides (towards 𝒯) and F2 the F1 guides (towards 𝒮).
        w = {F1: [1.0], F2: [1.0]}
        u = {F1: [(-1.0, 0.0)], F2: [(1.0, 0.0)]}
        for s, expected in ((F1, (1.0, 0.0)), (F2, (-1.0, 0.0))):
            sb = opposite(s)
            assert guidance(w[sb], u[sb], 1.0, 0.0) == pytest.approx(expected)

    @_fast
    @given(
        data=st.lists(st.tuples(nonneg, vec), min_size=1, max_size=8),
        v0=st.floats(min_value=0.01, max_value=10.0),
    )
    def test_norm_is_v0_and_direction_of_weighted_sum(self, data, v0):
        weights = [w for w, _ in data]
        guides = [g for _, g in data]
        g = guidance(weights, guides, v0, 0.0)
        top = max(weights)
        if top == 0.0:
            assert g is None
            return
        # Σ w·u up to the positive factor 1/max(w), which keeps tiny weights exact.
        tx = sum((w / top) * u[0] for w, u in data)
        ty = sum((w / top) * u[1] for w, u in data)
        if g is None:
            assert math.hypot(tx, ty) == 0.0
            return
        assert math.hypot(*g) == pytest.approx(v0, rel=1e-12)
        # The expected direction, computed without losing precision on tiny sums.
        big = max(abs(tx), abs(ty))
        ux, uy = tx / big, ty / big
        n = math.hypot(ux, uy)
        assert g[0] == pytest.approx(v0 * ux / n, rel=1e-9, abs=1e-9)
        assert g[1] == pytest.approx(v0 * uy / n, rel=1e-9, abs=1e-9)
        # Same direction (positive dot product), not the opposite one.
        assert g[0] * ux + g[1] * uy > 0.0

    @_fast
    @given(
        data=st.lists(st.tuples(nonneg, vec), min_size=1, max_size=8),
        w_min=st.floats(min_value=0.0, max_value=500.0),
    )
    def test_w_min_threshold_property(self, data, w_min):
        weights = [w for w, _ in data]
        guides = [g for _, g in data]
        g = guidance(weights, guides, 1.0, w_min)
        if max(weights) < w_min:
            assert g is None
        elif g is not None:
            assert math.hypot(*g) == pytest.approx(1.0, rel=1e-12)

    @_fast
    @given(
        data=st.lists(st.tuples(nonneg, vec), min_size=1, max_size=6),
        scale=st.floats(min_value=0.01, max_value=100.0),
    )
    def test_invariant_to_common_weight_scale(self, data, scale):
        # ⟨·⟩ normalises: multiplying every ω̃ by the same factor changes nothing.
        weights = [w for w, _ in data]
        guides = [g for _, g in data]
        a = guidance(weights, guides, 1.0, 0.0)
        b = guidance([scale * w for w in weights], guides, 1.0, 0.0)
        if a is not None and b is not None:
            assert a == pytest.approx(b, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# Angles: wrap_angle, eq:prv (exploration heading), eq:v2 (turnaround)
# ---------------------------------------------------------------------------------------------


class TestWrapAngle:
    @pytest.mark.parametrize(
        "alpha, expected",
        [
            (0.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (math.pi, -math.pi),  # π is mapped to −π: range is [−π, π)
            (-math.pi, -math.pi),
            (3.0 * math.pi, -math.pi),
            (-3.0 * math.pi, -math.pi),
            (TWO_PI, 0.0),
            (-TWO_PI, 0.0),
            (7.0, 7.0 - TWO_PI),
            (-7.0, -7.0 + TWO_PI),
            (1.5 * math.pi, -0.5 * math.pi),
        ],
    )
    def test_hand_cases(self, alpha, expected):
        assert wrap_angle(alpha) == pytest.approx(expected, abs=1e-12)

    def test_pi_maps_to_minus_pi_exactly(self):
        assert wrap_angle(math.pi) == -math.pi
        assert wrap_angle(-math.pi) == -math.pi

    @_fast
    @given(alpha=angles)
    def test_range_and_congruence(self, alpha):
        a = wrap_angle(alpha)
        assert -math.pi <= a < math.pi
        assert _mod_2pi_distance(a, alpha) <= 1e-9

    @_fast
    @given(alpha=st.floats(min_value=-3.1, max_value=3.1))
    def test_identity_inside_range(self, alpha):
        assert wrap_angle(alpha) == pytest.approx(alpha, abs=1e-12)

    def test_just_below_minus_pi_stays_in_range(self):
        alpha = math.nextafter(-math.pi, -math.inf)
        assert -math.pi <= wrap_angle(alpha) < math.pi
        assert -math.pi <= exploration_heading(-math.pi, -4.440892098500626e-16) < math.pi


class TestExplorationHeading:
    def test_hand_cases(self):
        assert exploration_heading(0.5, 0.25) == pytest.approx(0.75, abs=1e-12)
        assert exploration_heading(3.0, 0.5) == pytest.approx(3.5 - TWO_PI, abs=1e-12)
        assert exploration_heading(-3.0, -0.5) == pytest.approx(-3.5 + TWO_PI, abs=1e-12)
        assert exploration_heading(1.0, 0.0) == pytest.approx(1.0, abs=1e-12)

    @_fast
    @given(alpha=st.floats(min_value=-math.pi, max_value=math.pi), alpha_u=angles)
    def test_property(self, alpha, alpha_u):
        h = exploration_heading(alpha, alpha_u)
        assert -math.pi <= h < math.pi
        # v = v0 (cos α̃, sin α̃) with α̃ = α + α_u.
        assert math.cos(h) == pytest.approx(math.cos(alpha + alpha_u), abs=1e-9)
        assert math.sin(h) == pytest.approx(math.sin(alpha + alpha_u), abs=1e-9)


class TestTurnaround:
    @pytest.mark.parametrize(
        "alpha, expected",
        [
            (0.0, -math.pi),
            (0.5 * math.pi, -0.5 * math.pi),
            (-0.5 * math.pi, 0.5 * math.pi),
            (1.0, 1.0 - math.pi),
            (-1.0, -1.0 + math.pi),
            (-math.pi, 0.0),
        ],
    )
    def test_hand_cases(self, alpha, expected):
        assert turnaround(alpha) == pytest.approx(expected, abs=1e-12)

    @_fast
    @given(alpha=angles)
    def test_range(self, alpha):
        assert -math.pi <= turnaround(alpha) < math.pi

    @_fast
    @given(alpha=angles)
    def test_opposite_unit_vector(self, alpha):
        # eq:v2: v(k+1) = −v(k), i.e. a rotation by π (not a reflection of one axis).
        t = turnaround(alpha)
        assert math.cos(t) == pytest.approx(-math.cos(alpha), abs=1e-9)
        assert math.sin(t) == pytest.approx(-math.sin(alpha), abs=1e-9)

    @_fast
    @given(alpha=angles)
    def test_twice_is_identity_mod_2pi(self, alpha):
        assert _mod_2pi_distance(turnaround(turnaround(alpha)), alpha) <= 1e-9

    @_fast
    @given(alpha=st.floats(min_value=-math.pi, max_value=math.pi, exclude_max=True))
    def test_twice_is_identity_in_range(self, alpha):
        # Up to rounding, or the −π/π seam (the same heading).
        assert _mod_2pi_distance(turnaround(turnaround(alpha)), alpha) <= 1e-12
