"""Tests of the run's state as one table (eventswarm.core.state), its pre-drawn random pools, and its keeper
(eventswarm.core.view)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import scenario

from eventswarm.core import state as state_module
from eventswarm.core.state import (
    FIELDS,
    OLD_STATE_SHIFT,
    PI,
    QI,
    STATE_TYPE,
    Outcome,
    RunState,
    compiled,
    new_state,
    outcome_of,
)
from eventswarm.core.view import StateView
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio import rules
from eventswarm.run import simulate


def test_the_kernels_structure_has_every_field_of_the_table_in_its_order_and_type() -> None:
    s = new_state(5)
    fields = STATE_TYPE.field_dict
    assert list(fields) == list(FIELDS)
    for name, typ in fields.items():
        value = getattr(s, name)
        assert typ.ndim == value.ndim, name
        assert typ.layout == "C" and value.flags.c_contiguous, name
        assert np.dtype(str(typ.dtype)) == value.dtype, name


def test_the_compiled_structure_holds_the_states_own_arrays() -> None:
    """A kernel's writes through the compiled structure land in the state's arrays, field by field."""
    s = new_state(3)
    k = compiled(s)
    # Two rows in use; giving row 1 back makes it the head of the free list.
    s.pi[PI.RECEPTIONS] = 2
    rules.release(k, 1)
    assert s.pi[PI.FREE] == 1 and s.qi[1, QI.NEXT] == 0 and s.pi[PI.RECEPTIONS] == 1
    # The per-robot buffers and counters are wired to their own arrays: a
    # robot that leaves counts what it was receiving as not listening.
    q = rules.receive(k, 2, 0, 0.0, 1.0, 0, np.array([1.0]), 1.0, 0.1, 0)
    assert s.head[2] == s.tail[2] == q
    rules.retire(k, 2)
    assert s.head[2] == s.tail[2] == s.live[2] == -1
    assert s.heard[2].tolist() == [0, 0, 1, 0, 0, 0]
    assert s.pi[PI.COUNTS + 2] == 1


def test_an_events_code_is_decoded_by_name() -> None:
    # Codes built from the documented layout: the state before, plus one, above bit 8.
    code = int(Outcome.SWITCHED) | ((F1 + 1) << 8)
    assert outcome_of(code) == (F1, True, False, False, False, False)
    code = int(Outcome.BECAME_BEACON) | int(Outcome.SEND_DUE) | ((F2 + 1) << 8)
    done = outcome_of(code)
    assert done.old_state == F2 and done.became_beacon and done.send_due
    assert not (done.switched or done.hook_due or done.updated)
    code = int(Outcome.BEACON_HOOK_DUE) | int(Outcome.UPDATED) | ((BEACON + 1) << OLD_STATE_SHIFT)
    done = outcome_of(code)
    assert done.old_state == BEACON and done.hook_due and done.updated and not done.send_due


def _free_rows(s: RunState) -> list[int]:
    rows, q = [], int(s.pi[PI.FREE])
    while q >= 0:
        rows.append(q)
        q = int(s.qi[q, QI.NEXT])
    return rows


def test_the_view_grows_the_reception_rows_keeping_what_they_hold() -> None:
    n = 2
    view = StateView(new_state(n))
    s = view.state
    rows = s.qf.shape[0]
    k = view.ready()
    # Fill all but one row, one reception each, with distinct values.
    held = [
        rules.receive(k, 0, 1, float(t), float(t) + 0.5, 0, np.array([float(t)]), 1.0, 0.1, 0)
        for t in range(rows - 1)
    ]
    before = s.qf[held].copy()
    grown = view.ready()
    assert s.qf.shape[0] > rows
    np.testing.assert_array_equal(s.qf[held], before)
    # Every row not in use is free, once: the old free row and the new ones.
    free = _free_rows(s)
    assert sorted(free) == sorted(set(range(s.qf.shape[0])) - set(held))
    # The kernels see the grown arrays: a new reception goes into the first
    # new row, and its values into the state's new array.
    q = rules.receive(grown, 1, 0, 9.0, 9.5, 0, np.array([9.0]), 1.0, 0.1, 0)
    assert q == rows and s.qf[q, 0] == 9.0


def test_a_second_process_loads_the_generated_constructor_from_the_cache(tmp_path: Path) -> None:
    """The constructor of the kernels' structure is generated from the table: numba caches it like the others."""
    code = (
        "from eventswarm.core.state import compiled, new_state\n"
        "s = new_state(2)\n"
        "k = compiled(s)\n"
        "from eventswarm.core.state import _make\n"
        "print(len(_make.stats.cache_hits))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    runs = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600
        )
        for _ in range(2)
    ]
    assert [r.returncode for r in runs] == [0, 0], runs[1].stderr[-2000:]
    # The first compiles it, the second loads it.
    assert [r.stdout.split() for r in runs] == [["0"], ["1"]]


@pytest.mark.parametrize("extra", [(), ("extensions.retire_after=10.0",), ("radio.loss=0.2",)])
def test_results_do_not_depend_on_how_much_is_drawn_ahead(monkeypatch, extra):
    """Pools a few dozen numbers wide are topped up many times per second: the same run."""
    # Half a second between motion steps: a dozen robot events, each drawing a
    # μ for each of up to 29 receivers, between two top-ups by the motion's clock.
    sc = scenario("paper-open", "swarm.n=30", "run.duration=60.0", "motion.dt=0.5", *extra)
    wide = simulate(sc, 4).metrics
    monkeypatch.setattr(state_module, "BLOCK", 16)
    # 4 n = 120 numbers per pool: every few events a pool could run out.
    assert state_module.pool_width(30) == 120
    narrow = simulate(sc, 4).metrics
    wide.pop("sim.wall_s")
    narrow.pop("sim.wall_s")
    assert narrow == wide
    assert wide["radio.capped"] + wide["radio.lost"] > 0
