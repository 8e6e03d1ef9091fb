"""Recovery against the fault-free twin, and whether the twin collapsed, on hand-built leg times with
answers worked out by hand (``eventswarm/metrics/recovery.py``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import scenario, trip_log

from eventswarm.config.params import FaultParams
from eventswarm.metrics.recovery import (
    COLLAPSE_SHARE,
    deficit,
    fault_metrics,
    leg_times,
    level_share,
    rate_before,
    recovery_time,
    round_trips_from,
    trip_rate,
    twin_collapse,
)
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.run import simulate

#: W and q of the hand-worked cases: (t − 10, t] must hold 16 of the twin's 20 legs.
W, Q = 10.0, 0.8


def _legs(*spans: tuple[float, float, float]) -> np.ndarray:
    """Leg end times every ``step`` seconds over [start, stop)."""
    return np.concatenate([np.arange(a, b, step) for a, b, step in spans])


#: The twin: a leg every 0.5 s up to 300 s, so every window (t − 10, t] with t ≥ 10 holds 20.
TWIN = _legs((0.5, 300.25, 0.5))

#: The run: the twin's legs up to the fault at 100 s, none until 150 s, a burst of 16 legs
#: 0.1 s apart from 150 s, none again until 200 s, then the twin's rate from 200.5 s.
RUN = _legs((0.5, 100.25, 0.5), (150.0, 151.55, 0.1), (200.5, 300.25, 0.5))


def _log(legs: np.ndarray) -> dict[str, np.ndarray]:
    """A trip log of one robot whose forager switches are at ``legs``."""
    n = legs.size
    frm = np.where(np.arange(n) % 2 == 0, F1, F2)
    return {
        "t": np.concatenate([[0.0], legs]),
        "robot": np.zeros(n + 1, dtype=np.int64),
        "from": np.concatenate([[INACTIVE], frm]),
        "to": np.concatenate([[F1], np.where(frm == F1, F2, F1)]),
    }


def test_trip_rate_counts_half_legs_in_a_half_open_window():
    legs = [1.0, 2.0, 3.0, 4.0]
    # (1, 3] holds the legs at 2 and 3: one round trip in 2 s.
    assert trip_rate(legs, 1.0, 3.0) == pytest.approx(0.5)
    assert trip_rate(legs, 0.0, 4.0) == pytest.approx(0.5)
    assert rate_before(legs, 4.0, 10.0) == pytest.approx(0.5)  # window clipped to (0, 4]
    assert rate_before(legs, 0.0, 10.0) is None


def test_a_brief_return_is_not_a_recovery_a_sustained_one_is():
    # After the fault the run is level (16 legs in the window) up to 102.5 s only. The
    # burst makes it level from 151.5 s (its 16th leg) until 160 s, when the burst's
    # first leg leaves the window: 8.5 s, less than W. From 200.5 s it holds 16 legs
    # again at 208 s and stays level to T: recovered at 208 s, 108 s after the fault.
    assert recovery_time(RUN, TWIN, 100.0, W, Q, 300.0) == pytest.approx(108.0)
    # q = 1 needs all 20 legs: the 20th after 200 s is at 210 s.
    assert recovery_time(RUN, TWIN, 100.0, W, 1.0, 300.0) == pytest.approx(110.0)


def test_recovery_is_censored_at_t_when_the_level_stretch_is_shorter_than_w():
    # Level from 208 s: by T = 217.9 s it has lasted 9.9 s, by T = 218 s exactly W.
    assert recovery_time(RUN, TWIN, 100.0, W, Q, 217.9) is None
    assert recovery_time(RUN, TWIN, 100.0, W, Q, 218.0) == pytest.approx(108.0)
    # A fault too late for any stretch of W before T.
    assert recovery_time(RUN, TWIN, 295.0, W, Q, 300.0) is None
    # A run that stops for good never recovers.
    dead = _legs((0.5, 100.25, 0.5))
    assert recovery_time(dead, TWIN, 100.0, W, Q, 300.0) is None


def test_only_windows_wholly_after_the_fault_count_so_no_loss_takes_one_window():
    # The first window that holds no pre-fault leg is (100, 110]: a run identical to its
    # twin is level from there on, W after the fault.
    assert recovery_time(TWIN, TWIN, 100.0, W, Q, 300.0) == pytest.approx(W)
    assert level_share(TWIN, TWIN, 100.0, W, Q, 300.0) == pytest.approx(1.0)
    # Neither run nor twin has a leg after the fault: the run cannot be behind.
    dead = _legs((0.5, 100.25, 0.5))
    assert recovery_time(dead, dead, 100.0, W, Q, 300.0) == pytest.approx(W)
    # The twin stops at 150 s: the run is level from the window (t − 10, t] that no
    # longer holds a leg of the twin, t = 160 s, although it made none since 100 s.
    stops = _legs((0.5, 150.25, 0.5))
    assert recovery_time(dead, stops, 100.0, W, Q, 300.0) == pytest.approx(60.0)
    # No window wholly after the fault ends by T.
    assert recovery_time(TWIN, TWIN, 100.0, W, Q, 109.9) is None
    assert level_share(TWIN, TWIN, 100.0, W, Q, 109.9) is None


def test_a_loss_that_shows_only_after_w_is_not_a_recovery():
    # The run keeps the twin's pace for 30 s after the fault, then stops for good. The
    # windows that straddle the fault hold the same legs in both logs; the first wholly
    # after it, (100, 110], is level, and so is every window up to t = 132.5 s, whose
    # (122.5, 132.5] holds the run's 15 legs 123, …, 130 against the twin's 20.
    late = _legs((0.5, 130.25, 0.5))
    assert recovery_time(late, TWIN, 100.0, W, Q, 300.0) is None
    assert level_share(late, TWIN, 100.0, W, Q, 300.0) == pytest.approx(22.5 / 190.0)
    fault = FaultParams(kind="kill-beacons", at=100.0, share=0.5, window=W, recover=Q)
    m = fault_metrics([fault], _log(late), 300.0, _log(TWIN))
    assert m["faults.0.recovered"] is False and m["faults.0.recovery_s"] is None


def test_a_run_that_ends_at_a_third_of_its_twins_rate_has_not_recovered():
    # Level with the twin until 200 s, then a leg every 1.5 s: a third of the twin's rate.
    # At t = 203 s its window (193, 200] ∪ (200, 203] holds 14 + 2 = 16 legs, at 203.5 s
    # 13 + 2 = 15 against 20, and never 16 again (about 7 once the twin's have left).
    third = _legs((0.5, 200.25, 0.5), (201.5, 300.0, 1.5))
    assert recovery_time(third, TWIN, 100.0, W, Q, 300.0) is None
    # Level over [110, 203.5) of [110, 300).
    assert level_share(third, TWIN, 100.0, W, Q, 300.0) == pytest.approx(93.5 / 190.0)


def test_the_level_share_counts_every_level_stretch_after_the_first_window():
    # RUN against TWIN: not level from 110 s until the burst, level over [151.5, 160) (8.5 s)
    # and over [208, 300) (92 s), out of [110, 300).
    assert level_share(RUN, TWIN, 100.0, W, Q, 300.0) == pytest.approx(100.5 / 190.0)


def test_the_deficit_is_the_twins_round_trips_minus_the_runs_from_the_fault_on():
    # From 100 s (inclusive) the twin ends 401 legs, the run 1 + 16 + 200 = 217.
    assert round_trips_from(TWIN, 100.0) == 200.5
    assert round_trips_from(RUN, 100.0) == 108.5
    assert deficit(RUN, TWIN, 100.0) == 92.0
    # The two are the same before the fault: the same difference over the whole run.
    assert deficit(RUN, TWIN, 0.0) == 92.0
    assert deficit(TWIN, RUN, 100.0) == -92.0


def test_fault_metrics_compares_the_run_with_its_twin():
    fault = FaultParams(kind="kill-beacons", at=100.0, share=0.5, window=W, recover=Q)
    m = fault_metrics([fault], _log(RUN), 300.0, _log(TWIN))
    assert m["faults.0.kind"] == "kill-beacons" and m["faults.0.at"] == 100.0
    assert m["faults.0.rate_before"] == pytest.approx(1.0)  # 20 legs in (90, 100]
    assert m["faults.0.deficit"] == 92.0
    assert m["faults.0.deficit_share"] == pytest.approx(92.0 / 200.5)
    assert m["faults.0.recovery_s"] == pytest.approx(108.0)
    assert m["faults.0.recovered"] is True
    assert m["faults.0.level_share"] == pytest.approx(100.5 / 190.0)
    censored = fault_metrics([fault], _log(RUN[RUN <= 217.9]), 217.9, _log(TWIN[TWIN <= 217.9]))
    assert censored["faults.0.recovery_s"] is None and censored["faults.0.recovered"] is False
    # A twin without round trips after the fault: no share of them.
    dead = _log(_legs((0.5, 99.75, 0.5)))
    idle = fault_metrics([fault], dead, 300.0, dead)
    assert idle["faults.0.deficit"] == 0.0 and idle["faults.0.deficit_share"] is None
    assert idle["faults.0.recovery_s"] == W and idle["faults.0.recovered"] is True
    assert idle["faults.0.level_share"] == 1.0


def test_without_a_twin_the_twin_based_keys_are_null():
    fault = FaultParams(kind="kill-beacons", at=100.0, share=0.5, window=W, recover=Q)
    m = fault_metrics([fault], _log(RUN), 300.0, None)
    assert m["faults.0.rate_before"] == pytest.approx(1.0)
    for key in ("deficit", "deficit_share", "recovery_s", "recovered", "level_share"):
        assert m[f"faults.0.{key}"] is None, key


@pytest.mark.parametrize("seed", range(6))
def test_recovery_time_and_level_share_equal_a_brute_force_scan(seed):
    rng = np.random.default_rng(seed)
    at, w, q, horizon = 100.0, 12.0, 0.7, 300.0
    twin = np.sort(rng.uniform(0.0, horizon, 500))
    gap = rng.uniform(5, 60)
    run = np.concatenate(
        [twin[twin < at], np.sort(rng.uniform(at + gap, horizon, int(rng.integers(250, 420))))]
    )
    got = recovery_time(run, twin, at, w, q, horizon)
    # Oracle: being level on a fine grid of the times t ≥ at + w, counted directly; the
    # first grid time from which it holds to the end, if at least w before T.
    step = 0.01
    grid = np.arange(at + w, horizon, step)

    def counts(legs: np.ndarray) -> np.ndarray:
        return np.array([np.count_nonzero((legs > t - w) & (legs <= t)) for t in grid])

    level = counts(run) >= q * counts(twin)
    below = np.flatnonzero(~level)
    first = 0 if below.size == 0 else below[-1] + 1
    if first < grid.size and horizon - grid[first] >= w:
        assert got == pytest.approx(grid[first] - at, abs=1.5 * step)
    else:
        assert got is None
    share = level_share(run, twin, at, w, q, horizon)
    assert share == pytest.approx(level.mean(), abs=0.002)


def test_the_brute_force_cases_hold_both_outcomes():
    # The scan above is worth something only if it sees runs that recover and runs that do not.
    outcomes = set()
    for seed in range(6):
        rng = np.random.default_rng(seed)
        twin = np.sort(rng.uniform(0.0, 300.0, 500))
        gap = rng.uniform(5, 60)
        run = np.concatenate(
            [
                twin[twin < 100.0],
                np.sort(rng.uniform(100.0 + gap, 300.0, int(rng.integers(250, 420)))),
            ]
        )
        outcomes.add(recovery_time(run, twin, 100.0, 12.0, 0.7, 300.0) is None)
    assert outcomes == {True, False}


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
    # The twin, which keeps the old target, makes four legs after 50 s.
    twin = {
        "t": [0.0, 0.0, 40.0, 55.0, 58.0, 70.0, 80.0, 90.0],
        "robot": [0, 1, 0, 0, 1, 1, 0, 1],
        "from": [INACTIVE, INACTIVE, F1, F2, F1, F2, F1, F1],
        "to": [F1, F1, F2, F1, F2, F1, F2, F2],
    }
    for log in (twin, None):
        m = fault_metrics([fault], trips, 100.0, log)
        assert m["faults.0.kind"] == "move-target" and m["faults.0.at"] == 50.0
        assert m["faults.0.recovery_s"] == pytest.approx(25.0)
        assert m["faults.0.recovered"] is True
        # (20, 50] holds one leg: half a round trip in 30 s.
        assert m["faults.0.rate_before"] == pytest.approx(0.5 / 30.0)
    m = fault_metrics([fault], trips, 100.0, twin)
    # Legs from 50 s: the twin's at 55, 58, 70, 80 and 90; the run's at 55, 60 and 75.
    assert m["faults.0.deficit"] == 1.0
    assert m["faults.0.deficit_share"] == pytest.approx(1.0 / 2.5)
    assert fault_metrics([fault], trips, 100.0, None)["faults.0.deficit"] is None


def oracle_rates(log, horizon, window):
    """Round trips per second in each whole window (T − kW, T − (k − 1)W], counted one by one."""
    k = int(horizon // window)
    rates = []
    for j in range(k, 0, -1):
        a, b = horizon - j * window, horizon - (j - 1) * window
        legs = sum(1 for t, _, f, s in log if {f, s} == {F1, F2} and a < t <= b)
        rates.append(legs / 2 / window)
    return rates


def twin_log(rates_per_window, window):
    """A twin's trip log with the given number of legs evenly spread in each window."""
    log = [(0.0, 1, INACTIVE, F1)]
    state = F1
    for k, legs in enumerate(rates_per_window):
        for j in range(legs):
            new = F2 if state == F1 else F1
            log.append((k * window + (j + 1) * window / (legs + 1), 1, state, new))
            state = new
    return trip_log(log)


FAULTS = (FaultParams(kind="blackout", at=50.0), FaultParams(kind="failures", at=60.0, rate=0.1))


@pytest.mark.parametrize(
    ("legs", "collapsed"),
    [
        ([10, 20, 30, 16], False),  # 16 ≥ 0.5 · 30
        ([10, 20, 30, 14], True),  # 14 < 0.5 · 30
        ([10, 20, 30, 15], False),  # exactly the share: not below it
        ([30, 2, 2, 2], True),
        ([0, 0, 0, 0], False),
    ],
)
def test_a_twin_collapses_when_its_last_window_is_below_the_share_of_its_peak(legs, collapsed):
    assert COLLAPSE_SHARE == 0.5
    twin = twin_log(legs, 25.0)
    out = twin_collapse(FAULTS, twin, 100.0, 25.0)
    assert out == {"faults.0.twin_collapsed": collapsed, "faults.1.twin_collapsed": collapsed}


def test_no_twin_no_verdict():
    assert twin_collapse(FAULTS, None, 100.0, 25.0) == {
        "faults.0.twin_collapsed": None,
        "faults.1.twin_collapsed": None,
    }


def test_a_fault_run_says_whether_its_twin_collapsed():
    sc = scenario("paper-open", "swarm.n=50", "run.duration=90.0", "run.rate_window=20.0")
    faulty = dataclasses.replace(sc, faults=(FaultParams(kind="blackout", at=40.0, until=45.0),))
    res = simulate(faulty, seed=2)
    twin = simulate(sc, seed=2)  # the twin is the run without the fault, same seed
    log = [tuple(row) for row in twin.trips[["t", "robot", "from", "to"]].itertuples(index=False)]
    rates = oracle_rates(log, 90.0, 20.0)
    assert res.metrics["faults.0.twin_collapsed"] is (rates[-1] < COLLAPSE_SHARE * max(rates))
