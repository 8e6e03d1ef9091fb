"""Tests of eventswarm.radio.medium: range, draining, counters, loss, noise, airtime, half-duplex, collisions.

The medium is driven directly: bodies are placed by hand in a Motion (point
bodies, so that any layout is allowed), packets are broadcast at chosen times
and receivers drain their buffers. Expected outcomes come from brute-force
distance oracles and from the rules of the module docstring.

Statistical tests use fixed seeds; each states its tolerance in standard
deviations of the binomial (or normal) sampling error, wide enough that a
correct implementation passes for any seed, narrow enough to catch a wrong
rate.
"""

from __future__ import annotations

import math
from collections import Counter
from itertools import combinations

import numpy as np
import pytest
import simpy
from scipy import stats

from eventswarm.config.params import ArenaParams, MotionParams, RadioParams, RegionParams
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import PF, PI, new_state
from eventswarm.core.view import StateView
from eventswarm.radio.medium import CAUSES, Medium
from eventswarm.radio.packets import KIND_BEACON, KIND_FORAGER
from eventswarm.radio.rules import open_listen_window
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion

W, H = 4.0, 4.0
ARENA = Arena(
    ArenaParams(width=W, height=H), RegionParams((0.5, 0.5), 0.2), RegionParams((3.5, 3.5), 0.2)
)
C = {name: k for k, name in enumerate(CAUSES)}
EPS = SLACK
CENTRE = np.array([2.0, 2.0])


def make(
    positions: np.ndarray | list,
    radio: RadioParams | None = None,
    sigma2: float = 0.0,
    seed: int = 0,
    active: np.ndarray | None = None,
    wants: int | None = KIND_BEACON,
) -> tuple[Motion, Medium]:
    """A medium over point bodies at ``positions`` (all active unless told)."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = len(pos)
    view = StateView(new_state(n))
    motion = Motion(simpy.Environment(), MotionParams(body="particle"), ARENA, view)
    for i in range(n):
        if active is None or active[i]:
            motion.place(i, pos[i], 0.0, 0.0)
    rng = np.random.default_rng(seed)
    medium = Medium(radio or RadioParams(), view, rng, np.random.default_rng(seed + 1000), sigma2)
    if wants is not None:
        medium.state.wants[:] = wants
    return motion, medium


def ring(k: int, d: float | list[float], centre: np.ndarray = CENTRE) -> np.ndarray:
    """A receiver at ``centre`` (id 0) and k senders around it at distance(s) d."""
    ds = np.broadcast_to(np.asarray(d, dtype=float), (k,))
    ang = 2 * math.pi * np.arange(k) / k
    pts = centre + np.column_stack((ds * np.cos(ang), ds * np.sin(ang)))
    return np.vstack((centre, pts))


def total(medium: Medium) -> int:
    return int(medium.counts.sum())


def oracle(motion: Motion, sender: int, r: float) -> set[int]:
    d = np.hypot(*(motion.pos - motion.pos[sender]).T)
    ok = motion.active & (d <= r)
    ok[sender] = False
    return set(np.flatnonzero(ok).tolist())


def check_books(medium: Medium) -> None:
    """After flush: every reception ended in exactly one outcome, per robot too."""
    assert all(not b for b in medium.buffers)
    assert medium.in_range == total(medium)
    np.testing.assert_array_equal(medium.heard_by.sum(axis=0), medium.counts)
    assert int(medium.sent_by.sum()) == medium.sent


# -- range ----------------------------------------------------------------------------------


# Seed 0 of each airtime in the default run; the other seeds with -m slow.
@pytest.mark.parametrize(
    "seed", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)]
)
@pytest.mark.parametrize("airtime", [0.0, 0.01])
def test_broadcast_reaches_exactly_the_active_robots_in_range(seed: int, airtime: float) -> None:
    rng = np.random.default_rng(seed)
    n = 80
    pos = rng.uniform(0.0, 2.0, size=(n, 2))
    active = rng.random(n) > 0.2
    radio = RadioParams(range=0.4, airtime=airtime)
    motion, medium = make(pos, radio, active=active)
    t = 0.0
    # The buffers are read once per broadcast: each read copies every reception.
    before = [len(b) for b in medium.buffers]
    for s in np.flatnonzero(active).tolist():
        in_range = medium.in_range
        medium.broadcast(s, t, KIND_BEACON, (1.0,) * 6)
        buffers = medium.buffers
        got = {j for j in range(n) if len(buffers[j]) > before[j]}
        want = oracle(motion, s, radio.range)
        assert got == want, s
        assert medium.in_range - in_range == len(want)
        before = [len(b) for b in buffers]
        for j in want:
            rec = buffers[j][-1]
            assert rec.packet.sender == s and rec.receiver == j
            assert rec.dist == pytest.approx(np.hypot(*(pos[j] - pos[s])), rel=1e-12)
        t += 1.0  # no overlaps
    medium.flush()
    check_books(medium)
    assert medium.counts[C["delivered"]] == medium.in_range


def test_range_is_inclusive() -> None:
    # |(0.375, 0.5)| = 0.625 exactly in binary.
    pos = [[1.0, 1.0], [1.375, 1.5], [1.0, 1.625 + 1e-9], [0.625, 1.5]]
    motion, medium = make(pos, RadioParams(range=0.625))
    medium.broadcast(0, 0.0, KIND_BEACON, ())
    assert medium.in_range == 2
    assert [len(b) for b in medium.buffers] == [0, 1, 0, 1]


# -- drain ----------------------------------------------------------------------------------


@pytest.mark.parametrize("airtime", [0.0, 0.02])
def test_drain_returns_the_wanted_kind_that_ended_before_the_drain(airtime: float) -> None:
    # With airtime and half-duplex every reception is buffered (nothing is settled at
    # broadcast time); with none, only what the receiver reads is.
    motion, medium = make(ring(4, 0.1), RadioParams(airtime=airtime))
    medium.broadcast(1, 0.00, KIND_BEACON, (1.0,))
    medium.broadcast(2, 0.10, KIND_FORAGER, (2.0,))
    medium.broadcast(3, 0.20, KIND_BEACON, (3.0,))
    # Ends 1e-9·few before the drain at t = 1: belongs to this window.
    medium.broadcast(4, 1.0 - airtime - 3 * EPS, KIND_BEACON, (4.0,))
    # Ends within the module's epsilon of t = 1 (or at t = 1): next window.
    medium.broadcast(1, 1.0 - airtime - 0.25 * EPS, KIND_BEACON, (5.0,))
    medium.broadcast(2, 1.0 - airtime, KIND_BEACON, (6.0,))
    got = medium.drain(0, 1.0, KIND_BEACON)
    assert [r.packet.payload for r in got] == [(1.0,), (3.0,), (4.0,)]
    assert all(r.receiver == 0 and r.flags == 0 for r in got)
    # The forager's packet was heard, not read: delivered.
    assert medium.heard_by[0, C["delivered"]] == 4
    assert sorted(r.packet.payload for r in medium.buffers[0]) == [(5.0,), (6.0,)]
    # A packet sent at the very instant of a drain waits for the next one.
    medium.broadcast(3, 2.0, KIND_BEACON, (7.0,))
    got = medium.drain(0, 2.0 + airtime, KIND_BEACON)
    assert [r.packet.payload for r in got] == [(5.0,), (6.0,)]
    got = medium.drain(0, 3.0, KIND_BEACON)
    assert [r.packet.payload for r in got] == [(7.0,)]
    assert medium.drain(0, 4.0, KIND_BEACON) == []
    medium.flush()
    check_books(medium)
    assert medium.heard_by[0, C["delivered"]] == 7


def test_drain_of_another_kind_counts_buffered_receptions_as_delivered() -> None:
    motion, medium = make(ring(3, 0.1), RadioParams(airtime=0.0))
    for s in (1, 2, 3):
        medium.broadcast(s, 0.1 * s, KIND_BEACON, ())
    assert len(medium.buffers[0]) == 3
    assert medium.drain(0, 1.0, KIND_FORAGER) == []
    assert medium.buffers[0] == []
    assert medium.heard_by[0, C["delivered"]] == 3


def test_failed_receptions_are_never_returned_and_keep_their_cause() -> None:
    _, medium = make(ring(30, 0.1), RadioParams(loss=0.5), seed=3)
    for s in range(1, 31):
        medium.broadcast(s, 0.01 * s, KIND_BEACON, (float(s),))
    got = medium.drain(0, 1.0, KIND_BEACON)
    assert all(r.flags == 0 for r in got)
    lost = medium.heard_by[0, C["lost"]]
    assert 0 < lost < 30
    assert len(got) + lost == 30
    assert medium.heard_by[0, C["delivered"]] == len(got)


@pytest.mark.parametrize("m", [4, 9])
@pytest.mark.parametrize("cap", [1, 3, 8, 9, 12])
def test_cap_first_keeps_the_earliest(m: int, cap: int) -> None:
    _, medium = make(ring(m, 0.1))
    order = np.random.default_rng(m * cap).permutation(np.arange(1, m + 1))
    for k, s in enumerate(order.tolist()):
        medium.broadcast(s, 0.01 * (k + 1), KIND_BEACON, (float(s),))
    got = medium.drain(0, 1.0, KIND_BEACON, max_signals=cap, policy="first")
    keep = min(cap, m)
    assert [r.packet.sender for r in got] == order[:keep].tolist()
    assert medium.heard_by[0, C["delivered"]] == keep
    assert medium.heard_by[0, C["capped"]] == m - keep
    medium.flush()
    check_books(medium)


def test_cap_zero_means_no_cap() -> None:
    _, medium = make(ring(7, 0.1))
    for s in range(1, 8):
        medium.broadcast(s, 0.01 * s, KIND_BEACON, ())
    assert len(medium.drain(0, 1.0, KIND_BEACON, max_signals=0)) == 7
    assert medium.counts[C["capped"]] == 0


def test_cap_counts_only_successful_receptions_of_the_kind() -> None:
    # 5 beacons, the first 3 lost to half-duplex; 2 foragers: a cap of 2 caps nothing.
    _, medium = make(ring(7, 0.1), RadioParams(airtime=0.01))
    for s in range(1, 8):
        medium.broadcast(s, 0.1 * s, KIND_BEACON if s <= 5 else KIND_FORAGER, ())
        if s <= 3:
            medium.broadcast(0, 0.1 * s + 0.005, KIND_FORAGER, ())
    got = medium.drain(0, 2.0, KIND_BEACON, max_signals=2, policy="first")
    assert [r.packet.sender for r in got] == [4, 5]
    assert medium.heard_by[0, C["capped"]] == 0
    assert medium.heard_by[0, C["half_duplex"]] == 3
    assert medium.heard_by[0, C["delivered"]] == 4
    medium.flush()
    check_books(medium)


def test_cap_random_keeps_a_uniform_subset() -> None:
    """Every reception is kept with probability k/m, every pair with k(k−1)/(m(m−1)).

    m = 8, k = 3, N = 4000 drains. Binomial standard deviations: single
    inclusion sqrt(p(1−p)/N) ≈ 0.0077 (p = 0.375), pair inclusion ≈ 0.0049
    (p ≈ 0.107); tolerance 4.5 of them.
    """
    m, k, trials = 8, 3, 4000
    _, medium = make(ring(m, 0.1), seed=12)
    kept = Counter()
    pairs = Counter()
    t = 0.0
    for _ in range(trials):
        for s in range(1, m + 1):
            t += 0.001
            medium.broadcast(s, t, KIND_BEACON, ())
        t += 0.01
        got = medium.drain(0, t, KIND_BEACON, max_signals=k, policy="random")
        senders = [r.packet.sender for r in got]
        assert len(senders) == k and len(set(senders)) == k
        kept.update(senders)
        pairs.update(combinations(sorted(senders), 2))
    p1 = k / m
    sd1 = math.sqrt(p1 * (1 - p1) / trials)
    for s in range(1, m + 1):
        assert abs(kept[s] / trials - p1) < 4.5 * sd1, (s, kept[s] / trials)
    p2 = k * (k - 1) / (m * (m - 1))
    sd2 = math.sqrt(p2 * (1 - p2) / trials)
    for pair in combinations(range(1, m + 1), 2):
        assert abs(pairs[pair] / trials - p2) < 4.5 * sd2, (pair, pairs[pair] / trials)
    assert medium.counts[C["capped"]] == trials * (m - k)
    assert medium.counts[C["delivered"]] == trials * k


# -- the books ----------------------------------------------------------------------------------


@pytest.mark.parametrize("loss", [0.0, 0.3])
@pytest.mark.parametrize("collisions", [False, True])
@pytest.mark.parametrize(
    "air",
    [
        {"airtime": 0.0},
        {"airtime": 0.004},
        {"airtime": 0.004, "half_duplex": False},
        {"bitrate": 50_000.0, "preamble": 0.001, "capture": 3.0},
    ],
    ids=["instant", "airtime", "airtime-fd", "bitrate-capture"],
)
def test_every_reception_has_exactly_one_outcome(loss: float, collisions: bool, air: dict) -> None:
    """Random traffic, drains, caps, duty cycling and a failure: the books balance, per robot too."""
    rng = np.random.default_rng(int(loss * 10) + 2 * collisions + 7 * len(air))
    n = 40
    pos = rng.uniform(1.0, 2.0, size=(n, 2))
    radio = RadioParams(range=0.35, loss=loss, collisions=collisions, **air)
    motion, medium = make(pos, radio, sigma2=0.01, seed=int(rng.integers(1 << 30)), wants=None)
    medium.state.wants[:] = rng.integers(-1, 2, n)
    heard = np.zeros(n, dtype=np.int64)
    t = 0.0
    for step in range(1500):
        t += float(rng.exponential(0.002))
        if rng.random() < 0.7:
            s = int(rng.choice(np.flatnonzero(motion.active)))
            want = oracle(motion, s, radio.range)
            before = medium.in_range
            medium.broadcast(s, t, int(rng.integers(0, 2)), (0.0,))
            assert medium.in_range - before == len(want)
            heard[list(want)] += 1
        else:
            i = int(rng.integers(0, n))
            if rng.random() < 0.1:
                # A window of a random length, opened by the radio's own rule.
                medium.state.pf[PF.LISTEN] = 0.5
                medium.state.period[i] = 2.0 * float(rng.uniform(0.0, 0.01))
                open_listen_window(medium.state, i, t)
                medium.state.next_cycle[i] = t + 0.02
            medium.drain(
                i,
                t,
                int(rng.integers(0, 2)),
                int(rng.integers(0, 4)),
                ["first", "random"][step % 2],
            )
            if rng.random() < 0.2:
                medium.state.wants[i] = int(rng.integers(-1, 2))
        if step == 700:
            # A robot fails: what it was receiving is not received.
            dead = int(rng.integers(0, n))
            motion.remove(dead)
            medium.retire(dead)
    medium.flush()
    check_books(medium)
    np.testing.assert_array_equal(medium.heard_by.sum(axis=1), heard)
    assert medium.sent == int(medium.sent_by.sum()) > 0
    if loss > 0.0:
        assert medium.counts[C["lost"]] > 0
    if collisions and (air.get("airtime", 0.0) > 0.0 or "bitrate" in air):
        assert medium.counts[C["collided"]] > 0
    if air.get("airtime", 1.0) > 0.0 and air.get("half_duplex", True):
        assert medium.counts[C["half_duplex"]] > 0


def test_a_retired_robot_did_not_receive_what_it_had_buffered() -> None:
    motion, medium = make(ring(3, 0.1), RadioParams(airtime=0.01))
    for s in (1, 2, 3):
        medium.broadcast(s, 0.1 * s, KIND_BEACON, ())
    motion.remove(0)
    medium.retire(0)
    assert medium.buffers[0] == []
    assert medium.heard_by[0, C["not_listening"]] == 3
    medium.broadcast(1, 1.0, KIND_BEACON, ())  # no longer in anyone's range: inactive
    assert medium.heard_by[0].sum() == 3
    medium.flush()
    check_books(medium)


def test_per_robot_counters_by_hand() -> None:
    # Robot 0 hears 1 and 2; robot 3 is out of everyone's range but 2's.
    pos = [[2.0, 2.0], [2.1, 2.0], [1.8, 2.0], [1.45, 2.0]]
    motion, medium = make(pos, RadioParams(range=0.4))
    medium.broadcast(1, 0.0, KIND_BEACON, ())  # heard by 0, 2
    medium.broadcast(2, 0.1, KIND_BEACON, ())  # heard by 0, 1, 3
    medium.broadcast(2, 0.2, KIND_BEACON, ())  # heard by 0, 1, 3
    # Robot 2 is heard twice in the window: it counts once, with its latest
    # packet, so the cap of 2 keeps both senders and drops nothing.
    heard = medium.drain(0, 1.0, KIND_BEACON, max_signals=2, policy="first")
    assert [(r.packet.sender, r.packet.t0) for r in heard] == [(1, 0.0), (2, 0.2)]
    medium.flush()
    np.testing.assert_array_equal(medium.sent_by, [0, 1, 2, 0])
    assert medium.sent == 3 and medium.in_range == 8
    np.testing.assert_array_equal(medium.heard_by[:, C["delivered"]], [3, 2, 1, 2])
    np.testing.assert_array_equal(medium.heard_by[:, C["capped"]], [0, 0, 0, 0])
    check_books(medium)


def test_the_cap_counts_senders() -> None:
    # Robot 0 hears 1, 2, 3 (and 3 twice); a cap of 2 keeps two senders.
    pos = [[2.0, 2.0], [2.1, 2.0], [1.9, 2.0], [2.0, 2.1]]
    motion, medium = make(pos, RadioParams(range=0.4))
    medium.state.wants[1:] = -1
    for s, t in ((1, 0.0), (2, 0.1), (3, 0.2), (3, 0.3)):
        medium.broadcast(s, t, KIND_BEACON, ())
    heard = medium.drain(0, 1.0, KIND_BEACON, max_signals=2, policy="first")
    assert [(r.packet.sender, r.packet.t0) for r in heard] == [(1, 0.0), (2, 0.1)]
    medium.flush()
    assert medium.heard_by[0, C["capped"]] == 1
    assert medium.heard_by[0, C["delivered"]] == 3
    check_books(medium)


def test_a_forager_that_becomes_a_beacon_reads_what_it_heard_as_a_forager() -> None:
    """Roles can change before a drain: a forager keeps forager packets until it drains."""
    from eventswarm.radio.packets import KIND_FORAGER

    pos = [[2.0, 2.0], [2.1, 2.0]]
    motion, medium = make(pos, RadioParams(range=0.4), wants=None)
    medium.state.wants[0] = KIND_BEACON  # a forager ...
    medium.state.keep_all[0] = True  # ... whose role may still change
    medium.state.next_cycle[0] = 5.0  # ... at the very instant of the packet
    medium.broadcast(1, 5.0, KIND_FORAGER, (1.0, 0.5, 0.0, 0.0))
    medium.state.wants[0] = KIND_FORAGER  # it becomes a beacon at the same instant
    medium.state.keep_all[0] = False
    heard = medium.drain(0, 6.0, KIND_FORAGER)
    assert [r.packet.sender for r in heard] == [1]


# -- loss and noise ----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("loss", [0.05, 0.3, 0.8])
def test_bernoulli_loss_rate(seed: int, loss: float) -> None:
    """N = 20 receivers × 1000 packets = 20000 receptions; tolerance 4.5 binomial sd (≤ 0.016)."""
    k, packets = 20, 1000
    _, medium = make(ring(k, 0.2), RadioParams(loss=loss), seed=seed)
    # The receivers are the ring; robot 0 sends.
    for p in range(packets):
        medium.broadcast(0, 0.001 * p, KIND_BEACON, ())
    medium.flush()
    check_books(medium)
    n = medium.in_range
    assert n == k * packets
    frac = medium.counts[C["lost"]] / n
    sd = math.sqrt(loss * (1 - loss) / n)
    assert abs(frac - loss) < 4.5 * sd, frac
    # Losses are independent across receivers: each one's rate is right too (4.5 sd).
    per = medium.heard_by[1:, C["lost"]] / packets
    assert np.all(np.abs(per - loss) < 4.5 * math.sqrt(loss * (1 - loss) / packets)), per


def test_no_loss_loses_nothing() -> None:
    _, medium = make(ring(10, 0.2), RadioParams(loss=0.0))
    for p in range(200):
        medium.broadcast(0, 0.01 * p, KIND_BEACON, ())
    medium.flush()
    assert medium.counts[C["lost"]] == 0
    assert medium.counts[C["delivered"]] == 2000


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("sigma2", [0.01, 0.09])
def test_noise_has_mean_one_and_variance_sigma2(seed: int, sigma2: float) -> None:
    """N = 20000 draws: mean within 4.5 σ/√N; sample variance within 4.5·σ²·√(2/(N−1)); KS p > 1e-4."""
    k, packets = 20, 1000
    _, medium = make(ring(k, 0.2), sigma2=sigma2, seed=seed, wants=KIND_BEACON)
    # One packet a window (a robot heard twice in a window counts once).
    rows = []
    for p in range(packets):
        medium.broadcast(0, 0.001 * p, KIND_BEACON, ())
        rows.append(
            [
                r.mu
                for j in range(1, k + 1)
                for r in medium.drain(j, 0.001 * p + 0.0005, KIND_BEACON)
            ]
        )
    # grid[p, j]: the μ of packet p at receiver j + 1.
    grid = np.array(rows)
    assert grid.shape == (packets, k)
    mu = grid.ravel()
    n = mu.size
    assert n == k * packets
    sigma = math.sqrt(sigma2)
    assert abs(mu.mean() - 1.0) < 4.5 * sigma / math.sqrt(n)
    assert abs(mu.var(ddof=1) - sigma2) < 4.5 * sigma2 * math.sqrt(2.0 / (n - 1))
    assert stats.kstest(mu, "norm", args=(1.0, sigma)).pvalue > 1e-4
    # One draw per reception: all distinct, and uncorrelated between the receivers
    # of one packet and between consecutive packets (|r| < 4.5/√packets).
    assert np.unique(mu).size == n
    corr = np.corrcoef(grid, rowvar=False)
    assert np.all(np.abs(corr[np.triu_indices(k, 1)]) < 4.5 / math.sqrt(packets))
    assert abs(np.corrcoef(grid[:-1].ravel(), grid[1:].ravel())[0, 1]) < 4.5 / math.sqrt(n)


def test_no_noise_means_mu_is_one() -> None:
    _, medium = make(ring(5, 0.2), sigma2=0.0)
    medium.broadcast(0, 0.0, KIND_BEACON, ())
    got = [r.mu for j in range(1, 6) for r in medium.drain(j, 1.0, KIND_BEACON)]
    assert got == [1.0] * 5


# -- airtime ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bitrate", "preamble", "header", "scalar"),
    [(250_000.0, 0.0002, 64, 32), (1_000_000.0, 0.0, 96, 16), (9600.0, 0.004, 0, 8)],
)
def test_airtime_from_bitrate(bitrate: float, preamble: float, header: int, scalar: int) -> None:
    radio = RadioParams(
        bitrate=bitrate, preamble=preamble, header_bits=header, scalar_bits=scalar, airtime=0.5
    )
    motion, medium = make(ring(1, 0.1), radio)
    beacon = preamble + (header + 6 * scalar) / bitrate
    forager = preamble + (header + 4 * scalar) / bitrate
    assert medium.airtime(KIND_BEACON) == pytest.approx(beacon, rel=1e-12)
    assert medium.airtime(KIND_FORAGER) == pytest.approx(forager, rel=1e-12)
    assert medium.broadcast(1, 2.0, KIND_BEACON, ()).end == pytest.approx(2.0 + beacon, rel=1e-12)
    assert medium.broadcast(1, 3.0, KIND_FORAGER, ()).end == pytest.approx(3.0 + forager, rel=1e-12)


def test_airtime_without_bitrate_is_the_fixed_airtime() -> None:
    _, medium = make(ring(1, 0.1), RadioParams(airtime=0.0125))
    assert medium.airtime(KIND_BEACON) == medium.airtime(KIND_FORAGER) == 0.0125


# -- half-duplex ------------------------------------------------------------------------------


def hd_case(half_duplex: bool, airtime: float = 0.01) -> tuple[Motion, Medium]:
    return make(
        [[2.0, 2.0], [2.1, 2.0], [2.0, 2.1]], RadioParams(airtime=airtime, half_duplex=half_duplex)
    )


def test_transmitting_during_a_reception_loses_it() -> None:
    _, medium = hd_case(True)
    medium.broadcast(1, 0.000, KIND_BEACON, ())  # 0 receives until 0.010
    medium.broadcast(0, 0.005, KIND_FORAGER, ())  # ... but transmits at 0.005
    assert medium.drain(0, 1.0, KIND_BEACON) == []
    assert medium.heard_by[0, C["half_duplex"]] == 1
    # And robot 1, transmitting when 0's packet reached it, lost that one too.
    medium.drain(1, 1.0, KIND_FORAGER)
    assert medium.heard_by[1, C["half_duplex"]] == 1
    # Robot 2 heard both.
    medium.flush()
    assert medium.heard_by[2, C["delivered"]] == 2
    check_books(medium)


def test_reception_starting_while_transmitting_is_lost() -> None:
    _, medium = hd_case(True)
    medium.broadcast(0, 0.000, KIND_FORAGER, ())  # 0 transmits until 0.010
    medium.broadcast(1, 0.009, KIND_BEACON, ())  # reaches 0 while it transmits
    medium.broadcast(2, 0.010, KIND_BEACON, ())  # starts as 0 stops: fine
    got = medium.drain(0, 1.0, KIND_BEACON)
    assert [r.packet.sender for r in got] == [2]
    assert medium.heard_by[0, C["half_duplex"]] == 1


def test_transmitting_after_a_reception_ended_is_harmless() -> None:
    _, medium = hd_case(True)
    medium.broadcast(1, 0.0, KIND_BEACON, ())
    medium.broadcast(0, 0.01, KIND_FORAGER, ())  # exactly when the beacon ends
    medium.broadcast(0, 0.5, KIND_FORAGER, ())
    assert [r.packet.sender for r in medium.drain(0, 1.0, KIND_BEACON)] == [1]


@pytest.mark.parametrize(("half_duplex", "airtime"), [(False, 0.01), (True, 0.0)])
def test_no_half_duplex_losses_when_off_or_instantaneous(half_duplex: bool, airtime: float) -> None:
    _, medium = hd_case(half_duplex, airtime)
    medium.broadcast(1, 0.0, KIND_BEACON, ())
    medium.broadcast(0, 0.0 if airtime == 0.0 else 0.005, KIND_FORAGER, ())
    medium.broadcast(2, 0.0 if airtime == 0.0 else 0.006, KIND_BEACON, ())
    assert [r.packet.sender for r in medium.drain(0, 1.0, KIND_BEACON)] == [1, 2]
    medium.flush()
    assert medium.counts[C["half_duplex"]] == 0


# -- collisions ---------------------------------------------------------------------------------


def collision_case(
    d: list[float], capture: float = math.inf, n_exp: float = 2.0
) -> tuple[Motion, Medium]:
    """Receiver 0 at the centre; senders 1.. at distances d, on different bearings."""
    radio = RadioParams(
        range=0.45,
        airtime=0.01,
        collisions=True,
        half_duplex=False,
        capture=capture,
        path_loss_exponent=n_exp,
    )
    return make(ring(len(d), d), radio)


def outcome(medium: Medium, sender: int) -> str:
    """Outcome at receiver 0 of the one packet of ``sender`` (after drain of 0)."""
    causes = [CAUSES[int(c)] for _, s, r, c in medium.link_table() if s == sender and r == 0]
    assert len(causes) == 1
    return causes[0]


def drain_all(medium: Medium) -> list[int]:
    got = [r.packet.sender for r in medium.drain(0, 10.0, KIND_BEACON)]
    medium.flush()
    check_books(medium)
    return got


def test_overlapping_receptions_both_collide_without_capture() -> None:
    _, medium = collision_case([0.1, 0.3, 0.2])
    medium.broadcast(1, 0.000, KIND_BEACON, ())
    medium.broadcast(2, 0.009, KIND_BEACON, ())  # overlaps 1
    medium.broadcast(3, 0.030, KIND_BEACON, ())  # alone
    assert drain_all(medium) == [3]
    assert medium.heard_by[0, C["collided"]] == 2


def test_back_to_back_receptions_do_not_collide() -> None:
    _, medium = collision_case([0.1, 0.3])
    medium.broadcast(1, 0.00, KIND_BEACON, ())
    medium.broadcast(2, 0.01, KIND_BEACON, ())  # starts exactly as 1 ends
    assert drain_all(medium) == [1, 2]


def test_three_overlapping_receptions_all_collide() -> None:
    _, medium = collision_case([0.1, 0.2, 0.3])
    medium.broadcast(1, 0.000, KIND_BEACON, ())
    medium.broadcast(2, 0.004, KIND_BEACON, ())
    medium.broadcast(3, 0.008, KIND_BEACON, ())
    assert drain_all(medium) == []
    assert medium.heard_by[0, C["collided"]] == 3


def test_collisions_off_means_overlaps_are_harmless() -> None:
    radio = RadioParams(range=0.45, airtime=0.01, collisions=False, half_duplex=False)
    _, medium = make(ring(2, [0.1, 0.3]), radio)
    medium.broadcast(1, 0.000, KIND_BEACON, ())
    medium.broadcast(2, 0.005, KIND_BEACON, ())
    assert drain_all(medium) == [1, 2]


# (margin dB, exponent, d_near, d_far, capture?): the nearer survives iff
# (d_far/d_near)^n >= 10^(margin/10), else both are lost.
CAPTURE_CASES = [
    (6.0, 2.0, 0.1, 0.25, True),  # 2.5^2 = 6.25 >= 3.98
    (6.0, 2.0, 0.1, 0.15, False),  # 1.5^2 = 2.25 < 3.98
    (6.0, 3.0, 0.1, 0.17, True),  # 1.7^3 = 4.91 >= 3.98
    (6.0, 3.0, 0.1, 0.15, False),  # 1.5^3 = 3.375 < 3.98
    (3.0, 2.0, 0.1, 0.143, True),  # 1.43^2 = 2.045 >= 1.995, 1 % above the threshold
    (3.0, 2.0, 0.1, 0.140, False),  # 1.40^2 = 1.96 < 1.995, 1 % below
    (10.0, 4.0, 0.1, 0.18, True),  # 1.8^4 = 10.5 >= 10
    (10.0, 4.0, 0.1, 0.175, False),  # 1.75^4 = 9.38 < 10
    # Exactly at the threshold (exact in binary: 10^(m/20) = 2, dyadic distances): capture ...
    (20.0 * math.log10(2.0), 2.0, 0.125, 0.25, True),
    # ... and 2^-50 m below it: both lost.
    (20.0 * math.log10(2.0), 2.0, 0.125, 0.25 - 2.0**-50, False),
]


@pytest.mark.parametrize(("margin", "n_exp", "d_near", "d_far", "captures"), CAPTURE_CASES)
@pytest.mark.parametrize("near_first", [True, False])
def test_capture(
    margin: float, n_exp: float, d_near: float, d_far: float, captures: bool, near_first: bool
) -> None:
    motion, medium = collision_case([d_near, d_far], capture=margin, n_exp=n_exp)
    # The distances the medium sees are the intended ones (exactly, for the dyadic cases).
    dist = motion.neighbours(0, 1.0)[1]
    np.testing.assert_allclose(dist, [d_near, d_far], rtol=1e-14)
    if d_near == 0.125:
        np.testing.assert_array_equal(dist, [d_near, d_far])
    medium.state.pi[PI.LOG_LINKS] = 1
    first, second = (1, 2) if near_first else (2, 1)
    medium.broadcast(first, 0.000, KIND_BEACON, ())
    medium.broadcast(second, 0.005, KIND_BEACON, ())
    got = drain_all(medium)
    if captures:
        assert got == [1]
        assert outcome(medium, 2) == "collided"
    else:
        assert got == []
        assert outcome(medium, 1) == outcome(medium, 2) == "collided"


def test_capture_is_judged_against_receptions_still_on_the_air_only() -> None:
    """A reception that ended is not hit by one that starts later.

    Receiver 0; A (d = 0.1) on the air over [0, 1), B (d = 0.35) over
    [0.5, 1.5), D (d = 0.05) over [1.2, 2.2). With a 3 dB margin (n = 2),
    A captures B, and D captures B; A and D never overlap, so A and D are
    delivered and only B collides. (Before commit 240a675 the medium compared D
    with A, the survivor of the previous overlap, although A had ended: it
    reported A collided.)
    """
    radio = RadioParams(range=0.4, airtime=1.0, collisions=True, capture=3.0, half_duplex=False)
    pos = [CENTRE, CENTRE + [0.1, 0.0], CENTRE + [0.0, 0.35], CENTRE + [0.0, -0.05]]
    _, medium = make(pos, radio)
    medium.broadcast(1, 0.0, KIND_BEACON, ())
    medium.broadcast(2, 0.5, KIND_BEACON, ())
    medium.broadcast(3, 1.2, KIND_BEACON, ())
    assert drain_all(medium) == [1, 3]
    assert medium.heard_by[0, C["collided"]] == 1


def test_capture_loser_still_jams_a_weaker_later_packet() -> None:
    """A collided reception is still energy on the air: it collides with what overlaps it."""
    radio = RadioParams(range=0.4, airtime=1.0, collisions=True, half_duplex=False)
    pos = [CENTRE, CENTRE + [0.1, 0.0], CENTRE + [0.0, 0.3], CENTRE + [0.0, -0.3]]
    _, medium = make(pos, radio)
    medium.broadcast(1, 0.0, KIND_BEACON, ())  # [0, 1)
    medium.broadcast(2, 0.5, KIND_BEACON, ())  # [0.5, 1.5): collides with 1
    medium.broadcast(3, 1.2, KIND_BEACON, ())  # [1.2, 2.2): overlaps 2 only
    assert drain_all(medium) == []
    assert medium.heard_by[0, C["collided"]] == 3
