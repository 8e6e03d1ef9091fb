"""The weights against the fixed point of the linearised weight update (``weights.*`` keys).

The oracle iterates ``eq:wupdate`` itself (:func:`weight_update`) with the linearised reward
Δ = r + λω, step by step, and reads off where it ends and how fast it gets there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import scenario

from eventswarm.metrics.beacons import weights_against_fixed_point
from eventswarm.model.equations import (
    weight_fixed_point,
    weight_linear_response,
    weight_time_constant,
    weight_update,
)
from eventswarm.model.states import BEACON
from eventswarm.run import simulate


def _iterate(rho: float, lam: float, r: float, steps: int) -> np.ndarray:
    """ω after 0 … steps updates from ω = 0, each beacon hearing one forager with Δ = r + λω."""
    w = np.zeros(steps + 1)
    for k in range(steps):
        w[k + 1] = weight_update(w[k], [r + lam * w[k]], rho)
    return w


@pytest.mark.parametrize(("rho", "lam", "r"), [(0.01, 0.8, 1.0), (0.05, 0.5, 2.0), (0.2, 0.0, 0.3)])
def test_the_fixed_point_and_time_constant_are_those_of_the_iterated_update(rho, lam, r):
    w_star, t_c = weight_fixed_point(r, lam), weight_time_constant(rho, lam)
    assert w_star is not None and t_c is not None
    steps = int(20 * t_c)
    w = _iterate(rho, lam, r, steps)
    # Twenty time constants: within e⁻²⁰ of the fixed point.
    assert w[-1] == pytest.approx(w_star, rel=1e-6)
    # The first update at which the distance to ω* is below 1/e of ω*: one time constant,
    # up to the rounding to whole updates and the 1/(ρ(1 − λ)) against −1/ln(1 − ρ(1 − λ)).
    k = int(np.argmax(w_star - w <= w_star / math.e))
    assert abs(k - t_c) <= 1.0 + 0.6 * rho * (1 - lam) * t_c, (k, t_c)
    # The linear response is the iteration at whole updates, to the same order.
    for n in (int(t_c // 2), int(t_c), int(2 * t_c)):
        assert weight_linear_response(n, w_star, t_c) == pytest.approx(w[n], rel=0.02 + rho)


def test_table_one_gives_five_and_five_hundred_updates():
    assert weight_fixed_point(1.0, 0.8) == pytest.approx(5.0)
    assert weight_time_constant(0.01, 0.8) == pytest.approx(500.0)
    assert weight_fixed_point(1.0, 1.0) is None and weight_time_constant(0.0, 0.5) is None


def test_the_keys_take_the_largest_weight_of_either_state():
    w = np.array([[0.5, 2.0], [3.0, 1.0], [0.0, 0.0]])
    keys = weights_against_fixed_point(w, rho=0.01, lam=0.8, r=1.0, tau=0.5)
    assert keys["weights.fixed_point"] == pytest.approx(5.0)
    assert keys["weights.time_constant_s"] == pytest.approx(250.0)
    assert keys["weights.max_over_fixed_point"] == pytest.approx(3.0 / 5.0)
    none = weights_against_fixed_point(np.zeros((0, 2)), rho=0.01, lam=0.8, r=1.0, tau=1.0)
    assert none["weights.max_over_fixed_point"] is None


def test_a_run_reports_its_beacons_largest_weight_at_t_over_the_fixed_point():
    r = simulate(scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0"), 0)
    snap = r.snapshots
    beacons = snap["state"][-1] == BEACON
    assert snap["t"][-1] == 60.0 and beacons.any()
    expected = snap["weights"][-1][beacons].max() / 5.0
    m = r.metrics
    assert m["weights.fixed_point"] == pytest.approx(5.0)
    assert m["weights.time_constant_s"] == pytest.approx(500.0)
    assert m["weights.max_over_fixed_point"] == pytest.approx(expected)
    assert 0.0 < m["weights.max_over_fixed_point"] < 1.0
    walk = simulate(scenario("paper-obstacle", 'policy="random-walk"', "run.duration=10.0"), 0)
    assert walk.metrics["weights.max_over_fixed_point"] is None
