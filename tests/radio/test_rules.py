"""The medium's rules (``eventswarm/radio/rules.py``) against theory: ALOHA-style contention,
capture, half-duplex, bursts, carrier sense.

Each statistical test runs several seeds and states its tolerance. The
figures of docs/communication.md come from the same set-ups
(analysis/channel_validation.py runs them as scenarios/channel-study.toml and analysis/channel_aloha.py).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from helpers import scenario
from helpers.channel_traffic import bare_channel, channel_scenario, poisson_throughput

from eventswarm.config.params import RadioParams
from eventswarm.radio.medium import CAUSES
from eventswarm.radio.packets import KIND_BEACON
from eventswarm.run import simulate


# The crowded cases (10 and 20 senders) take most of the time: they run with -m slow.
@pytest.mark.parametrize(
    "n", [2, 5, pytest.param(10, marks=pytest.mark.slow), pytest.param(20, marks=pytest.mark.slow)]
)
@pytest.mark.parametrize("a", [0.02, 0.1])
def test_periodic_random_phase_senders(n, a):
    """delivered / in_range ≈ (1 − 2a/τ)^(n−1) for n periodic senders with random phases.

    A reception from s at r survives iff none of the other n − 1 robots (r
    included, by half-duplex) starts a packet within ±a of it. Six seeds of
    600 s; tolerance: three standard errors of the seed mean plus 0.005.
    """
    ratios = []
    for seed in range(6):
        m = simulate(channel_scenario(n, a, 600.0), seed).metrics
        assert m["radio.in_range"] == m["radio.sent"] * (n - 1)
        ratios.append(m["radio.delivered"] / m["radio.in_range"])
    theory = (1.0 - 2.0 * a) ** (n - 1)
    se = np.std(ratios, ddof=1) / math.sqrt(len(ratios))
    assert abs(np.mean(ratios) - theory) <= 3.0 * se + 0.005, (ratios, theory)


def _bench(n: int, radio: RadioParams, positions):
    return bare_channel(radio, positions)


@pytest.mark.parametrize("G", [0.1, 0.25, 0.5, 1.0, 1.5, 2.0])
def test_poisson_senders_follow_pure_aloha(G):
    """Throughput at a receive-only robot S ≈ G·e^(−2G) (pure ALOHA).

    Twenty Poisson senders with total offered load G packets per airtime,
    around a listener that never transmits; three seeds of 4000 airtimes.
    Tolerance: 8 % of the theoretical S.
    """
    results = [
        poisson_throughput(G, airtime=0.01, senders=20, horizon=40.0, seed=seed)
        for seed in range(3)
    ]
    theory = G * math.exp(-2.0 * G)
    assert abs(np.mean(results) - theory) <= 0.08 * theory, (results, theory)


@pytest.mark.parametrize(
    ("margin_db", "near_survives"),
    [(math.inf, False), (6.0, True), (9.0, True), (10.0, False), (20.0, False)],
)
def test_capture(margin_db, near_survives):
    """Near sender at 0.1 m, far at 0.3 m: power ratio (0.3/0.1)^2 = 9.54 dB.

    The near one survives when the margin is at most 9.54 dB; otherwise both
    are lost. The far one is always lost.
    """
    radio = RadioParams(
        range=1.0, airtime=0.01, collisions=True, capture=margin_db, path_loss_exponent=2.0
    )
    env, _, medium = _bench(3, radio, [(5.0, 5.0), (5.1, 5.0), (5.3, 5.0)])
    medium.state.wants[1:] = -1  # only the receiver reads
    medium.broadcast(2, 0.0, KIND_BEACON, (2.0,) * 6)  # far first
    medium.broadcast(1, 0.004, KIND_BEACON, (1.0,) * 6)  # near overlaps it
    heard = medium.drain(0, 1.0, KIND_BEACON)
    assert [r.packet.sender for r in heard] == ([1] if near_survives else [])
    medium.flush()
    collided = medium.heard_by[0, CAUSES.index("collided")]
    assert collided == (1 if near_survives else 2)


def test_capture_needs_no_overlap():
    radio = RadioParams(range=1.0, airtime=0.01, collisions=True)
    env, _, medium = _bench(3, radio, [(5.0, 5.0), (5.1, 5.0), (5.3, 5.0)])
    medium.broadcast(2, 0.0, KIND_BEACON, (2.0,) * 6)
    medium.broadcast(1, 0.0100001, KIND_BEACON, (1.0,) * 6)
    assert sorted(r.packet.sender for r in medium.drain(0, 1.0, KIND_BEACON)) == [1, 2]


def test_half_duplex_never_receives_during_own_transmission():
    """With log_links on: no delivered reception at r overlaps a transmission of r."""
    a = 0.03
    sc = channel_scenario(8, a, 200.0, collisions=False)
    sc = replace(sc, run=replace(sc.run, log_links=True))
    result = simulate(sc, 0)
    links = result.links
    assert (links["cause"] == "half_duplex").sum() > 0
    own = {r: np.sort(g["t"].unique()) for r, g in links.groupby("sender")}
    delivered = links[links["cause"] == "delivered"]
    for r, group in delivered.groupby("receiver"):
        tx = own[r]
        t0 = group["t"].to_numpy()
        k = np.searchsorted(tx, t0)
        before = np.abs(t0 - tx[np.clip(k - 1, 0, len(tx) - 1)])
        after = np.abs(tx[np.clip(k, 0, len(tx) - 1)] - t0)
        assert (np.minimum(before, after) >= a - 1e-12).all(), r


@pytest.mark.slow
def test_gilbert_elliott_loss_and_bursts():
    """Long-run loss = π_bad and mean burst length = 1/p(bad → good) on every link.

    p(good → bad) = 0.05, p(bad → good) = 0.25, loss 0 in good and 1 in bad:
    π_bad = 0.05/0.30 = 1/6, mean burst 4 packets. Two robots, 20 000 packets a
    link, three seeds pooled; tolerance 8 % of each value.
    """
    p_gb, p_bg = 0.05, 0.25
    rates, bursts = [], []
    for seed in range(3):
        sc = channel_scenario(
            2,
            0.0,
            20000.0,
            collisions=False,
            loss_model="gilbert-elliott",
            ge_p_good_bad=p_gb,
            ge_p_bad_good=p_bg,
            ge_loss_good=0.0,
            ge_loss_bad=1.0,
        )
        sc = replace(sc, run=replace(sc.run, log_links=True))
        links = simulate(sc, seed).links
        for _, link in links.groupby(["sender", "receiver"]):
            lost = (link.sort_values("t")["cause"] == "lost").to_numpy()
            rates.append(lost.mean())
            edges = np.diff(np.concatenate(([0], lost.astype(int), [0])))
            starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            bursts.extend((ends - starts).tolist())
    assert np.mean(rates) == pytest.approx(p_gb / (p_gb + p_bg), rel=0.08)
    assert np.mean(bursts) == pytest.approx(1.0 / p_bg, rel=0.08)


def test_distance_loss_rises_to_the_edge_of_range():
    """Loss is 0 up to onset·δ and rises linearly to 1 at δ."""
    radio = RadioParams(range=1.0, loss_model="distance", distance_loss_onset=0.5)
    dists = [0.3, 0.5, 0.625, 0.75, 0.875, 0.999]
    env, _, medium = _bench(len(dists) + 1, radio, [(5.0, 5.0)] + [(5.0 + d, 5.0) for d in dists])
    medium.state.wants[:] = -1
    for k in range(4000):
        medium.broadcast(0, float(k), KIND_BEACON, (0.0,) * 6)
    lost = medium.heard_by[1:, CAUSES.index("lost")] / 4000.0
    expected = np.clip((np.array(dists) - 0.5) / 0.5, 0.0, 1.0)
    np.testing.assert_allclose(lost, expected, atol=0.03)


def test_carrier_sense_lowers_collisions():
    """Same load (10 robots, a/τ = 0.05), with and without listen-before-talk; three seeds."""

    def collided(csma: bool) -> float:
        out = []
        for seed in range(3):
            m = simulate(
                channel_scenario(10, 0.05, 300.0, csma=csma, backoff=0.2, max_retries=5), seed
            ).metrics
            out.append(m["radio.collided"] / m["radio.in_range"])
        return float(np.mean(out))

    without, with_cs = collided(False), collided(True)
    assert with_cs < 0.5 * without, (with_cs, without)


def test_carrier_sense_drop_fallback_counts_dropped_packets():
    m = simulate(
        channel_scenario(
            15, 0.2, 100.0, csma=True, backoff=0.01, max_retries=0, csma_fallback="drop"
        ),
        0,
    ).metrics
    assert m["radio.csma_dropped"] > 0
    assert m["radio.sent"] + m["radio.csma_dropped"] == m["sim.cycles"]


def test_radio_off_changes_nothing_with_sync_clocks():
    """Airtime without collisions, loss or half-duplex leaves a sync run exactly as on the ideal channel."""
    base = scenario("real-robots", "run.duration=80.0")
    radio = scenario(
        "real-robots",
        "run.duration=80.0",
        "radio.airtime=0.02",
        "radio.collisions=false",
        "radio.half_duplex=false",
        "radio.loss=0.0",
    )
    a, b = simulate(base, 3), simulate(radio, 3)
    pd.testing.assert_frame_equal(a.trips, b.trips)
    for key in a.snapshots:
        np.testing.assert_array_equal(a.snapshots[key], b.snapshots[key])


def test_a_lossy_channel_makes_spurious_beacons():
    ideal = simulate(scenario("paper-open", "swarm.n=60", "run.duration=100.0"), 1).metrics
    lossy = simulate(
        scenario("paper-open", "swarm.n=60", "run.duration=100.0", "radio.loss=0.7"), 1
    ).metrics
    assert lossy["beacons.spurious"] > ideal["beacons.spurious"] + 5
    assert lossy["radio.lost"] > 0 and ideal["radio.lost"] == 0


def test_listen_window_duty_cycle():
    """With clock.listen = ℓ, a reception falls wholly in a window with probability ≈ ℓ − a/τ."""
    a, ell = 0.01, 0.5
    ratios = []
    for seed in range(3):
        m = simulate(
            channel_scenario(4, a, 400.0, collisions=False, half_duplex=False), seed
        ).metrics
        assert m["radio.not_listening"] == 0
        sc = channel_scenario(4, a, 400.0, collisions=False, half_duplex=False)
        sc = replace(sc, clock=replace(sc.clock, listen=ell))
        m = simulate(sc, seed).metrics
        ratios.append(m["radio.delivered"] / m["radio.in_range"])
    assert np.mean(ratios) == pytest.approx(ell - a, abs=0.03)


def test_sync_listen_window_does_not_depend_on_event_order():
    """Sync clocks, ideal channel, half the period listening: every packet sent at kτ is heard.

    A packet sent at the instant a receiver's cycle is due falls in the window
    that cycle opens, whichever of the two robots SimPy runs first.
    """
    sc = channel_scenario(6, 0.0, 60.0, collisions=False, half_duplex=False)
    sc = replace(sc, clock=replace(sc.clock, mode="sync", listen=0.5))
    m = simulate(sc, 0).metrics
    assert m["radio.not_listening"] == 0
    assert m["radio.delivered"] == m["radio.in_range"] > 0
