"""The trip rate per window, the stalled foragers and the collapsed twin, on hand-made trip logs.

The oracles count by hand, entry by entry, from the rules as docs/outputs.md states them,
without the vectorised code under test.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from helpers import SCENARIOS, scenario

from eventswarm.cli import _twin_note, main
from eventswarm.config.params import FaultParams
from eventswarm.metrics.recovery import COLLAPSE_SHARE, twin_collapse
from eventswarm.metrics.trips import rate_summary, stalled_foragers, window_rates
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.run import simulate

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


def columns(log):
    return tuple(list(c) for c in zip(*log, strict=True))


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
    t, r, f, s = columns(LOG)
    ends, rates = window_rates(t, f, s, horizon, window)
    expected = oracle_rates(LOG, horizon, window)
    assert list(rates) == pytest.approx(expected, abs=1e-15)
    assert ends[-1] == horizon
    assert list(ends) == pytest.approx([horizon - window * j for j in range(len(ends) - 1, -1, -1)])


def test_rate_summary_is_the_last_window_and_the_largest():
    t, r, f, s = columns(LOG)
    # Windows of 20 s ending at 60: (0, 20]: 1 leg; (20, 40]: 5 legs; (40, 60]: 1 leg.
    final, peak = rate_summary(t, f, s, 60.0, 20.0)
    assert final == pytest.approx(0.5 / 20.0)
    assert peak == pytest.approx(2.5 / 20.0)


def test_a_horizon_shorter_than_the_window_is_one_window_from_zero():
    t, r, f, s = columns(LOG)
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
    t, r, f, s = columns(LOG)
    assert stalled_foragers(t, r, f, s, 60.0, window) == oracle_stalled(LOG, 60.0, window)


def test_stalled_foragers_by_hand():
    t, r, f, s = columns(LOG)
    # At T = 60 with W = 15: robot 0 is a beacon; robot 1 arrived at 58, robot 2 retired
    # at 52, robot 4 was released at 45 (all within 15 s); robot 3 last arrived at 39.
    assert stalled_foragers(t, r, f, s, 60.0, 15.0) == 1
    # W = 21: 39 is not older than 60 − 21 = 39 (strictly), so no one is stalled.
    assert stalled_foragers(t, r, f, s, 60.0, 21.0) == 0


def twin_log(rates_per_window, window):
    """A twin's trip log with the given number of legs evenly spread in each window."""
    log = [(0.0, 1, INACTIVE, F1)]
    state = F1
    for k, legs in enumerate(rates_per_window):
        for j in range(legs):
            new = F2 if state == F1 else F1
            log.append((k * window + (j + 1) * window / (legs + 1), 1, state, new))
            state = new
    return dict(zip(("t", "robot", "from", "to"), columns(log), strict=True))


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


def test_bad_windows_are_refused():
    t, r, f, s = columns(LOG)
    with pytest.raises(ValueError, match="must be > 0"):
        window_rates(t, f, s, 60.0, 0.0)
    with pytest.raises(ValueError, match="must be > 0"):
        window_rates(t, f, s, -1.0, 10.0)
    assert math.isfinite(rate_summary(t, f, s, 60.0, 7.0)[0])


# -- in a real run ---------------------------------------------------------------------------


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


def test_a_fault_run_says_whether_its_twin_collapsed():
    sc = scenario("paper-open", "swarm.n=50", "run.duration=90.0", "run.rate_window=20.0")
    faulty = dataclasses.replace(sc, faults=(FaultParams(kind="blackout", at=40.0, until=45.0),))
    res = simulate(faulty, seed=2)
    twin = simulate(sc, seed=2)  # the twin is the run without the fault, same seed
    log = [tuple(row) for row in twin.trips[["t", "robot", "from", "to"]].itertuples(index=False)]
    rates = oracle_rates(log, 90.0, 20.0)
    assert res.metrics["faults.0.twin_collapsed"] is (rates[-1] < COLLAPSE_SHARE * max(rates))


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


@pytest.mark.parametrize(
    ("flags", "warned"),
    [((False, False), False), ((False, True), True), ((None, None), False), ((True, True), True)],
)
def test_the_run_summary_warns_of_a_collapsed_twin(flags, warned):
    m = {f"faults.{i}.twin_collapsed": flag for i, flag in enumerate(flags)}
    lines = _twin_note(m, len(flags))
    assert bool(lines) is warned
    if warned:
        assert f"below {100 * COLLAPSE_SHARE:.0f} % of its peak" in lines[0]


def test_the_run_summary_prints_the_rates_and_the_stalled_foragers(capsys, tmp_path):
    args = ["run", str(SCENARIOS / "paper-open.toml"), "--no-progress", "--no-picture"]
    args += ["--set", "swarm.n=50", "--set", "run.duration=90.0", "--set", "run.rate_window=20.0"]
    with pytest.raises(SystemExit) as exc:
        main([*args, "--out", str(tmp_path / "r")])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert (
        f"trip rate {100 * m['trips.rate_final']:.1f} round trips per 100 s in the last 20 s "
        f"(peak {100 * m['trips.rate_peak']:.1f}) | {m['foragers.stalled']} of "
        f"{m['foragers.final']} foragers without an arrival in the last 100 s"
    ) in out
