"""Rules for beacons that reconfigure (Section VI taken further): oracles and behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import ROOT, scenario

from eventswarm.metrics.beacons import idle_share, path_distance
from eventswarm.model.equations import (
    beacon_velocity_sum,
    dead_band,
    decayed_gain,
    may_become_beacon,
)
from eventswarm.model.states import BEACON, F1
from eventswarm.run import simulate
from eventswarm.studies.study import expand, load_study, scenario_of
from eventswarm.swarm.env import SwarmEnv
from eventswarm.swarm.extensions import retire_due, weights_low

#: Two point robots on sync clocks, τ = 1 s: robot 0 is the initial beacon
#: (cycles at 0, 1, 2, ...), robot 1 a forager released at 0 (first cycle at 1).
PAIR = ("swarm.n=2", "clock.mode=sync", "motion.body=particle", "run.duration=40")


def _switches(result, robot):
    trips = result.trips[result.trips.robot == robot]
    return list(zip(trips.t.tolist(), trips["from"].tolist(), trips.to.tolist(), strict=True))


# -- the rules, by hand ---------------------------------------------------------------------


def test_the_sum_rule_is_the_gain_times_the_sum_of_the_guides():
    # k(u¹ + u²) = 0.5 · ((0.2, 0) + (−0.1, 0.1)) = (0.05, 0.05).
    assert beacon_velocity_sum((0.2, 0.0), (-0.1, 0.1), 0.5, 1.0) == pytest.approx((0.05, 0.05))
    # Straight through-traffic cancels; a lone guide gives its own direction, scaled by k.
    assert beacon_velocity_sum((0.2, 0.1), (-0.2, -0.1), 3.0, 1.0) == pytest.approx((0.0, 0.0))
    assert beacon_velocity_sum((0.0, 0.0), (0.0, -0.02), 0.5, 1.0) == pytest.approx((0.0, -0.01))
    # Unlike the bisector, the speed grows with the evidence: twice the guides, twice the speed.
    assert beacon_velocity_sum((0.04, 0.0), (0.0, 0.0), 0.5, 1.0) == pytest.approx((0.02, 0.0))
    # The cap keeps the direction: (3, 4)·0.1 = (0.3, 0.4), speed 0.5, capped to 0.05.
    assert beacon_velocity_sum((3.0, 0.0), (0.0, 4.0), 0.1, 0.05) == pytest.approx((0.03, 0.04))


def test_the_dead_band_stops_what_is_slower_than_it():
    v = (0.003, 0.004)  # speed 0.005
    assert dead_band(v, 0.006) == (0.0, 0.0)
    assert dead_band(v, 0.005) == v  # not below the band: it moves
    assert dead_band(v, 0.0) == v


def test_the_gain_decays_exponentially_with_the_age_of_the_beacon():
    assert decayed_gain(0.05, 10.0, 10.0) == pytest.approx(0.05 / math.e)
    assert decayed_gain(0.05, 20.0, 10.0) == pytest.approx(0.05 / math.e**2)
    assert decayed_gain(0.05, 0.0, 10.0) == 0.05
    assert decayed_gain(0.05, 1e6, math.inf) == 0.05


def test_the_hold_keeps_a_forager_from_becoming_a_beacon_until_it_ends():
    assert not may_become_beacon(4.9, 5.0)
    assert may_become_beacon(5.0, 5.0)
    assert may_become_beacon(0.0, -math.inf)


def test_the_retirement_conditions():
    assert retire_due(25.0, 5.0, 20.0) and not retire_due(24.5, 5.0, 20.0)
    assert weights_low(0.01, 0.04, 0.05) and not weights_low(0.01, 0.05, 0.05)


def test_the_measures_of_where_the_beacons_are():
    # paper-open: the path runs along y = 1.25; extended to the centres it spans x ∈ [0.45, 2.55].
    polyline = np.array([[0.75, 1.25], [2.25, 1.25]])
    cs, ct = np.array([0.45, 1.25]), np.array([2.55, 1.25])
    beacons = np.array([[1.5, 1.75], [0.2, 1.25], [2.0, 1.25]])
    # Distances 0.5, 0.25 (to the nest's centre, not 0.55 to the nest's boundary), 0.
    assert path_distance(beacons, cs, polyline, ct) == pytest.approx(0.25)
    assert path_distance(np.zeros((0, 2)), cs, polyline, ct) is None
    # Idle: last visited before the window's start (or never); a visit at the start counts.
    assert idle_share(np.array([-np.inf, 5.0, 10.0, 12.0]), 10.0) == pytest.approx(0.5)
    assert idle_share(np.zeros(0), 10.0) is None


# -- the rules in runs ----------------------------------------------------------------------


@pytest.mark.parametrize(("hold", "again"), [(0.0, 6.0), (3.5, 9.0)])
def test_a_retired_beacon_under_a_hold_becomes_a_beacon_again_only_after_it(hold, again):
    # Nothing is delivered: robot 0 retires at 5 and hears no beacon at any later cycle. Without a
    # hold it is a beacon again at its next cycle (6); with a hold of 3.5 s, at its first cycle
    # at or after 8.5.
    sc = scenario(
        "paper-open",
        *PAIR,
        "radio.loss=1.0",
        "extensions.retire_after=5",
        f"extensions.retire_hold={hold}",
    )
    res = simulate(sc, 0)
    log = _switches(res, 0)
    assert log[:3] == [(0.0, -1, BEACON), (5.0, BEACON, F1), (again, F1, BEACON)]
    # beacons.rebeaconed counts the retirements after which the robot became a beacon again.
    again_count = 0
    for robot in (0, 1):
        moves = [(old, new) for _, old, new in _switches(res, robot)]
        for k, (old, new) in enumerate(moves):
            if (old, new) == (BEACON, F1) and (F1, BEACON) in moves[k + 1 :]:
                again_count += 1
    assert again_count >= 4
    assert res.metrics["beacons.rebeaconed"] == again_count


def test_under_a_hold_the_retired_robot_forages_and_explores():
    # A hold longer than the run: the retired robot stays a forager and moves.
    sc = scenario(
        "paper-open",
        *PAIR,
        "radio.loss=1.0",
        "extensions.retire_after=5",
        "extensions.retire_hold=50",
    )
    world = SwarmEnv(sc, 0)
    world.run(until=5.5)
    x0 = world.motion.pos[0].copy()
    world.run(until=12.0)
    assert world.robots[0].state == F1
    assert np.hypot(*(world.motion.pos[0] - x0)) > 0.5
    assert world.extensions.rebeaconed == 0


@pytest.mark.parametrize(("threshold", "retires"), [(0.5, True), (0.05, False)])
def test_the_weight_rule_retires_a_beacon_whose_weights_stay_low(threshold, retires):
    # A forager that barely moves, in the nest: the beacon is updated every cycle and its ω^{F₁}
    # grows as 1 − 0.99^k (Δ = γ = 1): above 0.05 after 6 updates, below 0.5 for 68.
    sc = scenario(
        "paper-open",
        *PAIR,
        "motion.v0=0.001",
        "extensions.retire_after=20",
        'extensions.retire_rule="weight"',
        f"extensions.retire_weight={threshold}",
    )
    res = simulate(sc, 0)
    retire = [t for t, old, new in _switches(res, 0) if (old, new) == (BEACON, F1)]
    if retires:
        assert retire[0] == pytest.approx(20.0)
    else:
        assert retire == []


def _beacon_with_guides(sets, u, t=0.5):
    sc = scenario("paper-open", *PAIR, "radio.loss=1.0", *sets)
    world = SwarmEnv(sc, 0)
    world.run(until=t)
    world.robots[0].u = list(u)
    return world


def test_a_beacon_moves_at_the_sum_rule_velocity():
    u = [(0.2, 0.0), (0.0, 0.1)]  # k(u¹ + u²) = (0.02, 0.01)
    world = _beacon_with_guides(['extensions.move_rule="sum"', "extensions.move_gain=0.1"], u)
    world.run(until=1.025)  # its cycle at 1.0 sets the velocity; one motion step follows
    x0 = world.motion.pos[0].copy()
    world.run(until=2.025)  # 20 motion steps at (0.02, 0.01) m/s
    assert world.motion.pos[0] - x0 == pytest.approx([0.02, 0.01], abs=1e-9)


@pytest.mark.parametrize(
    ("sets", "u", "want"),
    [
        # One zero guide: the bisector moves along the other, unless both are required.
        (["extensions.move_gain=0.05"], [(1.0, 0.0), (0.0, 0.0)], (0.05, 0.0)),
        (
            ["extensions.move_gain=0.05", "extensions.move_both=true"],
            [(1.0, 0.0), (0.0, 0.0)],
            (0.0, 0.0),
        ),
        # No forager update since it became a beacon at 0: stale after 0.5 s.
        (
            ["extensions.move_gain=0.05", "extensions.move_stale=0.5"],
            [(1.0, 0.0), (0.0, 1.0)],
            (0.0, 0.0),
        ),
        # |k(u¹ + u²)| = 0.1·0.1 = 0.01 < 0.02: in the dead band.
        (
            [
                'extensions.move_rule="sum"',
                "extensions.move_gain=0.1",
                "extensions.move_dead_band=0.02",
            ],
            [(0.1, 0.0), (0.0, 0.0)],
            (0.0, 0.0),
        ),
        # Aged 2 s at its cycle at 2 (a beacon from 0): k·e^{−2/2} along (1, 1)/√2·√2.
        (
            ["extensions.move_gain=0.02", "extensions.move_decay=2.0"],
            [(1.0, 0.0), (0.0, 1.0)],
            (0.02 / math.e, 0.02 / math.e),
        ),
    ],
)
def test_what_keeps_a_moving_beacon_still_or_slows_it(sets, u, want):
    world = _beacon_with_guides(sets, u)
    assert world.extensions.velocity(world.robots[0], 2.0) == pytest.approx(want)


def test_the_shipped_scenario_is_the_study_row_it_was_chosen_from():
    runs, _ = expand(load_study(ROOT / "scenarios" / "reconfiguring-study.toml"))
    shipped = scenario("reconfiguring-beacons")
    rows = [
        scenario_of(r)
        for r in runs
        if r.grid == "retire idle 20 s, hold 100 s"
        and r.point["scenario"] == "paper-obstacle"
        and r.point["motion.body"] == "particle"
    ]
    assert rows
    for sc in rows:
        for part in ("run", "swarm", "algorithm", "clock", "radio", "motion", "arena", "nest"):
            assert getattr(sc, part) == getattr(shipped, part), part
        assert sc.target == shipped.target and sc.extensions == shipped.extensions
    labels = {r.grid for r in runs}
    assert "static" in labels and sum(lab.startswith("prototype") for lab in labels) >= 3


@pytest.mark.slow
def test_the_shipped_rule_uses_fewer_beacons_than_static_ones_and_frees_them():
    ratios = []
    for seed in (20, 21, 22):
        shipped = simulate(scenario("reconfiguring-beacons"), seed).metrics
        static = simulate(
            scenario("reconfiguring-beacons", "extensions.retire_after=inf"), seed
        ).metrics
        ratios.append(shipped["beacons.final"] / static["beacons.final"])
        assert shipped["beacons.rebeaconed"] <= 0.2 * shipped["beacons.retired"]
        assert shipped["beacons.idle_share"] <= static["beacons.idle_share"]
    assert np.median(ratios) <= 0.85


@pytest.mark.parametrize(("W", "seed"), [(2.0, 4), (3.0, 5), (12.0, 4)])
def test_idle_share_is_what_the_snapshots_show(W, seed):
    """beacons.idle_share against the snapshots taken at the same instants, one τ apart.

    With a snapshot every τ = 1 s, the beacons at T that had no forager within δ at any
    snapshot of [T − W, T) while they were beacons are the idle ones (computed here with
    plain distances, not a k-d tree). Short windows make every look count.
    """
    sc = scenario(
        "paper-obstacle",
        "swarm.n=60",
        "run.duration=80",
        "run.snapshot_every=1.0",
        f"run.idle_window={W}",
        'motion.body="particle"',
    )
    r = simulate(sc, seed)
    snaps = r.snapshots
    t, state, pos = snaps["t"], snaps["state"], snaps["pos"]
    final = np.flatnonzero(state[-1] == BEACON)
    seen = np.zeros(len(state[-1]), dtype=bool)
    for k in np.flatnonzero((t >= 80.0 - W - 1e-9) & (t < 80.0 - 1e-9)):
        foragers = pos[k][(state[k] == 1) | (state[k] == 2)]
        for b in np.flatnonzero(state[k] == BEACON):
            if len(foragers) and np.hypot(*(foragers - pos[k][b]).T).min() <= sc.radio.range:
                seen[b] = True
    expected = float(np.mean(~seen[final]))
    assert 0.0 < expected < 1.0, expected  # the run has idle and visited beacons both
    assert r.metrics["beacons.idle_share"] == pytest.approx(expected, abs=1e-12)
