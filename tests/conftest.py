from __future__ import annotations

from pathlib import Path

import pytest

from eventswarm.params import Scenario
from eventswarm.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


def scenario(name: str, *overrides: str) -> Scenario:
    """Load a shipped scenario with overrides."""
    sc, _ = load_scenario(SCENARIOS / f"{name}.toml", overrides)
    return sc


@pytest.fixture
def small_obstacle() -> Scenario:
    """A short, small paper-obstacle run (a few tenths of a second to simulate)."""
    return scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0")
