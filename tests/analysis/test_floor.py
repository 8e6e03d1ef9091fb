"""The bare-SimPy floor of the benchmark (analysis/floor.py) wakes as often as eventswarm's run.

The floor must make the robot cycles of the run it stands for, at the same instants, with
no work: its cycle count is compared with the run's ``sim.cycles`` for the clocks of
``clock.mode`` (async with drift, sync), with ``clock.jitter`` and with disc bodies (whose
release from a crowded nest can be put off).
"""

from __future__ import annotations

import importlib.util
import sys

import pytest
from helpers import ROOT, SCENARIOS

from eventswarm.config.scenario import load_scenario
from eventswarm.run import simulate

CASES = {
    "async": ("paper-obstacle", ["motion.body=particle"]),
    "sync": ("paper-obstacle", ["motion.body=particle", "clock.mode=sync"]),
    "jitter": ("paper-open", ["motion.body=particle", "clock.jitter=0.08"]),
    "disc, crowded nest": ("paper-obstacle", ["swarm.release_batch=40", "nest.radius=0.12"]),
}


@pytest.fixture
def floor(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "analysis"))
    spec = importlib.util.spec_from_file_location("floor", ROOT / "analysis" / "floor.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "floor", module)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("case", CASES)
def test_the_floor_makes_the_cycles_of_the_run(case, floor):
    name, extra = CASES[case]
    sc, _ = load_scenario(SCENARIOS / f"{name}.toml", ["swarm.n=60", "run.duration=50", *extra])
    res = simulate(sc, 4)
    released = floor.release_times(res.trips, sc.swarm.n)
    out = floor.simulate_floor(sc, 4, released)
    assert out.cycles == res.metrics["sim.cycles"]
    # The motion process steps at every k·dt before T.
    assert out.motion_steps == round(sc.run.duration / sc.motion.dt) - 1


def test_a_robot_released_later_starts_later(floor):
    sc, _ = load_scenario(SCENARIOS / "paper-open.toml", ["swarm.n=30", "run.duration=20"])
    res = simulate(sc, 0)
    released = floor.release_times(res.trips, sc.swarm.n)
    assert released[0] == 0.0
    assert released.max() > 0.0  # batches of 5, every 2 s
    early = floor.simulate_floor(sc, 0, released * 0.0)
    assert early.cycles > floor.simulate_floor(sc, 0, released).cycles
