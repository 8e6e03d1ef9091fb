"""Faults: each happens at its time and nothing of it shows before; bad fault tables are refused."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from helpers import SCENARIOS, scenario

from eventswarm import run as run_module
from eventswarm.cli import main
from eventswarm.config.scenario import ScenarioError
from eventswarm.metrics.recovery import leg_times, recovery_time
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.run import simulate
from eventswarm.swarm.env import SwarmEnv

BASE = (
    "motion.body=particle",
    "swarm.n=40",
    "run.duration=80",
    "run.sample_every=1.0",
    "run.snapshot_every=2.0",
)
AT = 40.0
FAULTS = {
    "kill-beacons": f'{{kind = "kill-beacons", at = {AT}, share = 0.5}}',
    "kill-region": f'{{kind = "kill-beacons", at = {AT}, polygon = [[0.0, 0.0], [1.5, 0.0], [1.5, 2.5], [0.0, 2.5]]}}',
    "failures": f'{{kind = "failures", at = {AT}, until = 60.0, rate = 0.02}}',
    "blackout": f'{{kind = "blackout", at = {AT}, until = 45.0}}',
    "blackout-region": f'{{kind = "blackout", at = {AT}, polygon = [[1.0, 0.0], [2.0, 0.0], [2.0, 2.5], [1.0, 2.5]]}}',
    "move-target": f'{{kind = "move-target", at = {AT}, center = [2.5, 0.5], radius = 0.25}}',
}


def _run(fault: str | None, seed: int = 0, *extra: str):
    sets = [*BASE, *extra] + ([f"faults=[{fault}]"] if fault else [])
    return simulate(scenario("paper-open", *sets), seed)


@pytest.fixture(scope="module")
def plain():
    return {seed: _run(None, seed) for seed in (0, 1)}


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("name", sorted(FAULTS))
def test_a_run_with_a_fault_equals_the_run_without_it_up_to_the_fault(plain, name, seed):
    ref, res = plain[seed], _run(FAULTS[name], seed)
    before = lambda df: df[df.t < AT].reset_index(drop=True)  # noqa: E731
    pd.testing.assert_frame_equal(before(res.trips), before(ref.trips))
    pd.testing.assert_frame_equal(before(res.timeseries), before(ref.timeseries))
    k = int(np.searchsorted(ref.snapshots["t"], AT))
    for key in ("pos", "state", "weights", "guides"):
        np.testing.assert_array_equal(res.snapshots[key][:k], ref.snapshots[key][:k])
    # ... and the fault does show after it.
    assert not res.trips.equals(ref.trips) or not res.timeseries.equals(ref.timeseries)
    assert res.metrics["faults.0.kind"] == FAULTS[name].split('"')[1]
    assert res.metrics["faults.0.at"] == AT


def test_kill_beacons_stops_that_share_of_the_beacons_at_its_time(plain):
    res = _run(FAULTS["kill-beacons"])
    before = plain[0].trips
    alive = before[before.t <= AT]
    # Beacons at AT: robots whose last switch by then made them beacons.
    last = alive.groupby("robot").to.last()
    n_beacons = int((last == BEACON).sum())
    killed = res.beacons[res.beacons.kind == "killed"]
    assert (killed.t == AT).all() and len(killed) == round(0.5 * n_beacons)
    assert set(killed.robot) <= set(last[last == BEACON].index)
    dead = res.trips[res.trips.to == INACTIVE]
    assert sorted(dead.robot) == sorted(killed.robot) and (dead.t == AT).all()
    # A stopped robot never acts again, sends nothing and is nobody's receiver.
    assert not res.trips[(res.trips.t > AT) & res.trips.robot.isin(killed.robot)].size
    links = _run(FAULTS["kill-beacons"], 0, "run.log_links=true").links
    after = links[links.t > AT]
    assert (
        len(after)
        and not (after.sender.isin(killed.robot) | after.receiver.isin(killed.robot)).any()
    )


def test_kill_region_stops_exactly_the_beacons_inside_it():
    sc = scenario("paper-open", *BASE, f"faults=[{FAULTS['kill-region']}]")
    world = SwarmEnv(sc, 0)
    world.run(until=AT)
    beacons = [r.i for r in world.robots if r.alive and r.state == BEACON]
    inside = {i for i in beacons if world.motion.pos[i, 0] <= 1.5}
    world.run(until=AT + 0.01)
    assert {r.i for r in world.robots if not r.alive and r.state == INACTIVE} == inside
    assert inside and len(inside) < len(beacons)


def test_failures_happen_only_in_their_window():
    res = _run(FAULTS["failures"])
    dead = res.trips[res.trips.to == INACTIVE]
    assert len(dead) > 0 and dead.t.between(AT, 60.0, inclusive="left").all()


@pytest.mark.slow
def test_failures_come_at_the_rate_per_working_robot():
    # Every robot is released by 16 s; from 20 to 60 s each fails at 0.01 /s:
    # the number of survivors is binomial(40, e^{-0.4}). Over 12 seeds the
    # mean of 12·40 Bernoulli draws has std ≈ 0.022; tolerance 4 std.
    fault = '{kind = "failures", at = 20.0, until = 60.0, rate = 0.01}'
    survived = []
    for seed in range(12):
        res = _run(fault, seed, "run.duration=60")
        survived.append(1.0 - (res.trips.to == INACTIVE).sum() / 40.0)
    assert np.mean(survived) == pytest.approx(np.exp(-0.4), abs=4 * 0.022)


def test_a_blackout_delivers_nothing_in_its_window():
    res = _run(FAULTS["blackout"], 0, "run.log_links=true")
    links = res.links
    window = links[(links.t >= AT) & (links.t < 45.0)]
    assert len(window) > 0 and (window.cause == "lost").all()
    assert not (links[links.t < AT].cause == "lost").any()
    assert (links[links.t >= 45.0].cause == "delivered").any()


def test_a_regional_blackout_stops_exactly_the_receptions_with_an_end_inside_it():
    # Static robots do not move, so where each one is when it sends is known.
    region = "[[1.0, 0.0], [2.0, 0.0], [2.0, 2.5], [1.0, 2.5]]"
    fault = f'{{kind = "blackout", at = 3.0, until = 6.0, polygon = {region}}}'
    sc = scenario(
        "paper-open",
        "policy=static",
        "swarm.n=40",
        "run.duration=8",
        "run.log_links=true",
        "algorithm.max_signals=0",
        f"faults=[{fault}]",
    )
    res = simulate(sc, 0)
    x = res.snapshots["pos"][0][:, 0]
    inside = (x >= 1.0) & (x <= 2.0)
    links = res.links
    hit = inside[links.sender.to_numpy()] | inside[links.receiver.to_numpy()]
    during = ((links.t >= 3.0) & (links.t < 6.0)).to_numpy()
    lost = (links.cause == "lost").to_numpy()
    assert hit[during].any() and (~hit[during]).any()
    assert np.array_equal(lost, during & hit)


def test_a_moved_target_is_the_one_the_robots_test_from_its_time():
    sc = scenario("paper-open", *BASE, f"faults=[{FAULTS['move-target']}]")
    world = SwarmEnv(sc, 0)
    old, new = tuple(sc.target.center), (2.5, 0.5)
    world.run(until=AT)
    assert world.in_target(*old) and not world.in_target(*new)
    world.run(until=AT + 0.01)
    assert world.in_target(*new) and not world.in_target(*old)
    assert world.in_target(2.5, 0.74) and not world.in_target(2.5, 0.76)


@pytest.mark.parametrize(
    ("fault", "key"),
    [
        ('{kind = "meltdown", at = 1.0}', "faults[0].kind"),
        ('{kind = "blackout", at = 500.0}', "faults[0].at"),
        ('{kind = "blackout", at = -1.0}', "faults[0].at"),
        ('{kind = "blackout", at = 5.0, until = 4.0}', "faults[0].until"),
        ('{kind = "blackout", at = 5.0, until = 900.0}', "faults[0].until"),
        ('{kind = "kill-beacons", at = 5.0, share = 1.5}', "faults[0].share"),
        ('{kind = "kill-beacons", at = 5.0}', "faults[0].share"),
        ('{kind = "kill-beacons", at = 5.0, polygon = [[0, 0], [4, 0], [4, 1]]}', "faults[0]"),
        ('{kind = "kill-beacons", at = 5.0, polygon = [[0, 0], [1, 0]]}', "faults[0].polygon"),
        ('{kind = "failures", at = 5.0}', "faults[0].rate"),
        ('{kind = "blackout", at = 5.0, rate = 0.1}', "faults[0].rate"),
        ('{kind = "move-target", at = 5.0}', "faults[0].center"),
        ('{kind = "move-target", at = 5.0, center = [2.9, 1.0]}', "faults[0].center"),
        ('{kind = "move-target", at = 5.0, center = [0.6, 1.25]}', "faults[0].center"),
        ('{kind = "blackout", at = 5.0, recover = 0.0}', "faults[0].recover"),
        ('{kind = "blackout"}', "faults[0].at"),
        ('{kind = "blackout", at = 5.0, when = 3}', "faults[0].when"),
    ],
)
def test_bad_fault_tables_are_refused_with_a_one_line_error_naming_the_key(capsys, fault, key):
    with pytest.raises(ScenarioError) as exc:
        scenario("paper-open", f"faults=[{fault}]")
    assert key in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(SystemExit) as stop:
        main(["validate", str(SCENARIOS / "paper-open.toml"), "--set", f"faults=[{fault}]"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and "Traceback" not in err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and errors[0].startswith("eventswarm: error: ") and key in errors[0]


@pytest.mark.parametrize(
    ("ext", "key"),
    [
        ("retire_after=0", "extensions.retire_after"),
        ("move_gain=-1", "extensions.move_gain"),
        ("move_speed_max=0", "extensions.move_speed_max"),
    ],
)
def test_bad_extension_values_are_refused(ext, key):
    with pytest.raises(ScenarioError, match=f"^{key}"):
        scenario("paper-open", f"extensions.{ext}")


def _round_trips_from(trips: pd.DataFrame, at: float) -> float:
    """Half the F₁ ↔ F₂ switches at t ≥ at, counted here from the trip log itself."""
    after = trips[trips.t >= at]
    legs = ((after["from"] == F1) & (after.to == F2)) | ((after["from"] == F2) & (after.to == F1))
    return int(legs.sum()) / 2.0


def test_a_fault_run_is_measured_against_the_same_seed_without_it(plain, monkeypatch):
    res = _run(FAULTS["kill-beacons"], 1)
    twin = plain[1]  # the same scenario and seed, without the fault
    lost = _round_trips_from(twin.trips, AT) - _round_trips_from(res.trips, AT)
    assert lost > 0
    m = res.metrics
    assert m["faults.0.deficit"] == lost
    assert m["faults.0.deficit_share"] == pytest.approx(lost / _round_trips_from(twin.trips, AT))
    legs = [leg_times(r.trips.t, r.trips["from"], r.trips.to) for r in (res, twin)]
    assert m["faults.0.recovery_s"] == recovery_time(*legs, AT, 30.0, 0.8, 80.0)
    assert m["faults.0.recovered"] is (m["faults.0.recovery_s"] is not None)
    # run.fault_twin = false builds one environment, not two, and changes only the
    # measures against the twin.
    built = []
    real = run_module.SwarmEnv

    def counted(*args, **kwargs):
        built.append(args[0].faults)
        return real(*args, **kwargs)

    monkeypatch.setattr(run_module, "SwarmEnv", counted)
    alone = _run(FAULTS["kill-beacons"], 1, "run.fault_twin=false")
    assert len(built) == 1 and built[0]
    twin_keys = {
        f"faults.0.{k}"
        for k in (
            "deficit",
            "deficit_share",
            "recovery_s",
            "recovered",
            "twin_collapsed",
            "level_share",
        )
    }
    assert all(alone.metrics[k] is None for k in twin_keys)
    same = lambda r: {k: v for k, v in r.metrics.items() if k not in twin_keys | {"sim.wall_s"}}  # noqa: E731
    assert same(alone) == same(res)
    pd.testing.assert_frame_equal(alone.trips, res.trips)
    pd.testing.assert_frame_equal(alone.timeseries, res.timeseries)
