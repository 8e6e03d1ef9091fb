"""Retiring, moving and reconfiguring beacons (``eventswarm/swarm/extensions.py``; Section VI of the
paper, and taken further): oracles and behaviour, and default runs unchanged."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers import ROOT, scenario

from eventswarm.metrics.beacons import idle_share, path_distance
from eventswarm.model.equations import (
    beacon_velocity,
    beacon_velocity_sum,
    dead_band,
    decayed_gain,
    may_become_beacon,
)
from eventswarm.model.states import BEACON, F1
from eventswarm.run import simulate
from eventswarm.studies.runs import expand, scenario_of
from eventswarm.studies.study import load_study
from eventswarm.swarm.env import SwarmEnv
from eventswarm.swarm.extensions import retire_due, weights_low

#: Two point robots on sync clocks, τ = 1 s: robot 0 is the initial beacon
#: (cycles at 0, 1, 2, ...), robot 1 a forager released at 0 (first cycle at 1).
PAIR = ("swarm.n=2", "clock.mode=sync", "motion.body=particle", "run.duration=40")


def _switches(result, robot):
    trips = result.trips[result.trips.robot == robot]
    return list(zip(trips.t.tolist(), trips["from"].tolist(), trips.to.tolist(), strict=True))


@pytest.mark.parametrize(("after", "first"), [(5.0, 5.0), (5.5, 6.0)])
def test_a_beacon_nobody_updates_retires_at_its_first_cycle_after_retire_after(after, first):
    # Nothing is delivered: robot 0 is never updated and retires at the first
    # cycle ≥ 0 + after; as a forager it hears no beacon at its next cycle and
    # becomes a beacon again, whose clock starts then.
    sc = scenario("paper-open", *PAIR, "radio.loss=1.0", f"extensions.retire_after={after}")
    res = simulate(sc, 0)
    again = first + 1.0
    second = again + math.ceil(after - 1e-9)
    log = _switches(res, 0)
    assert log[:5] == [
        (0.0, -1, BEACON),
        (first, BEACON, F1),
        (again, F1, BEACON),
        (second, BEACON, F1),
        (second + 1.0, F1, BEACON),
    ]
    n_retire = sum(1 for *_, old, new in [(0, *x[1:]) for x in log] if (old, new) == (BEACON, F1))
    assert res.metrics["beacons.retired"] == n_retire + sum(
        1 for _, old, new in _switches(res, 1) if (old, new) == (BEACON, F1)
    )
    kinds = res.beacons[res.beacons.robot == 0].kind.tolist()
    assert kinds[:4] == ["created", "retired", "created", "retired"]


def test_a_beacon_retires_exactly_retire_after_its_last_update():
    # A forager that barely moves stays in range of the beacon and updates it
    # every cycle; a blackout from t = 10 stops every packet. The last update
    # is the forager's packet sent at 9, read by the beacon at its cycle at 10:
    # it retires at 10 + 3 = 13, and not before.
    sc = scenario(
        "paper-open",
        *PAIR,
        "motion.v0=0.001",
        "extensions.retire_after=3.0",
        'faults=[{kind = "blackout", at = 10.0}]',
    )
    res = simulate(sc, 0)
    retire = [t for t, old, new in _switches(res, 0) if (old, new) == (BEACON, F1)]
    assert retire[0] == pytest.approx(13.0)


def test_updates_keep_a_beacon_from_retiring():
    sc = scenario("paper-open", *PAIR, "motion.v0=0.001", "extensions.retire_after=3.0")
    res = simulate(sc, 0)
    assert res.metrics["beacons.retired"] == 0
    assert _switches(res, 0) == [(0.0, -1, BEACON)]


def test_beacon_velocity_is_the_gain_times_the_bisector_of_the_normalised_guides():
    vx, vy = beacon_velocity((3.0, 0.0), (0.0, 0.5), 0.02, 1.0)
    assert (vx, vy) == pytest.approx((0.02, 0.02))
    # Opposite guides cancel; one zero guide leaves the other's direction.
    assert beacon_velocity((1.0, 0.0), (-2.0, 0.0), 0.05, 1.0) == pytest.approx((0.0, 0.0))
    assert beacon_velocity((0.0, 0.0), (0.0, -4.0), 0.05, 1.0) == pytest.approx((0.0, -0.05))
    # The cap keeps the direction.
    vx, vy = beacon_velocity((1.0, 0.0), (0.0, 1.0), 0.1, 0.05)
    assert math.hypot(vx, vy) == pytest.approx(0.05) and vx == pytest.approx(vy)


def _drive(sets, u, until):
    """Run two silent point robots; at t = 0.5 give robot 0 the guide vectors ``u``."""
    sc = scenario("paper-open", *PAIR, "radio.loss=1.0", *sets)
    world = SwarmEnv(sc, 0)
    world.run(until=0.5)
    start = world.motion.pos[0].copy()
    world.robots[0].u = list(u)
    track = []
    for k in range(1, round((until - 0.5) / 0.05) + 1):
        # track[k - 1]: after the motion steps before 0.5 + k·dt.
        world.run(until=round(0.5 + k * 0.05, 9))
        track.append(world.motion.pos[0].copy())
    return world, start, np.array(track)


@pytest.mark.parametrize(("gain", "vmax"), [(0.02, 0.05), (0.1, 0.05)])
def test_a_moving_beacon_moves_along_the_bisector_with_the_gain(gain, vmax):
    u = [(2.0, 0.0), (0.0, 0.3)]  # bisector (1, 1)/√2
    world, start, track = _drive(
        [f"extensions.move_gain={gain}", f"extensions.move_speed_max={vmax}"], u, 6.0
    )
    speed = min(gain * math.sqrt(2.0), vmax)
    # Every motion step after its cycle at 1.0 moves it by speed·dt along (1, 1)/√2.
    steps = np.diff(np.vstack([start, track]), axis=0)
    moving = np.flatnonzero(np.hypot(*steps.T) > 0.0)
    assert 99 <= moving.size <= 101 and moving[-1] == len(steps) - 1
    assert steps[moving] == pytest.approx(
        np.tile(speed * 0.05 / math.sqrt(2.0), (moving.size, 2)), abs=1e-12
    )
    rows = world.recorder.beacons()
    mine = rows[(rows["robot"] == 0) & (rows["kind"] == "moved")]
    moves = list(zip(mine["t"], mine["x"], mine["y"], strict=True))
    # Logged at its cycles, where it is then (the position of the motion step before).
    assert [t for t, _, _ in moves] == pytest.approx([2.0, 3.0, 4.0, 5.0])
    for t, x, y in moves:
        assert (x, y) == pytest.approx(tuple(track[round((t - 0.5) / 0.05) - 1]), abs=1e-12)
    world.finish()
    assert world.recorder.beacons()["kind"].iloc[-1] == "moved"
    assert world.extensions.moved_distance == pytest.approx(
        np.hypot(*(world.motion.pos[0] - start)), abs=1e-12
    )


def test_a_moving_beacon_stays_in_free_space_against_a_wall():
    # Pushed towards the bottom wall for 40 s at 0.05 m/s (2 m; the nest
    # centre is 1.25 m from the wall): it stops there.
    world, _, track = _drive(["extensions.move_gain=0.05"], [(0.0, -1.0), (0.0, -1.0)], 40.0)
    assert world.arena.contains(track).all()
    assert track[-1, 1] < 0.05


@pytest.mark.parametrize(("body", "seed"), [("particle", 0), ("particle", 1), ("disc", 0)])
def test_moving_beacons_in_a_swarm_never_leave_free_space(body, seed):
    sc = scenario(
        "paper-obstacle",
        f"motion.body={body}",
        "swarm.n=60",
        "run.duration=100",
        "run.snapshot_every=1.0",
        "extensions.move_gain=0.05",
        "extensions.retire_after=20",
    )
    res = simulate(sc, seed)
    assert res.metrics["beacons.moved_distance"] > 0.0
    snaps = res.snapshots
    world = SwarmEnv(sc, seed)
    clearance = world.motion.radius
    for pos, state in zip(snaps["pos"], snaps["state"], strict=True):
        assert world.arena.contains(pos[state == BEACON], clearance).all()
        if body == "disc":
            live = pos[state >= 0]
            gaps = np.hypot(*(live[:, None, :] - live[None, :, :]).transpose(2, 0, 1))
            assert gaps[np.triu_indices(len(live), 1)].min() >= sc.motion.diameter * (1 - 1e-6)
    moved = res.beacons[res.beacons.kind == "moved"]
    assert world.arena.contains(moved[["x", "y"]].to_numpy(), clearance).all()


def test_default_runs_are_unchanged():
    """Extensions off and no faults: every metric of recorded runs.

    The runs were recorded from the code before the extensions, and recorded
    again when the robot event was compiled, which draws its random numbers in
    another order (docs/performance.md), when the forager cycle took
    Algorithm 2's order (docs/model.md §4.1), and when the social entropy's
    sum stopped depending on the host's BLAS kernel (its last bits;
    docs/model.md §5).
    """
    for case in json.loads((ROOT / "tests" / "data" / "baseline_metrics.json").read_text()):
        res = simulate(scenario(case["scenario"], *case["set"]), case["seed"])
        got = {k: v for k, v in res.metrics.items() if k in case["metrics"]}
        assert got == case["metrics"], case["scenario"]
        assert res.metrics["beacons.retired"] == 0 and res.metrics["beacons.moved_distance"] == 0.0


def test_the_shipped_extension_studies_hold_the_variants_their_analysis_compares():
    # analysis/extensions_study.py compares every variant with static beacons, seed by seed, in
    # each arena, and the faults with a control without one at the same time.
    runs, _ = expand(load_study(ROOT / "scenarios" / "extensions-study.toml"))
    seeds = {r.seed for r in runs}
    for arena in ("paper-open", "paper-obstacle"):
        variants = {
            (r.config["extensions"]["retire_after"], r.config["extensions"]["move_gain"])
            for r in runs
            if r.point["scenario"] == arena
        }
        assert {(math.inf, 0.0), (60.0, 0.0), (math.inf, 0.05), (60.0, 0.05)} <= variants
        for retire, gain in variants:
            assert {
                r.seed
                for r in runs
                if r.point["scenario"] == arena
                and (r.config["extensions"]["retire_after"], r.config["extensions"]["move_gain"])
                == (retire, gain)
            } == seeds
    faults, _ = expand(load_study(ROOT / "scenarios" / "faults-study.toml"))
    kinds = [tuple(f["kind"] for f in r.config.get("faults", [])) for r in faults]
    assert () in kinds and ("kill-beacons",) in kinds
    assert len({f["at"] for r in faults for f in r.config.get("faults", [])}) == 1
    for r in runs + faults:
        sc = scenario_of(r)
        assert sc.swarm.n == 101 and sc.motion.body == "particle" and sc.run.duration == 400.0
    sc = scenario("particle-moving-beacons")
    assert sc.swarm.n == 101 and sc.motion.body == "particle" and sc.extensions.move_gain > 0


def test_forager_time_counts_retired_beacons_and_stops_at_a_failure():
    sc = scenario(
        "paper-open",
        "motion.body=particle",
        "swarm.n=40",
        "run.duration=150",
        "extensions.retire_after=15",
        'faults=[{kind = "failures", at = 60.0, rate = 0.01}]',
    )
    res = simulate(sc, 0)
    m, trips = res.metrics, res.trips
    assert m["beacons.retired"] > 0 and (trips.to == -1).any()
    # Oracle: walk each robot's log, adding the time spent in F1 or F2 inside [t_conv, T].
    t0, t1 = m["t_conv"], 150.0
    total = 0.0
    for _, log in trips.groupby("robot"):
        times, states = log.t.tolist() + [t1], log.to.tolist()
        for a, b, s in zip(times[:-1], times[1:], states, strict=True):
            if s in (1, 2):
                total += max(0.0, min(b, t1) - max(a, t0))
    assert m["navigation_delay.foragers"] * m["round_trips"] == pytest.approx(total, rel=1e-9)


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
