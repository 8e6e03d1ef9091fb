"""The goal reward γ is paid at the arrivals (Algorithm 2's order), whatever the body.

A forager that reaches its goal switches state and, in Algorithm 2's order,
broadcasts the reward of its new state from inside the goal region, so
γ = r. ``rewards.arrivals`` counts the switches F₁ → F₂ in 𝒯 and F₂ → F₁ in 𝒮;
``rewards.paid`` those whose next forager packet carried γ = r.
"""

from __future__ import annotations

import pytest
from conftest import scenario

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
