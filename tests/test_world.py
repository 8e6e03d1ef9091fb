"""Tests of the release of robots from the nest (eventswarm.world)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from eventswarm.scenario import load_scenario
from eventswarm.world import SwarmEnv

ROOT = Path(__file__).resolve().parent.parent
#: Release log of `_release_log` for both bodies, recorded on the code of commit
#: 350ccb9, before the nest's free area was cached and the redundant
#: free-space test of each release dropped.
REFERENCE = ROOT / "tests" / "data" / "release_reference.npz"


def _release_log(body: str) -> tuple[np.ndarray, SwarmEnv, list[bool]]:
    """Release 300 robots in batches of 40 into the paper's nest; log every placement.

    Returns rows (robot, x, y, heading, time), the world, and for each placement
    whether it kept clear of every body already in the arena.
    """
    sc, _ = load_scenario(
        ROOT / "scenarios" / "paper-obstacle.toml",
        ["swarm.n=300", "swarm.release_batch=40", "run.duration=30", f"motion.body={body}"],
    )
    world = SwarmEnv(sc, 3)
    motion = world.motion
    rows: list[tuple[float, float, float, float, float]] = []
    clear: list[bool] = []
    place = motion.place

    def spy(i: int, xy: np.ndarray, heading: float, speed: float) -> None:
        others = motion.pos[motion.active]
        clear.append(bool(np.all(cdist(others, xy[None, :]) >= sc.motion.diameter)))
        rows.append((i, float(xy[0]), float(xy[1]), heading, world.now))
        place(i, xy, heading, speed)

    motion.place = spy  # type: ignore[method-assign]
    world.run(until=sc.run.duration)
    return np.array(rows), world, clear


@pytest.mark.parametrize("body", ["disc", "particle"])
def test_release_places_every_robot_in_the_nest_in_free_space(body: str) -> None:
    log, world, clear = _release_log(body)
    arena, motion = world.arena, world.motion
    assert sorted(log[:, 0].astype(int)) == list(range(300))
    xy = log[:, 1:3]
    assert np.all(np.hypot(*(xy - arena.nest_center).T) <= arena.nest_radius)
    assert np.all(arena.contains(xy, motion.radius))
    if body == "disc":
        assert all(clear), "a released disc overlaps a body already in the arena"


@pytest.mark.parametrize("body", ["disc", "particle"])
def test_release_draws_what_the_reference_drew(body: str) -> None:
    log, _, _ = _release_log(body)
    np.testing.assert_array_equal(log, np.load(REFERENCE)[body])
