"""Tests of the release of robots from the nest (eventswarm.swarm.env)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT
from scipy.spatial.distance import cdist

from eventswarm.config.scenario import load_scenario
from eventswarm.space.placement import NestSpots
from eventswarm.swarm.env import SwarmEnv

#: Release logs of `_release_log` for both bodies (and for discs in batches too
#: large for the nest, key "disc-crowded"), recorded on the code of commit
#: 3ae7356 (the compiled robot event), before releases were drawn a batch at
#: a time: the robots already out move, and discs must keep clear of them.
REFERENCE = ROOT / "tests" / "data" / "release_reference.npz"


def _release_log(body: str, batch: int = 40) -> tuple[np.ndarray, SwarmEnv, list[bool]]:
    """Release 300 robots in batches of ``batch`` into the paper's nest; log every placement.

    Returns rows (robot, x, y, heading, time), the world, and for each placement
    whether it kept clear of every body already in the arena.
    """
    sc, _ = load_scenario(
        ROOT / "scenarios" / "paper-obstacle.toml",
        ["swarm.n=300", f"swarm.release_batch={batch}", "run.duration=30", f"motion.body={body}"],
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


def test_release_into_a_full_nest_is_put_off_as_the_reference_was() -> None:
    # 200 discs at once do not fit in the nest: the rest wait for the next release.
    log, _, clear = _release_log("disc", batch=200)
    assert np.unique(log[:, 4]).size > 2, "the batches should have been split"
    assert all(clear)
    np.testing.assert_array_equal(log, np.load(REFERENCE)["disc-crowded"])


class _ScriptedBodies:
    """Stands in for Motion: whether a spot is clear depends on it and on how many robots are placed."""

    radius = 0.02

    def __init__(self) -> None:
        self.placed = 0

    def clear_of_bodies(self, xy: np.ndarray) -> bool:
        return (int(xy[0] * 1e6) + self.placed) % 3 != 0


@pytest.mark.parametrize("lookahead", [1, 7, 64])
def test_nest_spots_draw_what_one_robot_at_a_time_draws(lookahead: int) -> None:
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml")
    arena = SwarmEnv(sc, 0).arena
    tries = 3
    # Oracle: the one-robot-at-a-time rule, on Arena.sample_disc and Generator.uniform.
    rng, bodies = np.random.default_rng(8), _ScriptedBodies()
    expected: list[tuple[float, float, float] | None] = []
    for _ in range(400):
        for _ in range(tries):
            xy = arena.sample_disc(rng, arena.nest_center, arena.nest_radius, 1, bodies.radius)[0]
            if bodies.clear_of_bodies(xy):
                expected.append((xy[0], xy[1], rng.uniform(-np.pi, np.pi)))
                bodies.placed += 1
                break
        else:
            expected.append(None)
    bodies = _ScriptedBodies()
    spots = NestSpots(arena, bodies, np.random.default_rng(8), tries)  # type: ignore[arg-type]
    got: list[tuple[float, float, float] | None] = []
    for _ in range(400):
        drawn = spots.draw(lookahead)
        if drawn is not None:
            bodies.placed += 1
            got.append((drawn[0][0], drawn[0][1], drawn[1]))
        else:
            got.append(None)
    assert None in expected, "some robot should have found no spot"
    assert got == expected
