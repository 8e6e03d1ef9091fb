"""The lock-step numpy peer of the benchmark (analysis/lockstep.py) computes what it computed before.

``tests/data/lockstep_reference.npz`` holds the final swarm (positions, headings, states,
weights, guide vectors) and every forager switch time of four 80-s runs of the peer as it
was before its motion moved bodies in strides (one Python step of the whole swarm per
``motion.dt``; commit e426772): the paper's arena with its obstacle and the open one, with
the default rules, the outbound and the zero arrival velocity, and the uniform turn. The
peer of today must give the same numbers to the last bit: its strides sum the same steps
in the same order, and it calls the package's equations where the old code wrote them out.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

import numpy as np
import pytest
from helpers import ROOT, SCENARIOS

from eventswarm.config.scenario import load_scenario

CASES = [
    ("paper-obstacle", 0, []),
    ("paper-obstacle", 1, ["algorithm.arrival_velocity=outbound"]),
    ("paper-open", 2, ["algorithm.arrival_velocity=none"]),
    ("paper-open", 3, ["algorithm.turn=uniform"]),
]


def _script(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    """Import ``analysis/<name>.py`` as ``python analysis/...`` runs it (its folder first on the path)."""
    monkeypatch.syspath_prepend(str(ROOT / "analysis"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "analysis" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("k", range(len(CASES)), ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_the_peer_gives_the_numbers_of_its_single_step_version(k, monkeypatch):
    lockstep = _script("lockstep", monkeypatch)
    name, seed, extra = CASES[k]
    sc, _ = load_scenario(
        SCENARIOS / f"{name}.toml",
        ["swarm.n=157", "run.duration=80", "motion.body=particle", *extra],
    )
    res = lockstep.simulate_lockstep(sc, seed)
    ref = np.load(ROOT / "tests" / "data" / "lockstep_reference.npz")
    for key in ("pos", "heading", "state", "weights", "guides"):
        np.testing.assert_array_equal(res.final[key], ref[f"{k}/{key}"], err_msg=key)
    np.testing.assert_array_equal(res.switch_times, ref[f"{k}/switch_times"])
    # The strides do the work of many single steps: fewer than 5 a cycle here.
    assert res.strides < 5 * 80
    assert res.motion_steps == 80 * 20
