"""The paper's swarm written through the public API gives the compiled policy's results, bit for bit."""

from __future__ import annotations

import pytest
from helpers import scenario

import eventswarm as es

PYTHON = "eventswarm.controllers.self_guided_python:SelfGuidedPython"
#: What differs by construction: the policy's name, the wall time, and the three counts the
#: compiled kernel keeps of the packet it prepares with γ = r (null for a Python controller).
OWN = {"policy", "sim.wall_s", "rewards.arrivals", "rewards.paid", "rewards.processed"}


def _both(name: str, seed: int, *overrides: str) -> tuple[dict, dict, es.RunResult, es.RunResult]:
    compiled = es.simulate(scenario(name, *overrides), seed=seed)
    python = es.simulate(scenario(name, *overrides, f"policy={PYTHON}"), seed=seed)
    return compiled.metrics, python.metrics, compiled, python


def _same(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    differ = {k: (a[k], b[k]) for k in a if k not in OWN and a[k] != b[k]}
    assert differ == {}
    assert b["rewards.arrivals"] is None and a["rewards.arrivals"] is not None


@pytest.mark.parametrize(
    ("name", "seed", "overrides"),
    [
        ("paper-obstacle", 1, ("run.duration=60",)),
        ("paper-open", 2, ("run.duration=60",)),
        # The rest of the rules: sync clocks, a capped "first" drain, heading signals,
        # uniform turns, outbound arrival velocities, loss and collisions on the air.
        (
            "paper-open",
            3,
            (
                "run.duration=50",
                "clock.mode=sync",
                "algorithm.cap_policy=first",
                "algorithm.velocity_signal=heading",
                "algorithm.turn=uniform",
                "algorithm.arrival_velocity=outbound",
                "radio.loss=0.2",
                "radio.airtime=0.004",
            ),
        ),
    ],
)
def test_python_self_guided_matches_the_compiled_policy(
    name: str, seed: int, overrides: tuple[str, ...]
) -> None:
    a, b, ra, rb = _both(name, seed, *overrides)
    _same(a, b)
    assert a["sim.cycles"] > 1000 and a["radio.sent"] > 1000
    # The records too: every switch of the trip log, and the beacons' weights at every snapshot.
    assert ra.trips.equals(rb.trips)
    assert (ra.snapshots["weights"] == rb.snapshots["weights"]).all()


@pytest.mark.slow
@pytest.mark.parametrize(("name", "seed"), [("paper-obstacle", 5), ("paper-open", 6)])
def test_python_self_guided_matches_over_a_whole_run(name: str, seed: int) -> None:
    a, b, ra, rb = _both(name, seed)
    _same(a, b)
    assert a["t_conv"] is not None
    assert ra.timeseries.drop(columns=[]).equals(rb.timeseries)
