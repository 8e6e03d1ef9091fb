"""Tests of eventswarm.space.motion: the physical constraints, avoidance and range queries.

Motion is driven directly (``motion.step(dt)``, or by running its SimPy
environment) on hand-built arenas, with a crude "control law" written here
that keeps re-aiming bodies at walls, obstacles and each other. After every
step the constraints are checked against an independent geometric oracle
(shapely distances and pairwise distances), not against ``Arena.contains``
alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist

from eventswarm.config.params import ArenaParams, MotionParams, Obstacle, RegionParams
from eventswarm.core.state import new_state
from eventswarm.core.view import StateView
from eventswarm.space import motion as motion_module
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion

NEST = RegionParams(center=(0.1, 0.1), radius=0.05)
TARGET = RegionParams(center=(0.4, 0.4), radius=0.05)

#: Tolerance on positions [m] (float rounding).
TOL = 1e-9
#: Arena.contains documents that near an obstacle's *convex* corner the eroded
#: free space is a polygon whose chords admit points up to ``3e-4·clearance``
#: too close (quad_segs = 32: 1 − cos(π/128) ≈ 3.01e-4). The exact shapely
#: distance to an obstacle may therefore fall that far below the radius.
CHORD = 1.0 - math.cos(math.pi / 128)


def _rect(x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    return Obstacle(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


# A U opening upwards (non-convex, notch 0.25 m wide), a plain box, and a
# block hanging from the top wall (its boundary partly on the wall).
U_SHAPE = Obstacle(
    (
        (0.55, 0.3),
        (1.0, 0.3),
        (1.0, 0.8),
        (0.9, 0.8),
        (0.9, 0.45),
        (0.65, 0.45),
        (0.65, 0.8),
        (0.55, 0.8),
    )
)
# An L in a small arena, its notch opening up and to the right.
L_SMALL = Obstacle(
    ((0.15, 0.15), (0.35, 0.15), (0.35, 0.22), (0.22, 0.22), (0.22, 0.35), (0.15, 0.35))
)

ARENAS = {
    "u+box+hanging": ArenaParams(
        width=1.2,
        height=1.0,
        obstacles=(U_SHAPE, _rect(0.15, 0.15, 0.35, 0.4), _rect(0.3, 0.85, 0.42, 1.0)),
    ),
    "dense-empty": ArenaParams(width=0.5, height=0.5),
    "dense-L": ArenaParams(width=0.5, height=0.5, obstacles=(L_SMALL,)),
}


def make_arena(name: str) -> Arena:
    return Arena(ARENAS[name], NEST, TARGET)


def make_motion(
    arena: Arena, n: int, body: str = "disc", **kw: float
) -> tuple[simpy.Environment, Motion]:
    env = simpy.Environment()
    params = MotionParams(body=body, **kw)
    return env, Motion(env, params, arena, StateView(new_state(n)))


def fits(motion: Motion, xy: np.ndarray) -> bool:
    """Whether a new body at ``xy`` respects walls, obstacles and other bodies."""
    return bool(motion.arena.contains(xy[None, :], motion.radius)[0]) and motion.clear_of_bodies(xy)


def random_spot(motion: Motion, rng: np.random.Generator, tries: int = 5000) -> np.ndarray | None:
    """A uniformly drawn position where a new body fits, or None."""
    a = motion.arena
    for _ in range(tries):
        xy = rng.uniform((0.0, 0.0), (a.width, a.height))
        if fits(motion, xy):
            return xy
    return None


def populate(motion: Motion, rng: np.random.Generator, count: int, speed: float) -> int:
    """Place bodies 0..count-1 at random free spots; return how many were placed."""
    for i in range(count):
        xy = random_spot(motion, rng)
        if xy is None:
            return i
        motion.place(i, xy, float(rng.uniform(-math.pi, math.pi)), speed)
    return count


def check_constraints(motion: Motion, where: str = "") -> None:
    """Every active body in the arena, clear of every obstacle, and (discs) no overlap."""
    a = motion.arena
    r = motion.radius
    p = motion.pos[motion.active]
    assert np.all(np.isfinite(p)), where
    x, y = p[:, 0], p[:, 1]
    assert np.all(x >= r - TOL) and np.all(x <= a.width - r + TOL), where
    assert np.all(y >= r - TOL) and np.all(y <= a.height - r + TOL), where
    pts = shapely.points(p)
    for k, poly in enumerate(a.obstacles):
        assert not np.any(shapely.contains(poly, pts)), f"{where}: a body is inside obstacle {k}"
        d = shapely.distance(poly, pts)
        worst = float(d.min()) if d.size else math.inf
        assert worst >= r * (1.0 - CHORD) - TOL, (
            f"{where}: clearance {worst} < radius {r} to obstacle {k}"
        )
    # The model's own test, exactly: a move is made only if it passes it.
    assert np.all(a.contains(p, r)), where
    if motion.disc and len(p) > 1:
        dmin = float(pdist(p).min())
        assert dmin >= motion.params.diameter * (1.0 - 1e-9), f"{where}: overlap, distance {dmin}"


def steer(motion: Motion, rng: np.random.Generator, fraction: float) -> None:
    """A hostile control law: aim bodies at random, at the nearest wall, or at another body."""
    act = np.flatnonzero(motion.active)
    if act.size == 0:
        return
    chosen = act[rng.random(act.size) < fraction]
    if chosen.size == 0:
        return
    mode = rng.integers(0, 3, chosen.size)
    walls = motion.arena.nearest_boundary(motion.pos[chosen])
    for k, i in enumerate(chosen.tolist()):
        if mode[k] == 0:
            motion.heading[i] = rng.uniform(-math.pi, math.pi)
        elif mode[k] == 1:
            dx, dy = walls[k] - motion.pos[i]
            motion.heading[i] = math.atan2(dy, dx)
        else:
            j = int(rng.choice(act))
            dx, dy = motion.pos[j] - motion.pos[i]
            motion.heading[i] = math.atan2(dy, dx)


def run_crowd(
    arena_name: str,
    body: str,
    n: int,
    seed: int,
    steps: int,
    period: int,
    fraction: float,
    churn: bool = True,
) -> dict[str, float]:
    """Run a crowd under the hostile law, checking the constraints after every step."""
    rng = np.random.default_rng(seed)
    arena = make_arena(arena_name)
    # Two spare slots: one body is placed mid-run.
    _, motion = make_motion(arena, n + 1, body)
    v0, dt = motion.params.v0, motion.params.dt
    placed = populate(motion, rng, n, v0)
    assert placed >= min(n, 20), f"only {placed} of {n} bodies fit"
    check_constraints(motion, "initial")
    travelled = 0.0
    held = 0
    removed = False
    for k in range(steps):
        if k % period == 0:
            steer(motion, rng, fraction)
        if churn and k == steps // 3:
            # A failed robot leaves; a new body is then put where it was.
            victim = int(rng.choice(np.flatnonzero(motion.active)))
            spot = motion.pos[victim].copy()
            motion.remove(victim)
            removed = True
            assert not motion.active[victim]
            assert fits(motion, spot), "a removed body still blocks its spot"
            motion.place(n, spot, float(rng.uniform(-math.pi, math.pi)), v0)
        if churn and k == steps // 2:
            spot = random_spot(motion, rng)
            if spot is not None and removed:
                motion.place(victim, spot, float(rng.uniform(-math.pi, math.pi)), v0)
        movers = motion.active & (motion.speed > 0)
        before = motion.pos.copy()
        motion.step(dt)
        where = f"seed {seed}, step {k}"
        check_constraints(motion, where)
        moved = np.hypot(*(motion.pos - before).T)
        # A step moves a body by v0·dt or not at all.
        assert np.all(moved[~movers] == 0.0), where
        assert np.all(
            (moved[movers] == 0.0) | np.isclose(moved[movers], v0 * dt, rtol=1e-9, atol=0.0)
        ), where
        travelled += float(moved.sum())
        held += int(np.count_nonzero(moved[movers] == 0.0))
    return {"travelled": travelled, "held": held, "placed": placed}


# -- constraints -------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    case=st.sampled_from(
        [("u+box+hanging", 50), ("dense-empty", 60), ("dense-L", 40), ("u+box+hanging", 120)]
    ),
    body=st.sampled_from(["disc", "particle"]),
    period=st.integers(1, 8),
    fraction=st.floats(0.1, 1.0),
)
def test_constraints_hold_after_every_step(
    seed: int, case: tuple[str, int], body: str, period: int, fraction: float
) -> None:
    arena_name, n = case
    out = run_crowd(arena_name, body, n, seed, steps=200, period=period, fraction=fraction)
    assert out["travelled"] > 0.0


@pytest.mark.parametrize(
    ("arena_name", "n", "seed"),
    [("dense-empty", 60, 1), ("dense-empty", 60, 2), ("dense-L", 40, 3), ("u+box+hanging", 80, 4)],
)
def test_dense_crowds_keep_discs_apart(arena_name: str, n: int, seed: int) -> None:
    out = run_crowd(arena_name, "disc", n, seed, steps=400, period=3, fraction=0.7)
    assert out["placed"] == n
    # The crowd is dense enough that the constraints were actually at work.
    assert out["held"] > 0
    assert out["travelled"] > 0.0


@pytest.mark.parametrize("seed", [5, 6])
def test_particles_respect_walls_and_obstacles(seed: int) -> None:
    out = run_crowd("u+box+hanging", "particle", 100, seed, steps=300, period=2, fraction=1.0)
    assert out["travelled"] > 0.0


def test_particles_may_overlap_discs_may_not() -> None:
    """Two particles aimed at each other pass through; two discs do not."""
    arena = Arena(ArenaParams(width=2.0, height=2.0), NEST, TARGET)
    for body in ("particle", "disc"):
        _, m = make_motion(arena, 2, body)
        m.place(0, np.array([0.8, 1.0]), 0.0, m.params.v0)
        m.place(1, np.array([1.2, 1.0]), math.pi, m.params.v0)
        gaps = []
        for _ in range(40):
            m.step(m.params.dt)
            gaps.append(m.pos[1, 0] - m.pos[0, 0])
        if body == "particle":
            assert min(gaps) < 0.0  # they crossed
            assert m.heading[0] == 0.0 and m.heading[1] == math.pi
        else:
            assert min(gaps) > m.params.diameter


def test_constraints_when_the_environment_drives_motion() -> None:
    """Run the env itself: steps at k·dt, a control process re-aiming bodies between steps."""
    rng = np.random.default_rng(11)
    arena = make_arena("dense-L")
    env, motion = make_motion(arena, 40)
    populate(motion, rng, 40, motion.params.v0)
    dt = motion.params.dt
    checked = []

    def law():
        yield env.timeout(dt / 2)
        k = 0
        while True:
            assert motion.steps == k
            check_constraints(motion, f"t={env.now}")
            checked.append(k)
            if k % 2 == 0:
                steer(motion, rng, 0.8)
            k += 1
            yield env.timeout(dt)

    env.process(law())
    env.run(until=300 * dt + dt / 4)
    assert motion.steps == 300
    assert len(checked) == 300


# -- avoidance ------------------------------------------------------------------------


@pytest.mark.parametrize("body", ["disc", "particle"])
@pytest.mark.parametrize("tilt", [0.0, 0.4, -0.9])
def test_body_heading_at_a_wall_turns_away(body: str, tilt: float) -> None:
    arena = Arena(ArenaParams(width=1.0, height=1.0), NEST, TARGET)
    _, m = make_motion(arena, 1, body)
    heading = -math.pi / 2 + tilt  # at the bottom wall y = 0
    m.place(0, np.array([0.5, 0.1]), heading, m.params.v0)
    gaps = []
    for _ in range(30):
        m.step(m.params.dt)
        gaps.append(m.pos[0, 1] - m.radius)
    # It never touched the wall ...
    assert min(gaps) > 0.0
    # ... it turned away (a component away from the wall) ...
    assert math.sin(m.heading[0]) > 0.0
    # ... by a reflection: the component along the wall is kept.
    assert math.cos(m.heading[0]) == pytest.approx(math.cos(heading), abs=1e-12)
    assert gaps[-1] > gaps[0]


def test_disc_heading_at_an_obstacle_turns_away() -> None:
    arena = make_arena("u+box+hanging")
    _, m = make_motion(arena, 1)
    # Left of the U's outer wall x = 0.55, aiming straight at it.
    m.place(0, np.array([0.4, 0.6]), 0.0, m.params.v0)
    u = arena.obstacles[0]
    gaps = []
    for _ in range(30):
        m.step(m.params.dt)
        gaps.append(float(shapely.distance(u, shapely.Point(*m.pos[0]))) - m.radius)
    assert min(gaps) > 0.0
    assert math.cos(m.heading[0]) < 0.0
    assert gaps[-1] > gaps[0]


def test_disc_in_the_notch_of_the_u_never_touches_it() -> None:
    arena = make_arena("u+box+hanging")
    _, m = make_motion(arena, 1)
    # Inside the notch, aimed down into its bottom corner.
    m.place(0, np.array([0.8, 0.7]), -math.pi / 2 - 0.6, m.params.v0)
    u = arena.obstacles[0]
    for k in range(200):
        m.step(m.params.dt)
        gap = float(shapely.distance(u, shapely.Point(*m.pos[0]))) - m.radius
        assert gap >= -CHORD * m.radius - TOL, k
        check_constraints(m, f"step {k}")


def test_two_discs_heading_at_each_other_both_turn() -> None:
    arena = Arena(ArenaParams(width=1.0, height=1.0), NEST, TARGET)
    _, m = make_motion(arena, 2)
    m.place(0, np.array([0.3, 0.5]), 0.0, m.params.v0)
    m.place(1, np.array([0.7, 0.5]), math.pi, m.params.v0)
    dist = []
    for _ in range(40):
        m.step(m.params.dt)
        dist.append(float(np.hypot(*(m.pos[1] - m.pos[0]))))
    assert min(dist) > m.params.diameter  # they never touched
    assert math.cos(m.heading[0]) < 0.0 and math.cos(m.heading[1]) > 0.0
    assert dist[-1] > min(dist)


def test_discs_on_a_slant_turn_apart() -> None:
    arena = Arena(ArenaParams(width=1.0, height=1.0), NEST, TARGET)
    _, m = make_motion(arena, 2)
    m.place(0, np.array([0.3, 0.5]), 0.3, m.params.v0)
    m.place(1, np.array([0.7, 0.6]), math.pi - 0.1, m.params.v0)
    for _ in range(60):
        m.step(m.params.dt)
        assert np.hypot(*(m.pos[1] - m.pos[0])) >= m.params.diameter * (1 - 1e-9)


def test_discs_faster_than_v0_do_not_overlap() -> None:
    arena = Arena(ArenaParams(width=3.0, height=3.0), NEST, TARGET)
    _, m = make_motion(arena, 2)
    p = m.params
    cut = p.diameter + p.sense + 8.0 * p.v0 * p.dt
    m.place(0, np.array([1.0, 1.5]), 0.0, 3.0 * p.v0)
    m.place(1, np.array([1.0 + cut + 0.001, 1.5]), math.pi, 3.0 * p.v0)
    for k in range(8):
        m.step(p.dt)
        check_constraints(m, f"step {k}")


# -- range queries ----------------------------------------------------------------------


def brute_neighbours(m: Motion, i: int, r: float) -> tuple[np.ndarray, np.ndarray]:
    d = np.hypot(*(m.pos - m.pos[i]).T)
    ok = m.active & (d <= r)
    ok[i] = False
    ids = np.flatnonzero(ok)
    return ids, d[ids]


def assert_neighbours(m: Motion, i: int, r: float) -> None:
    ids, dist = m.neighbours(i, r)
    want_ids, want_d = brute_neighbours(m, i, r)
    np.testing.assert_array_equal(ids, want_ids)
    assert np.all(np.diff(ids) > 0)
    np.testing.assert_allclose(dist, want_d, rtol=1e-12, atol=1e-15)


def scattered(n: int, seed: int, inactive: float = 0.2) -> Motion:
    """n particles scattered in a 3 x 2.5 arena (some stacked), a fraction inactive."""
    rng = np.random.default_rng(seed)
    arena = Arena(ArenaParams(width=3.0, height=2.5), NEST, TARGET)
    _, m = make_motion(arena, n, "particle")
    pts = rng.uniform((0, 0), (3.0, 2.5), size=(n, 2))
    pts[n // 2] = pts[0]  # two bodies at one spot: distance 0 is within any r
    for i in range(n):
        m.place(i, pts[i], float(rng.uniform(-math.pi, math.pi)), m.params.v0)
    for i in np.flatnonzero(rng.random(n) < inactive).tolist():
        m.remove(i)
    return m


SIZES = [1, 2, 37, motion_module._SCAN_MAX, motion_module._SCAN_MAX + 1, 650]


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.sampled_from(SIZES),
    r=st.floats(0.0, 4.0),
    inactive=st.floats(0.0, 0.6),
)
def test_neighbours_match_brute_force(seed: int, n: int, r: float, inactive: float) -> None:
    m = scattered(n, seed, inactive)
    rng = np.random.default_rng(seed)
    for i in rng.integers(0, n, size=min(n, 15)).tolist():
        assert_neighbours(m, i, r)


@pytest.mark.parametrize("n", SIZES[2:])
def test_neighbours_both_code_paths(n: int) -> None:
    m = scattered(n, seed=n)
    for i in range(0, n, max(1, n // 40)):
        for r in (0.0, 0.1, 0.4, 1.0, 5.0):
            assert_neighbours(m, i, r)
    # The cell grid serves exactly the large swarms.
    assert (m._grid is not None) == (n > motion_module._SCAN_MAX)


@pytest.mark.parametrize("n", [50, 650])
def test_neighbours_stay_right_as_bodies_move_arrive_and_leave(n: int) -> None:
    m = scattered(n, seed=7, inactive=0.1)
    rng = np.random.default_rng(8)
    i = int(np.flatnonzero(m.active)[0])
    for k in range(30):
        assert_neighbours(m, i, 0.4)
        # Queries made between steps (the tree is cached per step) ...
        j = int(rng.integers(0, n))
        if j != i:
            if m.active[j] and k % 3 == 0:
                m.remove(j)
            else:
                # ... must see a body placed right next to i without a step.
                m.place(
                    j,
                    m.pos[i] + rng.uniform(-0.3, 0.3, 2).clip(-m.pos[i], (3.0, 2.5) - m.pos[i]),
                    0.0,
                    0.1,
                )
            assert_neighbours(m, i, 0.4)
            assert_neighbours(m, j, 0.4)
        m.step(m.params.dt)
        m.heading[:] = rng.uniform(-math.pi, math.pi, n)


@pytest.mark.parametrize("n", [10, 500])
def test_neighbours_range_is_inclusive(n: int) -> None:
    """Dyadic coordinates: the distance 0.625 = |(0.375, 0.5)| is exact in binary."""
    arena = Arena(ArenaParams(width=3.0, height=2.5), NEST, TARGET)
    _, m = make_motion(arena, n, "particle")
    m.place(0, np.array([1.0, 1.0]), 0.0, 0.0)
    m.place(n - 1, np.array([1.375, 1.5]), 0.0, 0.0)
    m.place(n // 2, np.array([0.625, 1.5]), 0.0, 0.0)
    ids, dist = m.neighbours(0, 0.625)
    np.testing.assert_array_equal(ids, sorted({n - 1, n // 2}))
    np.testing.assert_array_equal(dist, [0.625, 0.625])
    assert m.neighbours(0, math.nextafter(0.625, 0.0))[0].size == 0
    # An inactive body is never a neighbour, nor is the body itself.
    m.remove(n // 2)
    np.testing.assert_array_equal(m.neighbours(0, 1.0)[0], [n - 1])
    np.testing.assert_array_equal(m.neighbours(n - 1, 1.0)[0], [0])


def test_particles_do_not_step_over_a_thin_obstacle() -> None:
    """A 5 mm wall across the way of fast point bodies: no move may cross it."""
    thin = Obstacle(((1.5, 0.2), (1.505, 0.2), (1.505, 2.3), (1.5, 2.3)))
    arena = Arena(ArenaParams(width=3.0, height=2.5, obstacles=(thin,)), NEST, TARGET)
    env = simpy.Environment()
    motion = Motion(
        env, MotionParams(body="particle", v0=1.0, dt=0.05), arena, StateView(new_state(40))
    )
    rng = np.random.default_rng(3)
    for i in range(40):
        x = 1.3 if i % 2 else 1.7
        motion.place(i, np.array([x, rng.uniform(0.4, 2.1)]), 0.0 if i % 2 else math.pi, 1.0)
    side = motion.pos[:, 0] < 1.5
    for _ in range(200):
        motion.step(0.05)
        crossed = (motion.pos[:, 0] < 1.5) != side
        # Around the ends of the wall a body may legitimately go round.
        around = (motion.pos[:, 1] < 0.2) | (motion.pos[:, 1] > 2.3)
        assert not np.any(crossed & ~around)
        side = np.where(around, motion.pos[:, 0] < 1.5, side)


# -- pair search ------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.sampled_from([0, 1, 2, 30, 200]),
    cell=st.floats(0.01, 0.5),
    wider=st.floats(1.0, 3.5),
)
def test_pair_search_finds_every_close_pair_in_grid_order(
    seed: int, n: int, cell: float, wider: float
) -> None:
    from eventswarm.space.cellgrid import build_grid, pairs_into

    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 1.5, size=(n, 2))
    if n > 1:
        pos[n - 1] = pos[0]
    ids = np.sort(rng.choice(n, size=n - n // 4, replace=False)).astype(np.int64)
    start, order, frame = build_grid(pos, ids, cell)
    reach = cell * wider
    size = ids.size * ids.size + 1
    pa, pb, pd = (np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64), np.empty(size))
    m = pairs_into(pos, ids, reach, start, order, frame, pa, pb, pd)
    # Oracle: every pair of ids at distance <= reach, by brute force.
    d = pdist(pos[ids]) if ids.size > 1 else np.zeros(0)
    ia, ib = np.triu_indices(ids.size, k=1)
    close = d <= reach
    want = sorted(zip(ids[ia[close]].tolist(), ids[ib[close]].tolist(), strict=True))
    got = list(zip(pa[:m].tolist(), pb[:m].tolist(), strict=True))
    assert sorted(got) == want
    assert all(a < b for a, b in got)
    np.testing.assert_allclose(pd[:m], np.hypot(*(pos[pa[:m]] - pos[pb[:m]]).T), rtol=1e-15)
    # Pairs by a, in the order of ids.
    assert np.all(np.diff(pa[:m]) >= 0)
    # Within a smaller reach the pairs keep their order among the larger reach's.
    small = 0.6 * cell
    qa, qb, qd = (np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64), np.empty(size))
    k = pairs_into(pos, ids, small, start, order, frame, qa, qb, qd)
    inner = pd[:m] <= small
    assert list(zip(qa[:k].tolist(), qb[:k].tolist(), strict=True)) == [
        p for p, ok in zip(got, inner.tolist(), strict=True) if ok
    ]
    # Arrays too small: every pair is still counted.
    if m > 1:
        short = m // 2
        assert (
            pairs_into(pos, ids, reach, start, order, frame, pa[:short], pb[:short], pd[:short])
            == m
        )
