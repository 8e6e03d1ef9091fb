"""Recovery measures on synthetic trip series with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from eventswarm.config.params import FaultParams
from eventswarm.metrics.recovery import (
    fault_metrics,
    leg_times,
    rate_before,
    recovery_time,
    trip_rate,
)
from eventswarm.model.states import BEACON, F1, F2, INACTIVE


def _legs(*spans: tuple[float, float, float]) -> np.ndarray:
    """Leg end times every ``step`` seconds over [start, stop)."""
    return np.concatenate([np.arange(a, b, step) for a, b, step in spans])


def test_trip_rate_counts_half_legs_in_a_half_open_window():
    legs = [1.0, 2.0, 3.0, 4.0]
    # (1, 3] holds the legs at 2 and 3: one round trip in 2 s.
    assert trip_rate(legs, 1.0, 3.0) == pytest.approx(0.5)
    assert trip_rate(legs, 0.0, 4.0) == pytest.approx(0.5)
    assert rate_before(legs, 4.0, 10.0) == pytest.approx(0.5)  # window clipped to (0, 4]
    assert rate_before(legs, 0.0, 10.0) is None


def test_gap_then_full_rate_recovers_when_the_trailing_window_holds_enough_legs_again():
    # One round trip per second (a leg every 0.5 s) up to 100 s, nothing until
    # 150 s, then the same rate again. W = 10 s, q = 0.8: (t − 10, t] needs 16
    # legs. The first window wholly after the fault, (100, 110], holds none,
    # and 16 again at t = 157.5 (the 16th leg from 150): recovery after 57.5 s.
    legs = _legs((0.5, 100.25, 0.5), (150.0, 300.0, 0.5))
    level = rate_before(legs, 100.0, 10.0)
    assert level == pytest.approx(1.0)
    assert recovery_time(legs, 100.0, 10.0, 0.8, level, 300.0) == pytest.approx(57.5)
    # q = 1 needs 20 legs: the 20th is at 159.5.
    assert recovery_time(legs, 100.0, 10.0, 1.0, level, 300.0) == pytest.approx(59.5)


def test_a_late_drop_counts_from_the_fault_and_windows_are_open_on_the_left():
    # The rate holds for 20 s after the fault, then stops for 50 s: the
    # trailing window drops below 16 legs at 122.5 and is back at 177.5.
    legs = _legs((0.5, 120.25, 0.5), (170.0, 300.0, 0.5))
    assert recovery_time(legs, 100.0, 10.0, 0.8, 1.0, 300.0) == pytest.approx(77.5)
    # A lone leg at 147: (147, 157] does not hold it, so the window first
    # holds 16 legs at 157.5, not 157.
    legs = np.sort(np.concatenate([_legs((0.5, 100.25, 0.5), (150.0, 300.0, 0.5)), [147.0]]))
    assert recovery_time(legs, 100.0, 10.0, 0.8, 1.0, 300.0) == pytest.approx(57.5)


def test_the_drop_is_looked_for_in_windows_after_the_fault():
    # A lull of 3 s just after the fault, then a faster rate: only windows
    # that still hold trips from before the fault, like (93.5, 103.5], fall
    # below 16 legs; (100, 110] holds 27.
    legs = _legs((0.5, 100.25, 0.5), (100.5, 101.25, 0.5), (104.0, 300.0, 0.25))
    assert recovery_time(legs, 100.0, 10.0, 0.8, 1.0, 300.0) == 0.0
    assert recovery_time(legs, 295.0, 10.0, 0.8, 1.0, 300.0) is None


def test_no_drop_is_zero_never_is_none_and_recovery_must_come_by_the_end():
    steady = _legs((0.5, 300.25, 0.5))
    assert recovery_time(steady, 100.0, 10.0, 0.8, 1.0, 300.0) == 0.0
    dead = _legs((0.5, 100.25, 0.5))
    assert recovery_time(dead, 100.0, 10.0, 0.8, 1.0, 300.0) is None
    late = _legs((0.5, 100.25, 0.5), (295.0, 400.0, 0.5))
    # Back to 16 legs at 302.5, after the end of a 300 s run.
    assert recovery_time(late, 100.0, 10.0, 0.8, 1.0, 300.0) is None
    assert recovery_time(late, 100.0, 10.0, 0.8, 1.0, 310.0) == pytest.approx(202.5)
    assert recovery_time(steady, 100.0, 10.0, 0.8, 0.0, 300.0) is None
    assert recovery_time(steady, 100.0, 10.0, 0.8, None, 300.0) is None


@pytest.mark.parametrize("seed", range(4))
def test_recovery_time_equals_a_brute_force_scan(seed):
    rng = np.random.default_rng(seed)
    before = np.sort(rng.uniform(0.0, 100.0, 150))
    after = np.sort(rng.uniform(100.0 + rng.uniform(5, 60), 300.0, 300))
    legs = np.concatenate([before, after])
    at, w, q, horizon = 100.0, 12.0, 0.7, 300.0
    level = rate_before(legs, at, w)
    got = recovery_time(legs, at, w, q, level, horizon)
    # Oracle: the trailing rate on a fine grid of times, counted directly.
    grid = np.arange(at + w, horizon, 0.004)
    rate = np.array([np.count_nonzero((legs > t - w) & (legs <= t)) for t in grid]) / 2.0 / w
    ok = rate >= q * level - 1e-12
    dip = np.flatnonzero(~ok)[0]
    back = dip + np.flatnonzero(ok[dip:])[0]
    assert got is not None
    assert got == pytest.approx(grid[back] - at, abs=0.0045)


def test_legs_are_forager_switches_only():
    t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    frm = [INACTIVE, F1, F2, F1, BEACON, F2]
    to = [F1, F2, F1, BEACON, F1, INACTIVE]
    assert leg_times(t, frm, to).tolist() == [1.0, 2.0]


def test_move_target_recovers_at_the_first_round_trip_begun_after_the_move():
    # Robot 0 reaches the old target before the move and the nest after it:
    # that round trip does not count. Robot 1 reaches the new target at 60 and
    # the nest at 75.
    trips = {
        "t": [0.0, 0.0, 40.0, 55.0, 60.0, 75.0],
        "robot": [0, 1, 0, 0, 1, 1],
        "from": [INACTIVE, INACTIVE, F1, F2, F1, F2],
        "to": [F1, F1, F2, F1, F2, F1],
    }
    fault = FaultParams(kind="move-target", at=50.0, center=(1.0, 1.0))
    m = fault_metrics([fault], trips, 100.0)
    assert m["faults.0.kind"] == "move-target" and m["faults.0.at"] == 50.0
    assert m["faults.0.recovery_s"] == pytest.approx(25.0)
    # (20, 50] holds one leg: half a round trip in 30 s.
    assert m["faults.0.rate_before"] == pytest.approx(0.5 / 30.0)
