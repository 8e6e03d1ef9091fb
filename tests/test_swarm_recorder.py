"""Tests of the recorder's cost bounds: the entropy normaliser of large forager counts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eventswarm.config.scenario import load_scenario
from eventswarm.metrics.entropy import entropy_normaliser
from eventswarm.swarm import recorder as recorder_module
from eventswarm.swarm.env import SwarmEnv

ROOT = Path(__file__).resolve().parent.parent


def _world() -> SwarmEnv:
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-open.toml", ["swarm.n=20", "run.duration=1"])
    return SwarmEnv(sc, 0)


def test_normaliser_is_exact_up_to_the_limit() -> None:
    rec = _world().recorder
    n = 40
    rng = np.random.default_rng(7)
    value = rec.normaliser(n)
    # The exact value for n: the mean entropy of random layouts, whatever stream draws them.
    other = entropy_normaliser(lambda m: rec.arena.sample_free(rng, m), n, 64, rec.h_min)
    assert value == pytest.approx(other, rel=0.05)
    assert rec.normaliser(n) == value  # cached


@pytest.mark.parametrize("n", [64, 75, 130, 211])
def test_normaliser_above_the_limit_is_interpolated_closely(
    n: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(recorder_module, "_EXACT_MAX", 50)
    rec = _world().recorder
    value = rec.normaliser(n)
    computed = set(rec._norm)
    assert n not in computed, "the count itself should not have been computed"
    # An independent estimate of the exact value with many layouts; the
    # interpolation must lie within the spread of the 8-layout estimates.
    rng = np.random.default_rng(n)
    exact = entropy_normaliser(lambda m: rec.arena.sample_free(rng, m), n, 64, rec.h_min)
    assert value == pytest.approx(exact, rel=0.03)
    # Only counts of the grid are ever computed above the limit.
    step = recorder_module._GRID_STEP
    assert all(m <= 50 or m in {round(50 * step**k) for k in range(60)} for m in computed)
