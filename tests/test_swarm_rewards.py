"""The goal reward γ is paid at the arrivals (Algorithm 2's order), whatever the body.

A forager that reaches its goal switches state and, in Algorithm 2's order,
broadcasts the reward of its new state from inside the goal region, so
γ = r. ``rewards.arrivals`` counts the switches F₁ → F₂ in 𝒯 and F₂ → F₁ in 𝒮;
``rewards.paid`` those whose next forager packet carried γ = r.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import scenario

from eventswarm.model.states import BEACON, F1, F2
from eventswarm.run import simulate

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
