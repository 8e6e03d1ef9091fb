"""A user's controller in a sweep: on local worker processes and on a Dask cluster."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from helpers import OPEN
from helpers.user_controller import write_user_controller

import eventswarm as es

SMALL = ["swarm.n=6", "run.duration=5"]


def _module(tmp_path: Path) -> tuple[str, str]:
    name = f"sweep_ctl_{tmp_path.name.replace('-', '_')}"
    return name, write_user_controller(tmp_path, name)


def test_a_user_controller_runs_in_a_local_sweep_with_its_params_on_the_grid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    name, path = _module(tmp_path)
    # On sys.path here: the spawned workers start with the parent's sys.path.
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        table = es.sweep(
            OPEN,
            grid={"policy_params.gain": [0.5, 1.5]},
            seeds=1,
            overrides=[f"policy={path}", *SMALL],
            workers=2,
            out=tmp_path / "study",
        )
    finally:
        sys.modules.pop(name, None)
    assert len(table) == 2 and set(table["status"]) == {"ok"}
    # Each worker built the controller with the grid's value: it reports it back.
    assert (table["policy.gain"] == table["policy_params.gain"]).all()
    assert sorted(table["policy_params.gain"]) == [0.5, 1.5]
    assert (table["policy.heard"] > 0).all()


@pytest.mark.slow
def test_a_user_controller_runs_on_a_dask_cluster(tmp_path: Path, dask_cluster: str) -> None:
    # The worker's folder (its working directory, on its sys.path) holds the module, as
    # PYTHONPATH or an installed package would put it there.
    name, path = _module(tmp_path)
    sys.path.insert(0, str(tmp_path))  # the client validates the scenario: it imports it too
    try:
        remote = es.sweep(
            OPEN,
            seeds=2,
            overrides=[f"policy={path}", *SMALL],
            scheduler=dask_cluster,
            out=tmp_path / "dask",
        )
        local = es.sweep(
            OPEN, seeds=2, overrides=[f"policy={path}", *SMALL], workers=1, out=tmp_path / "local"
        )
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop(name, None)
    assert set(remote["status"]) == {"ok"}
    cols = [c for c in remote.columns if c not in ("sim.wall_s", "run_dir")]
    assert remote[cols].equals(local[cols])
    assert (remote["policy.heard"] > 0).all()
