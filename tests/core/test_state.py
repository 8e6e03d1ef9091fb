"""Tests of the run's arrays (eventswarm.core.state) and their pre-drawn random pools."""

from __future__ import annotations

import pytest
from helpers import scenario

from eventswarm.core import state as store
from eventswarm.run import simulate


@pytest.mark.parametrize("extra", [(), ("extensions.retire_after=10.0",), ("radio.loss=0.2",)])
def test_results_do_not_depend_on_how_much_is_drawn_ahead(monkeypatch, extra):
    """Pools a few dozen numbers wide are topped up many times per second: the same run."""
    # Half a second between motion steps: a dozen robot events, each drawing a
    # μ for each of up to 29 receivers, between two top-ups by the motion's clock.
    sc = scenario("paper-open", "swarm.n=30", "run.duration=60.0", "motion.dt=0.5", *extra)
    wide = simulate(sc, 4).metrics
    monkeypatch.setattr(store, "BLOCK", 16)
    # 4 n = 120 numbers per pool: every few events a pool could run out.
    assert store.pool_width(30) == 120
    narrow = simulate(sc, 4).metrics
    wide.pop("sim.wall_s")
    narrow.pop("sim.wall_s")
    assert narrow == wide
    assert wide["radio.capped"] + wide["radio.lost"] > 0
