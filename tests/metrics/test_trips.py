"""Measures of the trip log (``eventswarm/metrics/trips.py``): t_conv, round trips, forager time, navigation
delay, the trip rate per window and the stalled foragers.

The oracles count by hand, entry by entry, from the rules as docs/outputs.md states them,
without the vectorised code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import SCENARIOS, scenario, trip_log

from eventswarm.cli import main
from eventswarm.metrics.trips import (
    forager_time,
    navigation_delay,
    paper_navigation_delay,
    per_agent_navigation_delay,
    rate_summary,
    round_trips,
    stalled_foragers,
    t_conv,
    window_rates,
)
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.run import simulate


def _log(rows: list[tuple[float, int, int, int]]) -> tuple[np.ndarray, ...]:
    """The columns (t, robot, from, to) of a trip log given as rows."""
    return tuple(trip_log(rows).values())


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


#: (t, robot, from, to): robot 0 the initial beacon, robots 1 and 2 released at 0, robot 3
#: at 5 s and robot 4 at 45 s; robot 2 becomes a beacon at 8 s and forages again from 52 s.
LOG = [
    (0.0, 0, INACTIVE, BEACON),
    (0.0, 1, INACTIVE, F1),
    (0.0, 2, INACTIVE, F1),
    (5.0, 3, INACTIVE, F1),
    (8.0, 2, F1, BEACON),
    (20.0, 1, F1, F2),  # on the boundary of the windows (10, 20] and (20, 30]
    (25.0, 3, F1, F2),
    (30.0, 1, F2, F1),
    (31.0, 3, F2, F1),
    (39.0, 3, F1, F2),
    (40.0, 1, F1, F2),
    (45.0, 4, INACTIVE, F1),
    (52.0, 2, BEACON, F1),  # a retired beacon forages again
    (58.0, 1, F2, F1),
]


def oracle_rates(log, horizon, window):
    """Round trips per second in each whole window (T − kW, T − (k − 1)W], counted one by one."""
    k = int(horizon // window)
    rates = []
    for j in range(k, 0, -1):
        a, b = horizon - j * window, horizon - (j - 1) * window
        legs = sum(1 for t, _, f, s in log if {f, s} == {F1, F2} and a < t <= b)
        rates.append(legs / 2 / window)
    return rates


@pytest.mark.parametrize(("horizon", "window"), [(60.0, 10.0), (60.0, 20.0), (65.0, 20.0)])
def test_window_rates_count_the_leg_ends_of_each_window_ending_at_T(horizon, window):
    t, r, f, s = _log(LOG)
    ends, rates = window_rates(t, f, s, horizon, window)
    expected = oracle_rates(LOG, horizon, window)
    assert list(rates) == pytest.approx(expected, abs=1e-15)
    assert ends[-1] == horizon
    assert list(ends) == pytest.approx([horizon - window * j for j in range(len(ends) - 1, -1, -1)])


def test_rate_summary_is_the_last_window_and_the_largest():
    t, r, f, s = _log(LOG)
    # Windows of 20 s ending at 60: (0, 20]: 1 leg; (20, 40]: 5 legs; (40, 60]: 1 leg.
    final, peak = rate_summary(t, f, s, 60.0, 20.0)
    assert final == pytest.approx(0.5 / 20.0)
    assert peak == pytest.approx(2.5 / 20.0)


def test_a_horizon_shorter_than_the_window_is_one_window_from_zero():
    t, r, f, s = _log(LOG)
    final, peak = rate_summary(t, f, s, 30.0, 100.0)
    # (0, 30]: legs at 20, 25 and 30.
    assert final == peak == pytest.approx(1.5 / 30.0)


def oracle_stalled(log, horizon, window):
    last = {}
    for t, robot, _, to in log:
        last[robot] = (t, to)
    return sum(1 for t, to in last.values() if to in (F1, F2) and t < horizon - window)


@pytest.mark.parametrize("window", [5.0, 10.0, 15.0, 20.0, 30.0, 59.0, 100.0])
def test_stalled_foragers_are_those_whose_last_entry_is_older_than_the_window(window):
    t, r, f, s = _log(LOG)
    assert stalled_foragers(t, r, f, s, 60.0, window) == oracle_stalled(LOG, 60.0, window)


def test_stalled_foragers_by_hand():
    t, r, f, s = _log(LOG)
    # At T = 60 with W = 15: robot 0 is a beacon; robot 1 arrived at 58, robot 2 retired
    # at 52, robot 4 was released at 45 (all within 15 s); robot 3 last arrived at 39.
    assert stalled_foragers(t, r, f, s, 60.0, 15.0) == 1
    # W = 21: 39 is not older than 60 − 21 = 39 (strictly), so no one is stalled.
    assert stalled_foragers(t, r, f, s, 60.0, 21.0) == 0


def test_bad_windows_are_refused():
    t, r, f, s = _log(LOG)
    with pytest.raises(ValueError, match="must be > 0"):
        window_rates(t, f, s, 60.0, 0.0)
    with pytest.raises(ValueError, match="must be > 0"):
        window_rates(t, f, s, -1.0, 10.0)
    assert math.isfinite(rate_summary(t, f, s, 60.0, 7.0)[0])


def test_a_runs_keys_are_those_of_its_own_trip_log():
    sc = scenario(
        "paper-open",
        "swarm.n=50",
        "run.duration=90.0",
        "run.rate_window=20.0",
        "run.stall_window=25.0",
    )
    res = simulate(sc, seed=2)
    log = [tuple(row) for row in res.trips[["t", "robot", "from", "to"]].itertuples(index=False)]
    expected = oracle_rates(log, 90.0, 20.0)
    assert res.metrics["trips.rate_final"] == pytest.approx(expected[-1], abs=1e-15)
    assert res.metrics["trips.rate_peak"] == pytest.approx(max(expected), abs=1e-15)
    assert res.metrics["trips.rate_peak"] > 0
    assert res.metrics["foragers.stalled"] == oracle_stalled(log, 90.0, 25.0)


@pytest.mark.parametrize(
    "override",
    [
        "run.rate_window=0",
        "run.stall_window=-5",
        'algorithm.turn="flat"',
        'algorithm.arrival_velocity="back"',
    ],
)
def test_bad_values_of_the_new_keys_are_one_clear_line(capsys, override):
    with pytest.raises(SystemExit) as exc:
        main(["validate", str(SCENARIOS / "paper-open.toml"), "--set", override])
    _, err = capsys.readouterr()
    assert exc.value.code == 2
    key = override.split("=")[0]
    lines = [line for line in err.splitlines() if "error" in line.lower() or key in line]
    assert any(key in line for line in lines) and "Traceback" not in err
