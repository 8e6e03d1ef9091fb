"""End-to-end behaviour of the swarm, statistically, over several seeds."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import scenario

from eventswarm.run import simulate

SEEDS = range(5)


@pytest.mark.slow
def test_self_guided_beats_random_walk_on_paper_obstacle():
    """Median forager navigation delay of the self-guided swarm < 0.6× that of random walkers.

    paper-obstacle, N = 100, T = 400 s, seeds 0–4. The paper's Fig. 3a shows
    self-guided foragers several times faster than random walkers at N ≈ 100.
    """

    def delays(policy: str) -> list[float]:
        sc = scenario("paper-obstacle", "swarm.n=100", f'policy="{policy}"')
        out = []
        for seed in SEEDS:
            d = simulate(sc, seed).metrics["navigation_delay.foragers"]
            assert d is not None, f"{policy} seed {seed} never completed a round trip"
            out.append(d)
        return out

    guided, walking = delays("self-guided"), delays("random-walk")
    assert np.median(guided) < 0.6 * np.median(walking), (guided, walking)
