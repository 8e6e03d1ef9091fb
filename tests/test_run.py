"""Whole runs: determinism, the trip log and its metrics, clocks, release, outputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from helpers import scenario

from eventswarm.api import read_run, simulate, write_run
from eventswarm.config.metric_keys import METRIC_KEYS
from eventswarm.metrics import entropy as entropy_metrics
from eventswarm.metrics import trips as metrics
from eventswarm.model.states import BEACON, F1, F2, INACTIVE


def _same(a, b) -> None:
    """Assert two run results are identical, trace by trace (wall time aside)."""
    ma = {k: v for k, v in a.metrics.items() if k != "sim.wall_s"}
    mb = {k: v for k, v in b.metrics.items() if k != "sim.wall_s"}
    assert ma == mb
    pd.testing.assert_frame_equal(a.trips, b.trips)
    pd.testing.assert_frame_equal(a.timeseries, b.timeseries)
    pd.testing.assert_frame_equal(a.robots, b.robots)
    assert a.snapshots.keys() == b.snapshots.keys()
    for key in a.snapshots:
        np.testing.assert_array_equal(a.snapshots[key], b.snapshots[key])


def test_twin_runs_are_identical(small_obstacle):
    _same(simulate(small_obstacle, 7), simulate(small_obstacle, 7))


def test_twin_runs_identical_with_a_lossy_colliding_channel():
    sc = scenario(
        "paper-obstacle",
        "swarm.n=30",
        "run.duration=40.0",
        "radio.loss=0.2",
        "radio.airtime=0.01",
        "radio.collisions=true",
        "run.log_links=true",
    )
    a, b = simulate(sc, 3), simulate(sc, 3)
    _same(a, b)
    pd.testing.assert_frame_equal(a.links, b.links)


def test_seeds_differ(small_obstacle):
    a, b = simulate(small_obstacle, 1), simulate(small_obstacle, 2)
    assert not a.trips.equals(b.trips)


def test_metric_keys_present_and_json_clean(small_obstacle, tmp_path):
    result = simulate(small_obstacle, 0)
    assert set(METRIC_KEYS) <= set(result.metrics)
    out = write_run(result, tmp_path / "run", picture=False)
    loaded = json.loads((out / "metrics.json").read_text())
    for key, value in loaded.items():
        assert value is None or isinstance(value, (int, float, str)), key
        if isinstance(value, float):
            assert math.isfinite(value), key


def test_radio_books_balance(small_obstacle):
    m = simulate(small_obstacle, 0).metrics
    outcomes = ("delivered", "half_duplex", "not_listening", "collided", "lost", "capped")
    assert m["radio.in_range"] == sum(m[f"radio.{c}"] for c in outcomes)
    assert m["radio.sent"] == m["sim.cycles"]  # ideal channel: every cycle broadcasts once


def test_metrics_follow_from_the_trip_log():
    result = simulate(scenario("paper-open", "swarm.n=40", "run.duration=120.0"), 4)
    trips, m = result.trips, result.metrics
    t, robot, old, new = (trips[c].to_numpy() for c in ("t", "robot", "from", "to"))
    tc = metrics.t_conv(t, robot, old, new)
    assert m["t_conv"] == tc
    assert tc is not None, "a 40-robot paper-open run converges within 120 s"
    in_window = (((old == F1) & (new == F2)) | ((old == F2) & (new == F1))) & (t >= tc)
    assert np.count_nonzero(in_window) >= 2
    assert m["round_trips"] == pytest.approx(np.count_nonzero(in_window) / 2.0)
    n, horizon = m["n"], m["duration"]
    assert m["navigation_delay.all"] == pytest.approx(n * (horizon - tc) / m["round_trips"])
    # The forager delay can only be smaller: beacons spend no time foraging.
    assert m["navigation_delay.foragers"] < m["navigation_delay.all"]
    # The per-agent mean, over the robots with at least one round trip (two switches).
    switches = pd.Series(robot[in_window]).value_counts()
    trips_i = switches[switches >= 2] / 2.0
    assert m["navigation_delay.per_agent_count"] == len(trips_i) > 0
    assert m["navigation_delay.per_agent"] == pytest.approx(
        float(np.mean((horizon - tc) / trips_i))
    )


def test_trip_log_is_consistent():
    result = simulate(scenario("paper-open", "swarm.n=40", "run.duration=80.0"), 5)
    trips = result.trips
    assert (np.diff(trips["t"].to_numpy()) >= 0).all()
    state = {}
    for t, i, old, new in trips.itertuples(index=False):
        assert state.get(i, INACTIVE) == old, f"robot {i} at {t}: log says {old}"
        assert (old, new) in {
            (INACTIVE, BEACON),
            (INACTIVE, F1),
            (F1, F2),
            (F2, F1),
            (F1, BEACON),
            (F2, BEACON),
        }
        state[i] = new
    final = result.snapshots["state"][-1]
    for i, s in state.items():
        assert final[i] == s


def test_one_initial_beacon_and_batch_release():
    sc = scenario(
        "paper-obstacle",
        "swarm.n=21",
        "run.duration=30.0",
        "swarm.release_batch=5",
        "swarm.release_every=2.0",
    )
    trips = simulate(sc, 0).trips
    releases = trips[trips["from"] == INACTIVE]
    assert len(releases) == 21
    first = releases.iloc[0]
    assert (first["robot"], first["to"], first["t"]) == (0, BEACON, 0.0)
    assert (releases["to"].iloc[1:] == F1).all()
    counts = releases.groupby("t").size()
    assert list(counts.index) == [0.0, 2.0, 4.0, 6.0]
    assert list(counts) == [6, 5, 5, 5]


def test_all_at_once_release():
    sc = scenario("paper-open", "swarm.n=30", "run.duration=5.0", "swarm.release_batch=0")
    releases = simulate(sc, 0).trips.query("`from` == -1")
    assert len(releases) == 30 and (releases["t"] == 0.0).all()


def test_beacons_never_move():
    result = simulate(scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0"), 2)
    snaps = result.snapshots
    was_beacon = snaps["state"][0] == BEACON
    for k in range(1, len(snaps["t"])):
        np.testing.assert_array_equal(snaps["pos"][k][was_beacon], snaps["pos"][k - 1][was_beacon])
        was_beacon = snaps["state"][k] == BEACON


def test_sync_clocks_switch_on_the_grid():
    sc = scenario("real-robots", "run.duration=60.0")
    trips = simulate(sc, 1).trips
    switches = trips[trips["from"] != INACTIVE]["t"].to_numpy()
    assert switches.size > 10
    np.testing.assert_allclose(switches, np.round(switches), atol=1e-9)


def test_async_clocks_do_not():
    sc = scenario("real-robots", "run.duration=60.0", 'clock.mode="async"')
    trips = simulate(sc, 1).trips
    switches = trips[trips["from"] != INACTIVE]["t"].to_numpy()
    off_grid = np.abs(switches - np.round(switches)) > 1e-6
    assert off_grid.mean() > 0.9


def test_random_walk_has_no_beacons_and_no_radio():
    sc = scenario("paper-open", "swarm.n=30", "run.duration=60.0", 'policy="random-walk"')
    m = simulate(sc, 0).metrics
    assert m["beacons.final"] == 0
    assert m["radio.sent"] == 0


def test_static_robots_stay_and_broadcast():
    sc = scenario("paper-open", "swarm.n=20", "run.duration=10.0", 'policy="static"')
    result = simulate(sc, 0)
    pos = result.snapshots["pos"]
    np.testing.assert_array_equal(pos[0], pos[-1])
    # Static robots start at once, at a phase in [0, τ): 9 or 10 cycles each
    # in 10 s, one broadcast a cycle.
    sent = result.robots["sent"].to_numpy()
    assert set(sent.tolist()) <= {9, 10}
    assert result.metrics["radio.sent"] == sent.sum() == result.metrics["sim.cycles"]


def test_run_directory_round_trip(small_obstacle, tmp_path):
    result = simulate(small_obstacle, 0)
    out = write_run(result, tmp_path / "run")
    for name in (
        "config.toml",
        "metrics.json",
        "timeseries.parquet",
        "trips.parquet",
        "snapshots.npz",
        "final.png",
    ):
        assert (out / name).stat().st_size > 0, name
    back = read_run(out)
    assert back.scenario == result.scenario
    assert back.metrics == json.loads(json.dumps(result.metrics))
    pd.testing.assert_frame_equal(back.trips, result.trips)
    pd.testing.assert_frame_equal(back.timeseries, result.timeseries)
    # The stored config reproduces the run.
    again = simulate(back.scenario, 0)
    assert again.trips.equals(result.trips)


def test_log_links_table(small_obstacle):
    from dataclasses import replace

    sc = replace(small_obstacle, run=replace(small_obstacle.run, log_links=True, duration=20.0))
    result = simulate(sc, 0)
    links = result.links
    assert links is not None
    assert len(links) == result.metrics["radio.in_range"]
    counts = links["cause"].value_counts()
    assert counts.get("delivered", 0) == result.metrics["radio.delivered"]
    assert counts.get("capped", 0) == result.metrics["radio.capped"]


def test_clock_drift_and_phase_are_drawn_per_robot():
    from eventswarm.swarm.env import SwarmEnv

    sc = scenario("paper-open", "swarm.n=200", "clock.drift=0.02")
    world = SwarmEnv(sc, 0)
    periods = np.array([r.period for r in world.robots])
    assert np.all(np.abs(periods - 1.0) <= 0.02)
    assert periods.std() > 0.005  # U(−0.02, 0.02) has std 0.0115
    sync = SwarmEnv(
        scenario("paper-open", "swarm.n=50", 'clock.mode="sync"', "clock.drift=0.02"), 0
    )
    assert all(r.period == 1.0 for r in sync.robots)


def test_jitter_moves_cycles_off_the_grid_but_not_far():
    base = scenario("real-robots", "run.duration=60.0", "clock.jitter=0.05")
    trips = simulate(base, 2).trips
    t = trips[trips["from"] != INACTIVE]["t"].to_numpy()
    offset = t - np.round(t)
    assert np.abs(offset).max() <= 0.45 + 1e-9
    assert np.abs(offset).mean() > 0.01
    again = simulate(base, 2).trips
    pd.testing.assert_frame_equal(trips, again)


def test_reported_velocity_is_a_velocity():
    """Forager packets carry displacement / elapsed time: never faster than v0, jitter or not."""
    from eventswarm.radio.medium import Medium
    from eventswarm.radio.packets import KIND_FORAGER

    speeds = []
    original = Medium.broadcast

    def spy(self, sender, t0, kind, payload):
        if kind == KIND_FORAGER:
            speeds.append(float(np.hypot(payload[2], payload[3])))
        return original(self, sender, t0, kind, payload)

    Medium.broadcast = spy
    try:
        # Listen before talk on a channel without airtime is never busy: it
        # changes nothing but sends every packet through Medium.broadcast.
        sc = scenario(
            "paper-open", "swarm.n=30", "run.duration=60.0", "clock.jitter=0.2", "radio.csma=true"
        )
        simulate(sc, 0)
    finally:
        Medium.broadcast = original
    assert len(speeds) > 100
    assert 0.2 < max(speeds) <= 0.25 * (1 + 1e-9)


@pytest.mark.parametrize(
    "extra", ["radio.loss=1e-15", "clock.listen=0.999999999", "run.sample_every=7.0"]
)
def test_an_inert_option_does_not_shift_the_run(extra):
    """Turning on a feature that changes nothing leaves every draw of the others in place."""
    base = simulate(scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0"), 0)
    other = simulate(scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0", extra), 0)
    pd.testing.assert_frame_equal(base.trips, other.trips)
    assert base.metrics["entropy.final_normalised"] == other.metrics["entropy.final_normalised"]


def test_the_collector_runs_less_often_during_a_run_only() -> None:
    import gc

    sc = scenario("paper-open", "swarm.n=10", "run.duration=2.0")
    before = gc.get_threshold()
    seen: list[tuple[int, ...]] = []
    simulate(sc, 0, progress=lambda t: seen.append(gc.get_threshold()), chunk=1.0)
    assert seen and all(s[0] > 10 * before[0] and s[1:] == before[1:] for s in seen)
    assert gc.get_threshold() == before

    def fail(t: float) -> None:
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError):
        simulate(sc, 0, progress=fail, chunk=1.0)
    assert gc.get_threshold() == before, "a run that raises must restore the collector"


def test_results_do_not_depend_on_the_collector(
    small_obstacle, monkeypatch: pytest.MonkeyPatch
) -> None:
    from eventswarm import run as run_module

    ours = simulate(small_obstacle, 4).metrics
    monkeypatch.setattr(run_module, "_GC_YOUNG", 700)  # CPython's default
    default = simulate(small_obstacle, 4).metrics
    ours.pop("sim.wall_s"), default.pop("sim.wall_s")
    assert json.dumps(ours, sort_keys=True) == json.dumps(default, sort_keys=True)


def test_a_run_computes_its_entropies_with_one_blas_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    # numpy's dot product may split long vectors across BLAS threads, which
    # changes the last bit of the entropy: a run must not depend on them.
    from threadpoolctl import threadpool_info

    seen: list[int] = []
    entropy = entropy_metrics.social_entropy

    def watched(points, h_min=0.04):  # type: ignore[no-untyped-def]
        seen.extend(d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas")
        return entropy(points, h_min)

    monkeypatch.setattr(entropy_metrics, "social_entropy", watched)
    simulate(scenario("paper-open", "swarm.n=20", "run.duration=20"), 0)
    assert seen and set(seen) == {1}
