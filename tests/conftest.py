from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import load_scenario

# The same examples on every run, so that a test run is reproducible; run
# with HYPOTHESIS_PROFILE=explore to search for new cases.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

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


def saved_figures(monkeypatch) -> list:
    """Record every matplotlib Figure that is saved (the figures draw without pyplot)."""
    from matplotlib.figure import Figure

    figures: list = []
    real = Figure.savefig

    def spy(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    return figures
