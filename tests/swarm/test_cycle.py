"""One cycle of each control law: a hand-built situation in, state and packet out.

Every expected value is worked out here from the paper's equations (Section III
of Adams, Jarne Ornia & Mazo), with the numbers of the situation, not from
:mod:`eventswarm.model.equations`. The tests reach the simulator only through
``helpers.cycle_harness``.

Parameters are set away from Table I and from each other (λ = 0.7, r = 2,
ρ = 0.1, turn std 0.3) so that using one in place of another shows.

Over whole runs, the goal reward γ is paid at the arrivals (Algorithm 2's order), whatever the
body: a forager that reaches its goal switches state and broadcasts the reward of its new state
from inside the goal region, so γ = r. ``rewards.arrivals`` counts the switches F₁ → F₂ in 𝒯 and
F₂ → F₁ in 𝒮; ``rewards.paid`` those whose next forager packet carried γ = r.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from helpers import scenario
from helpers.cycle_harness import Cycle

from eventswarm.model.states import BEACON, F1, F2
from eventswarm.run import simulate

LAM, R, RHO, TURN, EPS = 0.7, 2.0, 0.1, 0.3, 0.05
PARAMS = (
    f"algorithm.lam={LAM}",
    f"algorithm.r={R}",
    f"algorithm.rho={RHO}",
    f"algorithm.turn_std={TURN}",
    f"algorithm.eps={EPS}",
)
#: A point of the open arena far from the nest, the target and the walls.
MIDDLE = (1.5, 1.25)
#: Beacon packets of two beacons, as (ω^{F1}, ω^{F2}), (u^{F1}, u^{F2}), μ.
B1 = ((0.3, 0.9), ((0.2, -0.1), (-0.3, 0.4)), 1.1)
B2 = ((0.6, 0.2), ((-0.5, 0.3), (0.1, 0.6)), 0.9)


def angle_diff(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2.0 * math.pi) - math.pi)


def world(policy: str = "self-guided", *overrides: str) -> Cycle:
    return Cycle(policy, 12, *PARAMS, *overrides)


def forager_hearing(
    state: int, xy=MIDDLE, heading: float = 0.4, beacons=(B1, B2), *overrides: str
) -> Cycle:
    c = world("self-guided", *overrides)
    c.place(0, xy, state, heading)
    for k, (w, u, mu) in enumerate(beacons, start=1):
        c.hear_beacon(0, sender=k, w=w, u=u, mu=mu)
    return c


# -- the forager's reward Δ (eq:rew and γ) ----------------------------------------------


@pytest.mark.parametrize(
    ("state", "expected"),
    [
        # Δ^{F1} = λ max(|1.1|·0.3, |0.9|·0.6) = 0.7 · 0.54
        (F1, 0.7 * 0.54),
        # Δ^{F2} = λ max(|1.1|·0.9, |0.9|·0.2) = 0.7 · 0.99
        (F2, 0.7 * 0.99),
    ],
)
def test_reward_outside_the_regions_is_the_discounted_best_weight_of_the_own_state(state, expected):
    c = forager_hearing(state)
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    out = c.step(0)
    assert out.kind == "forager"
    assert out.payload[0] == state
    assert out.payload[1] == pytest.approx(expected, rel=1e-12)


def test_reward_uses_the_magnitude_of_the_noise():
    # ω̃ = |μ| ω: μ = −1.5 on ω^{F1} = 0.4 gives 0.6, the best of the two.
    c = forager_hearing(
        F1, beacons=(((0.4, 0.1), ((0, 0), (1, 0)), -1.5), ((0.5, 0.1), ((0, 0), (1, 0)), 1.0))
    )
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    assert c.step(0).payload[1] == pytest.approx(LAM * 0.6, rel=1e-12)


@pytest.mark.parametrize(
    ("state", "region", "sent", "gamma", "best_own"),
    [
        (F1, "nest", F1, R, 0.54),  # F1 in 𝒮: stays F1, γ = r
        (F2, "target", F2, R, 0.99),  # F2 in 𝒯: stays F2, γ = r
        # Algorithm 2's order: the transition is checked first, so a forager that
        # reaches its goal switches, then rewards the new state's weights with γ = r.
        (F1, "target", F2, R, 0.99),  # F1 reaches 𝒯: Δ^{F2} = r + λ max ω̃^{F2}
        (F2, "nest", F1, R, 0.54),  # F2 reaches 𝒮: Δ^{F1} = r + λ max ω̃^{F1}
    ],
)
def test_reward_in_the_regions(state, region, sent, gamma, best_own):
    probe = world()
    xy = probe.nest if region == "nest" else probe.target
    c = forager_hearing(state, xy=xy)
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    out = c.step(0)
    # The packet carries the state the reward is for: the one the robot is in after the check.
    assert out.payload[0] == sent
    assert out.payload[1] == pytest.approx(gamma + LAM * best_own, rel=1e-12)


def test_the_region_edge_counts_as_inside():
    probe = world()
    x, y = probe.target
    c = forager_hearing(F2, xy=(x - probe.target_radius * (1 - 1e-9), y))
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    assert c.step(0).payload[1] == pytest.approx(R + LAM * 0.99, rel=1e-12)
    c = forager_hearing(F2, xy=(x - probe.target_radius * (1 + 1e-6), y))
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    assert c.step(0).payload[1] == pytest.approx(LAM * 0.99, rel=1e-12)


# -- the forager's velocity in its packet ------------------------------------------------


def test_forager_sends_its_displacement_over_the_elapsed_motion_time():
    c = forager_hearing(F1)
    c.moved(0, from_xy=(MIDDLE[0] - 0.1, MIDDLE[1] + 0.04), since=0.2, now=0.6)
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    out = c.step(0)
    assert out.payload[2:] == pytest.approx((0.1 / 0.4, -0.04 / 0.4), rel=1e-9)


def test_forager_sends_its_heading_velocity_when_asked():
    c = forager_hearing(F2, MIDDLE, 2.0, (B1, B2), 'algorithm.velocity_signal="heading"')
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    v0 = c.scenario.motion.v0
    assert c.step(0).payload[2:] == pytest.approx(
        (v0 * math.cos(2.0), v0 * math.sin(2.0)), rel=1e-12
    )


# -- the forager's heading: guidance, exploration, turnaround --------------------------------


@pytest.mark.parametrize("state", [F1, F2])
def test_guidance_follows_the_weighted_guides_of_the_opposite_state(state):
    c = forager_hearing(state)
    c.controlled_draws(uniforms=[EPS + 0.01], normals=[])
    out = c.step(0)
    if state == F1:
        # Σ ω̃^{F2} u^{F2} = 1.1·0.9·(−0.3, 0.4) + 0.9·0.2·(0.1, 0.6)
        gx, gy = 0.99 * -0.3 + 0.18 * 0.1, 0.99 * 0.4 + 0.18 * 0.6
    else:
        # Σ ω̃^{F1} u^{F1} = 1.1·0.3·(0.2, −0.1) + 0.9·0.6·(−0.5, 0.3)
        gx, gy = 0.33 * 0.2 + 0.54 * -0.5, 0.33 * -0.1 + 0.54 * 0.3
    assert angle_diff(out.heading, math.atan2(gy, gx)) < 1e-12
    assert out.speed == c.scenario.motion.v0
    assert out.state == state
    assert out.normals_drawn == 0


@pytest.mark.parametrize("state", [F1, F2])
def test_exploration_with_probability_eps_turns_by_the_drawn_angle(state):
    c = forager_hearing(state, MIDDLE, 0.4)
    c.controlled_draws(uniforms=[EPS - 0.01], normals=[0.8])
    out = c.step(0)
    # α̃ = α + α_u with α_u = turn_std · N(0, 1) = 0.3 · 0.8
    assert angle_diff(out.heading, 0.4 + TURN * 0.8) < 1e-12
    assert (out.uniforms_drawn, out.normals_drawn) == (1, 1)


def test_exploration_wraps_the_heading():
    c = forager_hearing(F1, MIDDLE, 3.0)
    c.controlled_draws(uniforms=[0.0], normals=[2.0])
    out = c.step(0)
    assert -math.pi <= out.heading < math.pi
    assert angle_diff(out.heading, 3.0 + TURN * 2.0) < 1e-12


def test_undefined_guidance_gives_a_random_move():
    # Every ω̃^{F2} below w_min = 1e-6: guidance is undefined.
    tiny = (((0.5, 1e-8), ((1, 0), (1, 0)), 1.0), ((0.7, 2e-7), ((0, 1), (0, 1)), 1.0))
    c = forager_hearing(F1, MIDDLE, 1.0, tiny)
    c.controlled_draws(uniforms=[0.9], normals=[-0.5])
    out = c.step(0)
    assert angle_diff(out.heading, 1.0 - TURN * 0.5) < 1e-12
    assert out.normals_drawn == 1


def test_guidance_at_the_smallest_defined_weight():
    # The largest ω̃^{F2} is 2e-6 ≥ w_min: guidance is defined, along its u^{F2}.
    c = forager_hearing(F1, MIDDLE, 1.0, (((0.5, 2e-6), ((1, 0), (0, -1)), 1.0),))
    c.controlled_draws(uniforms=[0.9], normals=[0.7])
    out = c.step(0)
    assert angle_diff(out.heading, -math.pi / 2) < 1e-12
    assert out.normals_drawn == 0


@pytest.mark.parametrize(("state", "region", "new"), [(F1, "target", F2), (F2, "nest", F1)])
def test_reaching_the_sought_region_turns_the_forager_around(state, region, new):
    probe = world()
    xy = probe.nest if region == "nest" else probe.target
    c = forager_hearing(state, xy, 0.4)
    c.controlled_draws(uniforms=[0.0], normals=[1.0])  # would explore, were it not turning
    out = c.step(0)
    assert out.state == new
    assert angle_diff(out.heading, 0.4 + math.pi) < 1e-12
    assert out.normals_drawn == 0


@pytest.mark.parametrize(("state", "region"), [(F1, "nest"), (F2, "target")])
def test_the_region_left_behind_does_not_turn_the_forager(state, region):
    probe = world()
    xy = probe.nest if region == "nest" else probe.target
    c = forager_hearing(state, xy, 0.4)
    c.controlled_draws(uniforms=[0.0], normals=[1.0])
    out = c.step(0)
    assert out.state == state
    assert angle_diff(out.heading, 0.4 + TURN) < 1e-12


@pytest.mark.parametrize(("state", "region", "new"), [(F1, "target", F2), (F2, "nest", F1)])
def test_a_forager_that_turned_around_may_still_become_a_beacon_and_read_forager_packets(
    state, region, new
):
    """After its switch, a forager still keeps forager packets that end at its next cycle.

    In sync mode a forager that becomes a beacon at the very instant a forager packet is
    sent reads that packet in its first window as a beacon, whichever robot runs first.
    """
    probe = world()
    xy = probe.nest if region == "nest" else probe.target
    c = forager_hearing(state, xy, 0.4)
    c.place(2, (xy[0] + 0.1, xy[1]), new, 0.0)
    c.controlled_draws(uniforms=[0.9], normals=[])
    assert c.step(0, t=1.0).state == new
    period = c.world.robots[0].period
    # Its next cycle is at 1 + τ: a packet sent then belongs to the window after it.
    c.forager_broadcast(2, at=1.0 + period, state=F1, delta=0.5)
    assert c.step(0, t=1.0 + period).state == BEACON  # no beacon heard
    out = c.step(0, t=1.0 + 2 * period)
    assert out.w[0] == pytest.approx(RHO * 0.5, rel=1e-12)
    assert out.w[1] == 0.0


# -- becoming a beacon ---------------------------------------------------------------------


@pytest.mark.parametrize("state", [F1, F2])
@pytest.mark.parametrize("where", ["middle", "nest", "target"])
def test_a_forager_that_hears_no_beacon_becomes_one(state, where):
    c = world()
    xy = {"middle": MIDDLE, "nest": c.nest, "target": c.target}[where]
    c.place(0, xy, state, 0.4)
    out = c.step(0)
    assert out.state == BEACON
    assert out.speed == 0.0
    assert out.w == (0.0, 0.0) and out.u == ((0.0, 0.0), (0.0, 0.0))
    assert out.kind == "beacon" and out.payload == (0.0,) * 6


def test_a_new_beacon_is_spurious_only_if_a_beacon_is_within_range():
    c = world()
    delta = c.scenario.radio.range
    c.place(0, MIDDLE, F1)
    c.place(1, (MIDDLE[0] + delta * 1.01, MIDDLE[1]), BEACON)
    c.step(0)
    assert c.spurious["total"] == 0
    c.place(2, (MIDDLE[0] - delta * 0.99, MIDDLE[1]), F2)
    c.place(3, (MIDDLE[0] - delta * 1.98, MIDDLE[1]), BEACON)
    c.step(2)
    assert c.spurious["total"] == 1


def test_a_packet_from_a_forager_does_not_count_as_a_beacon_heard():
    c = world()
    c.place(0, MIDDLE, F1)
    c.hear_forager(0, sender=1, state=F1, delta=0.5, v=(0.1, 0.0))
    assert c.step(0).state == BEACON


# -- beacons: Algorithm 1 ----------------------------------------------------------------


W0, U0 = (0.3, 0.6), ((0.1, -0.2), (-0.05, 0.15))


def beacon(*overrides: str) -> Cycle:
    c = world("self-guided", *overrides)
    c.place(0, MIDDLE, BEACON)
    c.set_beacon(0, W0, U0)
    return c


def test_a_beacon_broadcasts_its_weights_then_its_guides():
    c = beacon()
    out = c.step(0)
    assert out.state == BEACON and out.kind == "beacon"
    # (ω^{F1}, ω^{F2}, u^{F1}_x, u^{F1}_y, u^{F2}_x, u^{F2}_y)
    assert out.payload == (0.3, 0.6, 0.1, -0.2, -0.05, 0.15)


def test_a_beacon_updates_the_weight_and_guide_of_each_state_from_its_own_foragers():
    c = beacon()
    c.hear_forager(0, sender=1, state=F1, delta=0.5, v=(0.2, 0.1), mu=1.1)
    c.hear_forager(0, sender=2, state=F1, delta=0.9, v=(0.1, -0.2), mu=0.8)
    c.hear_forager(0, sender=3, state=F2, delta=0.4, v=(-0.2, 0.05), mu=1.2)
    out = c.step(0)
    # eq:wupdate: ω ← (1 − ρ) ω + ρ · mean Δ
    w1 = 0.9 * 0.3 + 0.1 * (0.5 + 0.9) / 2
    w2 = 0.9 * 0.6 + 0.1 * 0.4
    # eq:nupdate: u ← (1 − ρ) u − ρ · mean μ v
    u1 = (
        0.9 * 0.1 - 0.1 * (1.1 * 0.2 + 0.8 * 0.1) / 2,
        0.9 * -0.2 - 0.1 * (1.1 * 0.1 + 0.8 * -0.2) / 2,
    )
    u2 = (0.9 * -0.05 - 0.1 * 1.2 * -0.2, 0.9 * 0.15 - 0.1 * 1.2 * 0.05)
    assert out.w == pytest.approx((w1, w2), rel=1e-12)
    assert out.u[0] == pytest.approx(u1, rel=1e-12)
    assert out.u[1] == pytest.approx(u2, rel=1e-12)
    assert out.payload == pytest.approx((w1, w2, *u1, *u2), rel=1e-12)


@pytest.mark.parametrize("heard", [F1, F2])
def test_a_beacon_keeps_the_values_of_a_state_it_heard_no_forager_of(heard):
    c = beacon()
    c.hear_forager(0, sender=1, state=heard, delta=1.5, v=(0.2, 0.1))
    out = c.step(0)
    kept = 2 - heard  # index of the state not heard
    assert out.w[kept] == W0[kept]
    assert out.u[kept] == U0[kept]
    assert out.w[heard - 1] != W0[heard - 1]


def test_a_beacon_ignores_beacon_packets():
    c = beacon()
    c.hear_beacon(0, sender=1, w=(5.0, 5.0), u=((1, 1), (1, 1)))
    out = c.step(0)
    assert out.w == W0 and out.u == U0


def test_a_beacon_uses_the_latest_packet_of_a_forager_heard_twice():
    c = beacon()
    c.hear_forager(0, sender=1, state=F1, delta=0.2, v=(0.0, 0.0), at=0.1)
    c.hear_forager(0, sender=1, state=F1, delta=0.8, v=(0.0, 0.0), at=0.6)
    out = c.step(0)
    assert out.w[0] == pytest.approx(0.9 * 0.3 + 0.1 * 0.8, rel=1e-12)


#: Seven Δ whose subset means differ between subset sizes (√p / 10 for the first primes).
DELTAS = (0.141421, 0.173205, 0.223607, 0.264575, 0.331662, 0.360555, 0.412311)


def test_the_cap_keeps_the_first_signals_when_asked():
    c = beacon('algorithm.cap_policy="first"')
    for k, d in enumerate(DELTAS):
        c.hear_forager(0, sender=k + 1, state=F1, delta=d, v=(0.0, 0.0), at=0.1 * (k + 1))
    out = c.step(0)
    # max_signals = 5 of Table I: the five earliest.
    assert out.w[0] == pytest.approx(0.9 * 0.3 + 0.1 * sum(DELTAS[:5]) / 5, rel=1e-12)


@pytest.mark.parametrize("cap", [1, 4, 5, 6, 7, 8])
def test_the_random_cap_keeps_exactly_max_signals(cap):
    # The kept Δ are unknown, their number is not: some subset of size
    # min(cap, 7) must give the new weight, and no subset of another size.
    c = beacon(f"algorithm.max_signals={cap}")
    for k, d in enumerate(DELTAS):
        c.hear_forager(0, sender=k + 1, state=F1, delta=d, v=(0.0, 0.0), at=0.1 * (k + 1))
    w = c.step(0).w[0]
    sizes = {
        size
        for size in range(1, len(DELTAS) + 1)
        for sub in itertools.combinations(DELTAS, size)
        if math.isclose(w, 0.9 * 0.3 + 0.1 * sum(sub) / size, rel_tol=1e-12)
    }
    assert sizes == {min(cap, len(DELTAS))}


def test_no_cap_keeps_every_signal():
    c = beacon("algorithm.max_signals=0")
    for k, d in enumerate(DELTAS):
        c.hear_forager(0, sender=k + 1, state=F2, delta=d, v=(0.0, 0.0))
    assert c.step(0).w[1] == pytest.approx(0.9 * 0.6 + 0.1 * sum(DELTAS) / 7, rel=1e-12)


def test_a_forager_is_not_capped():
    # Seven beacons heard, max_signals = 5: the best weight is the seventh's,
    # and the guidance sums the guides of all seven.
    c = world()
    c.place(0, MIDDLE, F1)
    guides = [(math.cos(0.4 * k), math.sin(0.4 * k)) for k in range(7)]
    for k in range(7):
        c.hear_beacon(
            0,
            sender=k + 1,
            w=(0.1 * (k + 1), 0.1 * (k + 1)),
            u=((0, 0), guides[k]),
            at=0.1 * (k + 1),
        )
    c.controlled_draws(uniforms=[0.9], normals=[])
    out = c.step(0)
    assert out.payload[1] == pytest.approx(LAM * 0.7, rel=1e-12)
    gx = sum(0.1 * (k + 1) * guides[k][0] for k in range(7))
    gy = sum(0.1 * (k + 1) * guides[k][1] for k in range(7))
    assert angle_diff(out.heading, math.atan2(gy, gx)) < 1e-12


def test_the_random_cap_keeps_a_uniform_subset():
    # Each of 7 signals survives a cap of 5 with probability 5/7. Which five
    # were kept is read back from the new weight (the subset means of DELTAS
    # are distinct). 1400 windows: the standard error of each share is 0.012;
    # the tolerance is 5 of them.
    trials = 1400
    subsets = list(itertools.combinations(range(7), 5))
    kept = [0] * 7
    c = beacon()
    for _ in range(trials):
        c.set_beacon(0, W0, U0)
        for k, d in enumerate(DELTAS):
            c.hear_forager(0, sender=k + 1, state=F1, delta=d, v=(0.0, 0.0), at=0.1 * (k + 1))
        mean = (c.step(0).w[0] - 0.9 * 0.3) / 0.1
        sub = next(
            s for s in subsets if math.isclose(mean, sum(DELTAS[j] for j in s) / 5, rel_tol=1e-9)
        )
        for j in sub:
            kept[j] += 1
    se = math.sqrt((5 / 7) * (2 / 7) / trials)
    for j in range(7):
        assert abs(kept[j] / trials - 5 / 7) < 5 * se, (j, kept)


# -- the random-walk baseline ----------------------------------------------------------------


def test_random_walk_turns_by_the_drawn_angle_and_stays_silent():
    c = world("random-walk")
    c.place(0, MIDDLE, F2, -1.0)
    c.controlled_draws(uniforms=[], normals=[0.6])
    out = c.step(0)
    assert out.kind is None
    assert out.state == F2
    assert angle_diff(out.heading, -1.0 + TURN * 0.6) < 1e-12


@pytest.mark.parametrize(
    ("state", "region", "new", "turn"),
    [
        (F1, "target", F2, math.pi),  # the sought region: v ← −v
        (F2, "nest", F1, math.pi),
        (F1, "nest", F1, TURN * 1.0),  # the region left behind: a random turn
        (F2, "target", F2, TURN * 1.0),
    ],
)
def test_random_walk_at_the_regions(state, region, new, turn):
    c = world("random-walk")
    xy = c.nest if region == "nest" else c.target
    c.place(0, xy, state, 0.4)
    c.controlled_draws(uniforms=[], normals=[1.0])
    out = c.step(0)
    assert out.state == new
    assert angle_diff(out.heading, 0.4 + turn) < 1e-12


def test_a_random_walker_never_becomes_a_beacon():
    c = world("random-walk")
    c.place(0, MIDDLE, F1)
    c.controlled_draws(uniforms=[], normals=[0.0])
    assert c.step(0).state == F1


# -- static robots ---------------------------------------------------------------------------


def test_a_static_robot_broadcasts_a_packet_of_zeros_and_does_not_learn():
    c = world("static")
    c.place(0, MIDDLE, BEACON, 0.7)
    c.hear_beacon(0, sender=1, w=(0.9, 0.9), u=((1, 0), (0, 1)))
    c.hear_forager(0, sender=2, state=F1, delta=3.0, v=(0.2, 0.0))
    out = c.step(0)
    assert out.state == BEACON and out.speed == 0.0 and out.heading == 0.7
    # A static robot holds no weights (it never learns): its beacon packet is zeros.
    assert out.kind == "beacon" and out.payload == (0.0,) * 6
    assert out.w == (0.0, 0.0) and out.u == ((0.0, 0.0), (0.0, 0.0))


# -- spurious beacons by cause ---------------------------------------------------------------


def spurious_after(broadcast_at: float | None, forager_xy_then, *overrides: str) -> dict[str, int]:
    """A beacon 0.3 m from a forager that hears nothing by its cycle at t = 1 s (τ = 1 s)."""
    c = world("self-guided", *overrides)
    c.place(1, (MIDDLE[0] + 0.3, MIDDLE[1]), BEACON)
    c.place(0, forager_xy_then, F1)
    if broadcast_at is not None:
        c.broadcast(1, broadcast_at)
    c.move(0, MIDDLE)
    out = c.step(0, t=1.0)
    assert out.state == BEACON
    return c.spurious


def test_a_beacon_packet_lost_in_range_makes_a_channel_spurious_beacon():
    assert spurious_after(0.5, MIDDLE, "radio.loss=1.0") == {
        "total": 1,
        "channel": 1,
        "motion": 0,
        "other": 0,
    }


def test_a_beacon_packet_sent_while_out_of_range_makes_a_motion_spurious_beacon():
    far = (MIDDLE[0] - 0.3, MIDDLE[1])  # 0.6 m from the beacon, δ = 0.4 m
    assert spurious_after(0.5, far) == {"total": 1, "channel": 0, "motion": 1, "other": 0}
    # Lost or not, a packet sent while out of range is no channel failure.
    assert spurious_after(0.5, far, "radio.loss=1.0")["motion"] == 1


def test_a_beacon_that_sent_nothing_in_the_window_makes_an_other_spurious_beacon():
    assert spurious_after(None, MIDDLE) == {"total": 1, "channel": 0, "motion": 0, "other": 1}
    # A packet lost before the window (t − τ, t) does not count either.
    assert spurious_after(-0.01, MIDDLE, "radio.loss=1.0") == {
        "total": 1,
        "channel": 0,
        "motion": 0,
        "other": 1,
    }
    # Nor does one sent at the instant of the decision: it belongs to the next window.
    assert spurious_after(1.0, MIDDLE, "radio.loss=1.0")["other"] == 1


def test_a_packet_of_the_window_still_counts_when_the_beacon_sends_again_at_the_decision():
    c = world("self-guided", "radio.loss=1.0")
    c.place(1, (MIDDLE[0] + 0.3, MIDDLE[1]), BEACON)
    c.place(0, MIDDLE, F1)
    c.broadcast(1, 0.5)
    c.broadcast(1, 1.0)  # the same instant as the forager's cycle: the next window's
    c.step(0, t=1.0)
    assert c.spurious == {"total": 1, "channel": 1, "motion": 0, "other": 0}


def test_the_window_starts_one_period_before_the_cycle():
    assert spurious_after(0.0, MIDDLE, "radio.loss=1.0")["channel"] == 1


# -- the named choices of the exploration turn and of the arrival packet --------------------


@pytest.mark.parametrize(
    ("u", "alpha_u"), [(0.2, 0.6 * math.pi), (0.0, math.pi), (0.75, -0.5 * math.pi)]
)
def test_a_uniform_exploration_turn_is_drawn_from_the_uniform_pool(u, alpha_u):
    # algorithm.turn = "uniform": α_u = π(1 − 2U), U ~ U[0, 1), on (−π, π]; no normal draw.
    c = forager_hearing(F1, MIDDLE, 0.4, (B1, B2), 'algorithm.turn="uniform"')
    c.controlled_draws(uniforms=[EPS - 0.01, u], normals=[0.8])
    out = c.step(0)
    assert angle_diff(out.heading, 0.4 + alpha_u) < 1e-12
    assert (out.uniforms_drawn, out.normals_drawn) == (2, 0)


@pytest.mark.parametrize(("rule", "factor"), [("inbound", 1.0), ("none", 0.0), ("outbound", -1.0)])
@pytest.mark.parametrize(("state", "region"), [(F1, "target"), (F2, "nest")])
def test_the_arrival_packet_carries_the_velocity_its_reading_names(rule, factor, state, region):
    probe = world()
    x, y = probe.target if region == "target" else probe.nest
    c = forager_hearing(state, (x, y), 0.4, (B1, B2), f'algorithm.arrival_velocity="{rule}"')
    c.moved(0, from_xy=(x - 0.1, y + 0.04), since=0.2, now=0.6)
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    out = c.step(0)
    assert out.payload[0] == 3 - state  # the arrival packet, tagged with the new state
    inbound = (0.1 / 0.4, -0.04 / 0.4)
    assert out.payload[2:] == pytest.approx(tuple(factor * v for v in inbound), rel=1e-9, abs=0)


@pytest.mark.parametrize("rule", ["none", "outbound"])
def test_packets_without_an_arrival_carry_the_displacement_whatever_the_reading(rule):
    c = forager_hearing(F1, MIDDLE, 0.4, (B1, B2), f'algorithm.arrival_velocity="{rule}"')
    c.moved(0, from_xy=(MIDDLE[0] - 0.1, MIDDLE[1] + 0.04), since=0.2, now=0.6)
    c.controlled_draws(uniforms=[0.9], normals=[0.0])
    assert c.step(0).payload[2:] == pytest.approx((0.1 / 0.4, -0.04 / 0.4), rel=1e-9)


def test_random_walk_turns_uniformly_when_asked():
    c = world("random-walk", 'algorithm.turn="uniform"')
    c.place(0, MIDDLE, F2, -1.0)
    c.controlled_draws(uniforms=[0.2], normals=[0.6])
    out = c.step(0)
    assert angle_diff(out.heading, -1.0 + 0.6 * math.pi) < 1e-12
    assert (out.uniforms_drawn, out.normals_drawn) == (1, 0)


SEEDS = range(3)


@pytest.mark.parametrize("body", ["particle", "disc"])
def test_nearly_every_arrival_is_rewarded(body):
    """paper-obstacle, N = 100, T = 150 s, seeds 0–2: paid ≥ 0.95 × arrivals in every seed.

    Under the order that checked the transition after the reward, γ was paid
    at about one arrival in six with point bodies.
    """
    sc = scenario("paper-obstacle", f'motion.body="{body}"', "run.duration=150.0")
    for seed in SEEDS:
        r = simulate(sc, seed)
        arrivals, paid = r.metrics["rewards.arrivals"], r.metrics["rewards.paid"]
        # Every arrival is a switch in the trip log (the log is written in Python,
        # from the state changes the events report).
        switches = int(((r.trips["from"] == 1) & (r.trips["to"] == 2)).sum()) + int(
            ((r.trips["from"] == 2) & (r.trips["to"] == 1)).sum()
        )
        assert arrivals == switches > 50, (seed, arrivals, switches)
        assert paid >= 0.95 * arrivals, (body, seed, paid, arrivals)


def test_policies_without_rewards_report_none():
    r = simulate(scenario("paper-obstacle", 'policy="random-walk"', "run.duration=30.0"), 0)
    assert r.metrics["rewards.arrivals"] is None
    assert r.metrics["rewards.paid"] is None
    assert r.metrics["rewards.processed"] is None


#: Arrivals this close to T may have their packet still unread at T: a beacon reads what it
#: heard at its next cycle (τ = 1 s, drifting clocks), and what is left at T is counted as
#: delivered when the buffers are emptied.
END_MARGIN = 3.0


def _processed_oracle(r) -> tuple[int, int, int, int]:
    """Arrivals whose packet sent at the switch reached a beacon, from the trip and link logs.

    Independent of the counter: an arrival of robot i at t is a switch F₁ ↔ F₂ in the trip
    log; its packet with γ = r leaves in the same event, at t. The arrival counts if the link
    log holds a reception of i's packet sent at t, delivered (not lost, collided or capped),
    at a robot that was a beacon then (its first change of state to beacon at or before t;
    beacons stay beacons in these runs: no extensions, no faults). Returns that count over
    all arrivals and over those before T − END_MARGIN, and the two numbers of arrivals.
    """
    trips, links = r.trips, r.links
    switch = ((trips["from"] == F1) & (trips.to == F2)) | ((trips["from"] == F2) & (trips.to == F1))
    arrivals = trips[switch]
    became = trips[trips.to == BEACON].groupby("robot").t.min().to_dict()
    delivered = links[links.cause == "delivered"]
    heard = delivered.groupby(["sender", "t"]).receiver.apply(list).to_dict()
    early_end = r.scenario.run.duration - END_MARGIN
    count = early = 0
    for robot, t in zip(arrivals.robot, arrivals.t, strict=True):
        if any(became.get(j, np.inf) <= t for j in heard.get((robot, t), [])):
            count += 1
            early += int(t < early_end)
    return count, early, len(arrivals), int((arrivals.t < early_end).sum())


@pytest.mark.parametrize(("loss", "mode"), [(0.0, "async"), (0.15, "sync")])
def test_processed_rewards_are_the_arrivals_whose_packet_a_beacon_read(loss, mode):
    """paper-obstacle, N = 100, T = 100 s, seeds 0–1, an ideal channel and a lossy one.

    ``rewards.processed`` lies between the count rebuilt from the trip and link logs over
    the arrivals before T − 3 s and that count over all arrivals (an arrival's packet read by
    no beacon by T, or superseded in a beacon's window by a later packet of the same robot,
    is delivered but not processed). On the lossy channel some arrivals' packets, well
    before T, reached no beacon: the count falls below the arrivals for the channel's sake.
    On the ideal one it is close to them. Sync clocks on the lossy channel: one packet per
    robot and window, so no packet is superseded.
    """
    sc = scenario(
        "paper-obstacle",
        "run.duration=100.0",
        "run.log_links=true",
        f"radio.loss={loss}",
        f'clock.mode="{mode}"',
    )
    for seed in range(2):
        r = simulate(sc, seed)
        m = r.metrics
        arrivals, paid, processed = m["rewards.arrivals"], m["rewards.paid"], m["rewards.processed"]
        every, early, switches, early_switches = _processed_oracle(r)
        assert switches == arrivals > 10, (seed, switches, arrivals)
        assert processed <= paid <= arrivals
        assert early - (arrivals - paid) <= processed <= every, (
            loss,
            seed,
            early,
            processed,
            every,
        )
        if loss > 0:
            assert early < early_switches, (seed, early, early_switches)
        else:
            assert processed >= 0.85 * arrivals, (seed, processed, arrivals)
