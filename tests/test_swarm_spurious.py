"""Spurious beacons by cause, over whole runs: the causes add up to the total."""

from __future__ import annotations

import pytest
from helpers import scenario

from eventswarm.run import simulate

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
