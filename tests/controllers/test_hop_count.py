"""The hop-count example controller: its relay rule, its guides and its guidance on hand-made inputs, and a run."""

from __future__ import annotations

import math

import pytest
from helpers import scenario

import eventswarm as es
from eventswarm.config.params import Scenario
from eventswarm.controllers import BEACON, F1, F2, Heard, one_cycle
from eventswarm.controllers.examples.hop_count import (
    HOP,
    UNKNOWN,
    HopCount,
    pack_counts,
    unpack_counts,
)

POLICY = "eventswarm.controllers.examples.hop_count:HopCount"


def make(discount: float = 0.5, max_hops: int = 254) -> HopCount:
    """The controller with these parameters, in the default scenario (ρ = 0.01, ε = 0.05)."""
    return HopCount({"discount": discount, "max_hops": max_hops}, Scenario())


class Fixed:
    """Draws that always give ``u`` (uniform) and ``z`` (normal), to steer a forager's branch."""

    def __init__(self, u: float, z: float = 0.0) -> None:
        self.u, self.z = u, z

    def uniform(self) -> float:
        return self.u

    def normal(self) -> float:
        return self.z


def beacon(to_nest: int, to_target: int, u_nest=(0.0, 0.0), u_target=(0.0, 0.0), sender=1):
    """A beacon's packet as heard."""
    return Heard(HOP(BEACON, pack_counts(to_nest, to_target), *u_nest, *u_target), sender=sender)


def forager(state, vx, vy, sender=9, noise=1.0, counts=(UNKNOWN, UNKNOWN)) -> Heard:
    """A forager's packet as heard."""
    return Heard(HOP(state, pack_counts(*counts), vx, vy, 0.0, 0.0), sender, 0.0, noise)


def test_counts_pack_into_one_field_and_back() -> None:
    assert unpack_counts(pack_counts(3, 200)) == (3, 200)
    assert unpack_counts(pack_counts(UNKNOWN, 0)) == (UNKNOWN, 0)


def test_a_beacon_stores_one_more_than_the_smallest_count_heard() -> None:
    mem = make().memory(0)
    heard = [beacon(3, 7, sender=1), beacon(5, UNKNOWN, sender=2)]
    action = one_cycle(HopCount, role=BEACON, heard=heard, memory=mem)
    # By hand: to 𝒮 1 + min(3, 5) = 4; to 𝒯 1 + 7 = 8 (the unknown count is no path).
    assert (mem.to_nest, mem.to_target) == (4, 8)
    assert action.send.role == BEACON
    assert unpack_counts(action.send.counts) == (4, 8)


def test_a_beacon_in_the_nest_or_the_target_stores_zero() -> None:
    mem = make().memory(0)
    one_cycle(HopCount, role=BEACON, heard=[beacon(3, 5)], in_nest=True, memory=mem)
    assert (mem.to_nest, mem.to_target) == (0, 6)
    one_cycle(HopCount, role=BEACON, heard=[beacon(3, 5)], in_target=True, memory=mem)
    assert (mem.to_nest, mem.to_target) == (4, 0)


def test_a_forager_relays_the_counts_too_from_beacons_and_foragers() -> None:
    mem = make().memory(0)
    heard = [beacon(3, 7, sender=1), forager(F2, 0.0, 0.1, sender=2, counts=(2, UNKNOWN))]
    action = one_cycle(make(), role=F1, heard=heard, memory=mem, draws=Fixed(0.9))
    # By hand: to 𝒮 1 + min(3, 2) = 3, to 𝒯 1 + 7 = 8; its packet carries them.
    assert (mem.to_nest, mem.to_target) == (3, 8)
    assert action.send.role == F1 and unpack_counts(action.send.counts) == (3, 8)
    one_cycle(make(), role=F1, heard=heard, memory=mem, in_target=True, draws=Fixed(0.9))
    assert (mem.to_nest, mem.to_target) == (3, 0)


def test_a_window_without_a_known_count_keeps_the_beacons_own() -> None:
    mem = make().memory(0)
    mem.to_nest, mem.to_target = 6, UNKNOWN
    one_cycle(HopCount, role=BEACON, heard=[forager(F1, 0.1, 0.0)], memory=mem)
    assert (mem.to_nest, mem.to_target) == (6, UNKNOWN)
    one_cycle(HopCount, role=BEACON, heard=[beacon(UNKNOWN, UNKNOWN)], memory=mem)
    assert (mem.to_nest, mem.to_target) == (6, UNKNOWN)


def test_a_count_beyond_max_hops_is_unknown() -> None:
    ctl = make(max_hops=4)
    mem = ctl.memory(0)
    one_cycle(ctl, role=BEACON, heard=[beacon(3, 4)], memory=mem)
    assert (mem.to_nest, mem.to_target) == (4, UNKNOWN)


def test_a_beacon_learns_its_guides_from_the_foragers_that_pass() -> None:
    mem = make().memory(0)
    heard = [forager(F1, 0.2, 0.0, sender=3), forager(F1, 0.0, 0.1, sender=4, noise=2.0)]
    heard.append(forager(F2, 0.0, -0.25, sender=5))
    one_cycle(HopCount, role=BEACON, heard=heard, memory=mem)
    # By hand with ρ = 0.01: u^𝒮 = −ρ · mean(ṽ of F₁) = −0.01 · ((0.2 + 0) / 2, (0 + 2 · 0.1) / 2);
    # u^𝒯 = −ρ · ṽ of the one F₂ = (0, 0.0025).
    assert mem.u_nest == pytest.approx((-0.001, -0.001), abs=1e-15)
    assert mem.u_target == pytest.approx((0.0, 0.0025), abs=1e-15)


def test_an_outbound_forager_follows_the_target_guides_weighted_by_count() -> None:
    heard = [
        beacon(2, 2, u_nest=(-1.0, 0.0), u_target=(0.0, 1.0), sender=1),
        beacon(1, 3, u_nest=(0.0, -1.0), u_target=(1.0, 0.0), sender=2),
    ]
    action = one_cycle(HopCount, role=F1, heard=heard, draws=Fixed(0.9))
    # Counts to 𝒯 2 and 3, discount 0.5: 1 · (0, 1) + 0.5 · (1, 0) → heading atan2(1, 0.5).
    assert action.heading == pytest.approx(math.atan2(1.0, 0.5), abs=1e-12)
    assert action.role == F1 and action.send.role == F1
    lowest = make(discount=0.0)
    assert one_cycle(lowest, role=F1, heard=heard, draws=Fixed(0.9)).heading == pytest.approx(
        math.pi / 2, abs=1e-12
    )
    # Inbound, the same beacons: counts to 𝒮 2 and 1, guides u^𝒮 → 0.5 · (−1, 0) + 1 · (0, −1).
    inbound = one_cycle(HopCount, role=F2, heard=heard, draws=Fixed(0.9))
    assert inbound.heading == pytest.approx(math.atan2(-1.0, -0.5), abs=1e-12)


def test_a_forager_with_no_count_to_its_goal_explores_and_one_with_no_beacon_becomes_one() -> None:
    unknown = [beacon(1, UNKNOWN, u_target=(0.0, 1.0))]
    action = one_cycle(HopCount, role=F1, heard=unknown, heading=0.3, draws=Fixed(0.9, 1.0))
    assert action.heading == pytest.approx(0.3 + 0.25 * 1.0, abs=1e-12)  # turn_std · z
    alone = one_cycle(HopCount, role=F1, heard=[forager(F1, 0.1, 0.0)], in_target=True)
    assert alone.role == BEACON and alone.speed == 0.0
    assert unpack_counts(alone.send.counts) == (UNKNOWN, 0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_the_hop_count_swarm_completes_trips_and_beats_a_random_walk(seed: int) -> None:
    # The paper's world with 60 robots for 300 s (the guides take about a minute to form):
    # the gradient must guide the swarm to at least 1.5 times the round trips of the same
    # robots walking at random (same seed, same world; measured 2.2 and 2.3 times).
    overrides = ("run.duration=300", "swarm.n=60")
    hop = es.simulate(scenario("hop-count", *overrides), seed=seed).metrics
    walk = es.simulate(scenario("paper-obstacle", *overrides, "policy=random-walk"), seed=seed)
    assert hop["policy"] == POLICY
    assert hop["round_trips"] >= 1.5 * walk.metrics["round_trips"] > 0
