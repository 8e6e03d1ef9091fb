"""The recorder (``eventswarm/swarm/recorder.py``): the entropy normaliser of large forager counts, and
spurious beacons by cause, whose causes add up to the total."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT, scenario

from eventswarm.config.scenario import load_scenario
from eventswarm.metrics.entropy import entropy_normaliser
from eventswarm.run import simulate
from eventswarm.swarm import recorder as recorder_module
from eventswarm.swarm.env import SwarmEnv


def _world() -> SwarmEnv:
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-open.toml", ["swarm.n=20", "run.duration=1"])
    return SwarmEnv(sc, 0)


def test_normaliser_is_exact_up_to_the_limit() -> None:
    rec = _world().recorder
    n = 40
    rng = np.random.default_rng(7)
    value = rec.normaliser(n)
    # The exact value for n: the mean entropy of random layouts, whatever stream draws them.
    other = entropy_normaliser(lambda m: rec.arena.sample_free(rng, m), n, 64, rec.h_min)
    assert value == pytest.approx(other, rel=0.05)
    assert rec.normaliser(n) == value  # cached


@pytest.mark.parametrize("n", [64, 75, 130, 211])
def test_normaliser_above_the_limit_is_interpolated_closely(
    n: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(recorder_module, "_EXACT_MAX", 50)
    rec = _world().recorder
    value = rec.normaliser(n)
    computed = set(rec._norm)
    assert n not in computed, "the count itself should not have been computed"
    # An independent estimate of the exact value with many layouts; the
    # interpolation must lie within the spread of the 8-layout estimates.
    rng = np.random.default_rng(n)
    exact = entropy_normaliser(lambda m: rec.arena.sample_free(rng, m), n, 64, rec.h_min)
    assert value == pytest.approx(exact, rel=0.03)
    # Only counts of the grid are ever computed above the limit.
    step = recorder_module._GRID_STEP
    assert all(m <= 50 or m in {round(50 * step**k) for k in range(60)} for m in computed)


CAUSES = ("channel", "motion", "other")


@pytest.mark.parametrize(
    "overrides",
    [
        (),
        ('clock.mode="sync"',),
        ("radio.loss=0.3",),
        ("radio.airtime=0.02", "radio.collisions=true", "clock.listen=0.8"),
        ("motion.v0=0.05",),
    ],
    ids=["ideal-async", "ideal-sync", "lossy", "colliding-duty-cycled", "slow"],
)
def test_causes_add_up_to_the_total_in_metrics_and_time_series(overrides):
    sc = scenario("paper-obstacle", "swarm.n=40", "run.duration=40.0", *overrides)
    result = simulate(sc, 1)
    m = result.metrics
    assert m["beacons.spurious"] > 0
    assert sum(m[f"beacons.spurious_{c}"] for c in CAUSES) == m["beacons.spurious"]
    ts = result.timeseries
    parts = sum(ts[f"beacons_spurious_{c}"] for c in CAUSES)
    assert (parts == ts["beacons_spurious"]).all()
    assert ts["beacons_spurious"].iloc[-1] == m["beacons.spurious"]


def test_an_ideal_channel_loses_no_beacon_and_a_lossy_one_does():
    # No packet is ever lost on the ideal channel; with 60 % loss, losses dominate.
    ideal = scenario("paper-obstacle", "swarm.n=40", "run.duration=40.0")
    lossy = scenario("paper-obstacle", "swarm.n=40", "run.duration=40.0", "radio.loss=0.6")
    for seed in (1, 2):
        m = simulate(ideal, seed).metrics
        assert m["beacons.spurious_channel"] == 0 and m["beacons.spurious"] > 0
        m = simulate(lossy, seed).metrics
        assert m["beacons.spurious_channel"] > m["beacons.spurious_motion"]


@pytest.mark.slow
def test_the_spurious_share_falls_with_the_step_and_comes_from_motion():
    # paper-obstacle at full size, seeds 0-2: the mean share of spurious
    # beacons at v0·τ/δ = 0.625 is more than twice the share at 0.125, and on
    # the ideal channel most spurious beacons are motion, none channel.
    shares = {}
    for v0 in (0.05, 0.25):
        sc = scenario("paper-obstacle", f"motion.v0={v0}")
        runs = [simulate(sc, seed).metrics for seed in (0, 1, 2)]
        shares[v0] = sum(m["beacons.spurious"] / m["beacons.final"] for m in runs) / 3
        assert all(m["beacons.spurious_channel"] == 0 for m in runs)
        assert sum(m["beacons.spurious_motion"] for m in runs) > 0.5 * sum(
            m["beacons.spurious"] for m in runs
        )
    assert shares[0.25] > 2 * shares[0.05]
