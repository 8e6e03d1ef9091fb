"""A plain vectorised, lock-step numpy implementation of the self-guided swarm, without a radio.

This is the yardstick of ``analysis/benchmark.py``: the same algorithm as
eventswarm's ``self-guided`` policy with point bodies, written the way one
would write it without any event model. Every robot cycles at the same
instants k·τ (the paper's lock-step Webots supervisor), neighbour sets come
from true positions (the pairs within δ of a k-d tree of all positions per
cycle), and there is no airtime, loss, collision or per-robot clock. What it
keeps of the model:

- batch release from the nest; the first robot is the initial beacon;
- foragers: become a beacon when no beacon is within δ; in Algorithm 2's
  order, the state switch at 𝒮/𝒯 first, then the reward Δ = γ + λ max ω̃^s
  in the state now, then the turnaround after a switch; with
  probability ε, or when the guidance is undefined, an exploration turn
  α + N(0, turn_std²) (uniform on (−π, π] with ``algorithm.turn = "uniform"``);
  otherwise the heading of Σ ω̃^{s̄} u^{s̄}; the arrival packet's velocity as
  ``algorithm.arrival_velocity`` reads it;
- beacons: the weight and guide updates from at most ``max_signals`` forager
  packets heard, both states together (a uniform random subset, as the
  simulator's drain), with ṽ = μ·(displacement / τ);
- the multiplicative noise μ ~ N(1, σ²) per (sender, receiver) pair;
- point bodies moved every ``motion.dt`` by the same avoidance rule
  (reflection about the nearest wall or obstacle edge within ``motion.sense``)
  and the same constraint (a move that would leave free space or cross an
  obstacle edge is not made).

The equations that take arrays are those of :mod:`eventswarm.model.equations`,
called on arrays (x ∈ 𝒮 and x ∈ 𝒯, ω̃ and ṽ, the weight and guide updates from
the mean of what a beacon heard, the arrival packet's velocity, the uniform
turn); the others branch on one robot's values and are written here as
array expressions.

Why it is fast. The cycle is a few dozen numpy calls on the whole swarm. The
motion steps between two cycles are not a Python loop of ``τ/dt`` steps over
the swarm: point bodies do not interact while they move, so every body is
advanced on its own, in strides. A body whose straight path cannot come within
the sensing gap of a wall or an obstacle edge in its next m steps (bounded from
below by its distance to each wall along its heading, and by the larger of its
distance to each edge and its distance to the edge's line along its heading) is
moved m steps at once, the positions summed one step after the other
(``cumsum``), which gives the same numbers as m single steps; then a body that
has steps left (it is within reach of a wall or an edge) takes one step of the
full rule. A cycle then costs a few such strides, whatever ``τ/dt``.

It is not the reference for the model's results (its clocks and channel are
different by design); it is the reference for what the same work costs in
vectorised numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from eventswarm.config.params import Scenario
from eventswarm.model import equations as eq

BEACON, F1, F2, INACTIVE = 0, 1, 2, -1

#: Slack, in steps, of the stride bound: the positions summed step by step
#: stay within 1e-12 m of the straight line the bound assumes.
_STRIDE_SLACK = 1e-9


@dataclass
class LockstepResult:
    n: int
    duration: float
    cycles: int
    motion_steps: int
    round_trips: float
    beacons: int
    #: Time of every forager switch (F₁ ↔ F₂), in order: the leg ends of a trip log.
    switch_times: np.ndarray | None = None
    #: The swarm at T: ``pos``, ``state``, ``heading``, ``weights`` and ``guides`` (snapshot layout).
    final: dict[str, np.ndarray] | None = None
    #: Strides of the motion (one stride: one call per body set, see the module's docstring).
    strides: int = 0


@dataclass
class _Geometry:
    """The arena as the motion reads it: walls, obstacle edges and their lines."""

    width: float
    height: float
    sense: float
    step: float
    #: Obstacle edges as rows (x0, y0, x1, y1).
    edges: np.ndarray
    #: Bounding box of the obstacles grown by the sensing gap and one step.
    box: tuple[float, float, float, float]
    #: Unit normal of each edge's line, and the line's offset along it (n·x = offset).
    normals: np.ndarray
    offsets: np.ndarray
    #: The far wall of each axis less the reach of a step: (width, height) − max(sense, step).
    far: np.ndarray

    @classmethod
    def of(cls, scenario: Scenario) -> _Geometry:
        m = scenario.motion
        rows = []
        for ob in scenario.arena.obstacles:
            p = np.asarray(ob.polygon, dtype=float)
            rows.append(np.column_stack((p, np.roll(p, -1, axis=0))))
        e = np.concatenate(rows) if rows else np.empty((0, 4))
        grow = m.sense + m.v0 * m.dt
        box = (
            (
                e[:, [0, 2]].min() - grow,
                e[:, [1, 3]].min() - grow,
                e[:, [0, 2]].max() + grow,
                e[:, [1, 3]].max() + grow,
            )
            if e.shape[0]
            else (0.0, 0.0, 0.0, 0.0)
        )
        d = e[:, 2:] - e[:, :2]
        normals = np.column_stack((-d[:, 1], d[:, 0])) / np.hypot(d[:, 0], d[:, 1])[:, None]
        offsets = np.einsum("ij,ij->i", normals, e[:, :2])
        a = scenario.arena
        far = np.array([a.width, a.height]) - max(m.sense, m.v0 * m.dt)
        return cls(a.width, a.height, m.sense, m.v0 * m.dt, e, box, normals, offsets, far)


def _nearest_on_edges(
    x: np.ndarray, y: np.ndarray, e: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest point on any obstacle edge, and its distance."""
    x0, y0, x1, y1 = (e[:, k][None, :] for k in range(4))
    dx, dy = x1 - x0, y1 - y0
    t = np.clip(((x[:, None] - x0) * dx + (y[:, None] - y0) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    qx, qy = x0 + t * dx, y0 + t * dy
    d2 = (qx - x[:, None]) ** 2 + (qy - y[:, None]) ** 2
    k = np.argmin(d2, axis=1)
    r = np.arange(x.size)
    return qx[r, k], qy[r, k], np.sqrt(d2[r, k])


def _segments_cross(ax, ay, bx, by, e: np.ndarray) -> np.ndarray:
    """Whether each move a→b touches any obstacle edge."""
    if e.shape[0] == 0:
        return np.zeros(ax.shape, dtype=bool)
    x0, y0, x1, y1 = (e[:, k][None, :] for k in range(4))
    ax, ay, bx, by = ax[:, None], ay[:, None], bx[:, None], by[:, None]

    def orient(px, py, qx, qy, rx, ry):
        return (qx - px) * (ry - py) - (qy - py) * (rx - px)

    d1 = orient(x0, y0, x1, y1, ax, ay)
    d2 = orient(x0, y0, x1, y1, bx, by)
    d3 = orient(ax, ay, bx, by, x0, y0)
    d4 = orient(ax, ay, bx, by, x1, y1)
    return np.any((d1 * d2 <= 0.0) & (d3 * d4 <= 0.0), axis=1)


def _one_step(
    px: np.ndarray, py: np.ndarray, h: np.ndarray, g: _Geometry
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One motion step of the full rule for these bodies: avoidance, move, free-space test."""
    sense, e = g.sense, g.edges
    # Contact normals of the walls within the sensing gap, summed.
    nx = (px <= sense).astype(float) - (px >= g.width - sense)
    ny = (py <= sense).astype(float) - (py >= g.height - sense)
    # Only bodies near an obstacle's bounding box can touch it.
    b = g.box
    near = (
        np.flatnonzero((px >= b[0]) & (px <= b[2]) & (py >= b[1]) & (py <= b[3]))
        if e.shape[0]
        else None
    )
    if near is not None and near.size:
        qx, qy, dq = _nearest_on_edges(px[near], py[near], e)
        hit = (dq <= sense) & (dq > 0.0)
        safe = np.where(hit, dq, 1.0)
        nx[near] += np.where(hit, (px[near] - qx) / safe, 0.0)
        ny[near] += np.where(hit, (py[near] - qy) / safe, 0.0)
    ex, ey = np.cos(h), np.sin(h)
    norm = np.hypot(nx, ny)
    touch = norm > 0.0
    if touch.any():
        nx, ny = nx / np.where(touch, norm, 1.0), ny / np.where(touch, norm, 1.0)
        dot = ex * nx + ey * ny
        turn = dot < 0.0
        ex = np.where(turn, ex - 2 * dot * nx, ex)
        ey = np.where(turn, ey - 2 * dot * ny, ey)
        h = np.where(turn, np.arctan2(ey, ex), h)
    bx, by = px + g.step * ex, py + g.step * ey
    ok = (bx >= 0.0) & (bx <= g.width) & (by >= 0.0) & (by <= g.height)
    if near is not None and near.size:
        # A move from free space into an obstacle crosses one of its edges.
        ok[near] &= ~_segments_cross(px[near], py[near], bx[near], by[near], e)
    return np.where(ok, bx, px), np.where(ok, by, py), h


def _free_steps(p: np.ndarray, e: np.ndarray, g: _Geometry, left: np.ndarray) -> np.ndarray:
    """Steps each body can go straight on without any wall or edge within reach (at most ``left``).

    ``p`` and ``e`` are the bodies' positions and unit headings, (k, 2). A
    lower bound: for j below it, the body after j straight steps is farther
    than max(sense, step) from every wall and obstacle edge, so that the full
    rule would neither turn it nor stop its move.
    """
    reach, s = max(g.sense, g.step), g.step
    with np.errstate(divide="ignore", invalid="ignore"):
        # Walls: the gap along the heading, in steps (0/0, a body on the
        # line of reach moving along it, is no bound: fmin skips it).
        gap = np.where(e < 0.0, p - reach, g.far - p)
        bound = np.fmin.reduce(gap / (np.abs(e) * s), axis=1)
        if g.edges.shape[0]:
            d = _edge_distances(p[:, 0], p[:, 1], g.edges)
            # Signed distance to each edge's line, and the speed towards it.
            c = p @ g.normals.T - g.offsets
            towards = -np.sign(c) * (e @ g.normals.T)
            line = np.where(towards > 0.0, (np.abs(c) - reach) / (towards * s), np.inf)
            bound = np.fmin(bound, np.maximum((d - reach) / s, line).min(axis=1))
    bound = np.fmin(bound, left)
    return np.clip(np.floor(bound - _STRIDE_SLACK) + 1.0, 0.0, left).astype(np.int64)


def _edge_distances(x: np.ndarray, y: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Distance of each body to each obstacle edge: an (n, edges) array."""
    x0, y0, x1, y1 = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    dx, dy = x1 - x0, y1 - y0
    rx, ry = x[:, None] - x0, y[:, None] - y0
    t = np.clip((rx * dx + ry * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(rx - t * dx, ry - t * dy)


def _straight(p: np.ndarray, d: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Positions ``p`` (k, 2) after ``m`` steps of ``d`` each, summed one step after the other (as single steps would)."""
    acc = np.empty((int(m.max()) + 1, *p.shape))
    acc[0] = p
    acc[1:] = d
    np.cumsum(acc, axis=0, out=acc)
    return acc[m, np.arange(p.shape[0])]


def _move(
    pos: np.ndarray, heading: np.ndarray, movers: np.ndarray, steps: int, g: _Geometry
) -> int:
    """Make the ``steps`` motion steps of one cycle for the moving bodies; return the strides taken."""
    p, h = pos[movers], heading[movers]
    left = np.full(movers.size, steps, dtype=np.int64)
    todo = np.arange(movers.size)
    strides = 0
    while todo.size:
        strides += 1
        hh = h[todo]
        e = np.column_stack((np.cos(hh), np.sin(hh)))
        m = _free_steps(p[todo], e, g, left[todo])
        go = m > 0
        a, mg = todo[go], m[go]
        if a.size:
            p[a] = _straight(p[a], g.step * e[go], mg)
            left[a] -= mg
        # A body the bound stopped short of its cycle's end is within reach
        # of a wall or an edge (or nearly): one step of the full rule.
        b = todo[left[todo] > 0]
        if b.size:
            p[b, 0], p[b, 1], h[b] = _one_step(p[b, 0], p[b, 1], h[b], g)
            left[b] -= 1
        todo = b[left[b] > 0]
    pos[movers], heading[movers] = p, h
    return strides


def _groupwise_rank(group: np.ndarray, key: np.ndarray) -> np.ndarray:
    """Rank of each element within its group, in increasing ``key``."""
    order = np.lexsort((key, group))
    g = group[order]
    start = np.r_[0, np.flatnonzero(g[1:] != g[:-1]) + 1]
    counts = np.diff(np.r_[start, g.size])
    rank_sorted = np.arange(g.size) - np.repeat(start, counts)
    rank = np.empty_like(rank_sorted)
    rank[order] = rank_sorted
    return rank


class _Swarm:
    """The swarm's arrays and the two halves of a cycle: the beacons' learning and the foragers' choice."""

    def __init__(self, sc: Scenario, rng: np.random.Generator) -> None:
        n = sc.swarm.n
        self.sc, self.rng, self.n = sc, rng, n
        self.pos = np.zeros((n, 2))
        self.heading = np.zeros(n)
        self.state = np.full(n, INACTIVE)
        self.w = np.zeros((n, 2))
        self.u = np.zeros((n, 2, 2))
        self.last = np.zeros((n, 2))
        self.sent_delta = np.zeros(n)
        self.sent_v = np.zeros((n, 2))
        self.sent_s = np.full(n, INACTIVE)
        self.switch_times: list[float] = []
        self.pos[0] = sc.nest.center
        self.state[0] = BEACON

    def release(self, ids: np.ndarray) -> None:
        rng, cs, rs = self.rng, np.asarray(self.sc.nest.center, dtype=float), self.sc.nest.radius
        r = rs * np.sqrt(rng.uniform(0.0, 1.0, ids.size))
        t = rng.uniform(0.0, 2 * math.pi, ids.size)
        self.pos[ids] = cs + np.column_stack((r * np.cos(t), r * np.sin(t)))
        self.heading[ids] = rng.uniform(-math.pi, math.pi, ids.size)
        self.state[ids] = F1
        self.last[ids] = self.pos[ids]

    def learn(self, i: np.ndarray, j: np.ndarray, mu: np.ndarray) -> None:
        """Beacons: the weight and guide updates from the forager packets of the previous cycle."""
        a, n, state, sent_s = self.sc.algorithm, self.n, self.state, self.sent_s
        bf = (state[j] == BEACON) & (sent_s[i] > 0)
        if not bf.any():
            return
        bi, bj, bmu = i[bf], j[bf], mu[bf]
        # The cap is on all the forager packets a beacon drains, as in the
        # simulator's drain, not per state.
        keep = _groupwise_rank(bj, self.rng.random(bi.size)) < a.max_signals
        bi, bj, bmu = bi[keep], bj[keep], bmu[keep]
        # Both states at once: bin 2b + s − 1 holds what beacon b heard of state s,
        # in the order heard (as a bincount per state would sum it).
        k = 2 * bj + (sent_s[bi] - 1)
        cnt = np.bincount(k, minlength=2 * n).reshape(n, 2)
        got = cnt > 0
        vx, vy = eq.noisy_velocity((self.sent_v[bi, 0], self.sent_v[bi, 1]), bmu)
        c = cnt[got]
        mean_d = np.bincount(k, self.sent_delta[bi], 2 * n).reshape(n, 2)[got] / c
        mvx = np.bincount(k, vx, 2 * n).reshape(n, 2)[got] / c
        mvy = np.bincount(k, vy, 2 * n).reshape(n, 2)[got] / c
        # The package's updates, on the mean of what each beacon heard.
        self.w[got] = eq.weight_update(self.w[got], [mean_d], a.rho)
        ux, uy = eq.guide_update((self.u[..., 0][got], self.u[..., 1][got]), [(mvx, mvy)], a.rho)
        self.u[..., 0][got], self.u[..., 1][got] = ux, uy

    def choose(self, i: np.ndarray, j: np.ndarray, mu: np.ndarray, t: float) -> int:
        """Foragers: read the beacons in range, switch, reward, steer; return the switches made."""
        sc, n, rng, state, pos = self.sc, self.n, self.rng, self.state, self.pos
        a, tau = sc.algorithm, sc.clock.tau
        is_f = (state == F1) | (state == F2)
        fb = is_f[j] & (state[i] == BEACON)
        fi, fj, fmu = i[fb], j[fb], mu[fb]
        heard = np.bincount(fj, minlength=n) > 0
        x, y = pos[:, 0], pos[:, 1]
        (sx, sy), rs = sc.nest.center, sc.nest.radius
        (tx, ty), rt = sc.target.center, sc.target.radius
        in_s = eq.in_disc(x, y, sx, sy, rs * rs)
        in_t = eq.in_disc(x, y, tx, ty, rt * rt)
        # Algorithm 2's order: the transition first, then reward and guide in the state now.
        flip = is_f & heard & (((state == F2) & in_s) | ((state == F1) & in_t))
        k_flip = int(np.count_nonzero(flip))
        self.switch_times.extend([t] * k_flip)
        state[flip] = 3 - state[flip]
        s_f = state[fj]
        own = eq.noisy_weight(self.w[fi, s_f - 1], fmu)
        opp = eq.noisy_weight(self.w[fi, 2 - s_f], fmu)
        top_own = np.zeros(n)
        np.maximum.at(top_own, fj, own)
        top_opp = np.zeros(n)
        np.maximum.at(top_opp, fj, opp)
        gx = np.bincount(fj, opp * self.u[fi, 2 - s_f, 0], n)
        gy = np.bincount(fj, opp * self.u[fi, 2 - s_f, 1], n)

        gamma = np.where(((state == F1) & in_s) | ((state == F2) & in_t), a.r, 0.0)
        new_beacon = is_f & ~heard
        self.sent_s = np.where(is_f & heard, state, INACTIVE)
        self.sent_delta = gamma + a.lam * top_own
        self.sent_v = (pos - self.last) / tau
        # The arrival packet's velocity, read as algorithm.arrival_velocity says.
        rule = ("inbound", "none", "outbound").index(a.arrival_velocity)
        self.sent_v[flip, 0], self.sent_v[flip, 1] = eq.arrival_velocity(
            self.sent_v[flip, 0], self.sent_v[flip, 1], rule
        )
        self.last = pos.copy()

        heading = self.heading
        heading[flip] = heading[flip] + math.pi
        stay = is_f & heard & ~flip
        explore = stay & (
            (rng.random(n) < a.eps) | (top_opp < a.w_min) | ((gx == 0.0) & (gy == 0.0))
        )
        guided = stay & ~explore
        k_explore = int(np.count_nonzero(explore))
        if a.turn == "uniform":
            heading[explore] += eq.uniform_turn(rng.random(k_explore))
        else:
            heading[explore] += a.turn_std * rng.standard_normal(k_explore)
        heading[guided] = np.arctan2(gy[guided], gx[guided])
        heading[:] = (heading + math.pi) % (2 * math.pi) - math.pi
        state[new_beacon] = BEACON
        self.w[new_beacon] = 0.0
        self.u[new_beacon] = 0.0
        return k_flip


def simulate_lockstep(scenario: Scenario, seed: int = 0) -> LockstepResult:
    """Run ``scenario`` (point bodies, ideal channel) in lock-step; return a few counts."""
    rng = np.random.default_rng(seed)
    sc = scenario
    n, tau, dt = sc.swarm.n, sc.clock.tau, sc.motion.dt
    delta, sigma = sc.radio.range, math.sqrt(sc.algorithm.sigma2)
    geometry = _Geometry.of(sc)
    sw = _Swarm(sc, rng)
    pending = np.arange(1, n)
    batch = sc.swarm.release_batch or n
    next_release = 0.0
    steps_per_cycle = int(round(tau / dt))
    cycles = int(round(sc.run.duration / tau))
    switches = strides = 0
    for k in range(cycles):
        t = k * tau
        while pending.size and next_release <= t + 1e-9:
            sw.release(pending[:batch])
            pending = pending[batch:]
            next_release += sc.swarm.release_every

        # -- the cycle of every robot, at once -----------------------------
        active = np.flatnonzero(sw.state != INACTIVE)
        pairs = cKDTree(sw.pos[active]).query_pairs(delta, output_type="ndarray")
        i = np.concatenate((active[pairs[:, 0]], active[pairs[:, 1]]))
        j = np.concatenate((active[pairs[:, 1]], active[pairs[:, 0]]))  # j hears i
        mu = 1.0 + sigma * rng.standard_normal(i.size)
        sw.learn(i, j, mu)
        switches += sw.choose(i, j, mu, t)

        # -- the motion steps until the next cycle -------------------------
        movers = np.flatnonzero((sw.state == F1) | (sw.state == F2))
        strides += _move(sw.pos, sw.heading, movers, steps_per_cycle, geometry)

    return LockstepResult(
        n=n,
        duration=sc.run.duration,
        cycles=int(cycles * n),
        motion_steps=cycles * steps_per_cycle,
        round_trips=switches / 2.0,
        beacons=int(np.count_nonzero(sw.state == BEACON)),
        switch_times=np.asarray(sw.switch_times),
        final={
            "pos": sw.pos,
            "state": sw.state,
            "heading": sw.heading,
            "weights": sw.w,
            "guides": sw.u,
        },
        strides=strides,
    )
