"""Retiring and moving beacons (Section VI of the paper), and default runs unchanged."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers import ROOT, scenario

from eventswarm.model.equations import beacon_velocity
from eventswarm.model.states import BEACON, F1
from eventswarm.run import simulate
from eventswarm.studies.study import expand, load_study, scenario_of
from eventswarm.swarm.env import SwarmEnv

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
