"""A plain vectorised, lock-step numpy implementation of the self-guided swarm, without a radio.

This is the yardstick of ``analysis/benchmark.py``: the same algorithm as
eventswarm's ``self-guided`` policy with point bodies, written the way one
would write it without any event model. Every robot cycles at the same
instants k·τ (the paper's lock-step Webots supervisor), neighbour sets come
from true positions (a k-d tree of all positions per cycle), and there is no
airtime, loss, collision or per-robot clock. What it keeps of the model:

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

BEACON, F1, F2, INACTIVE = 0, 1, 2, -1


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


def _edges(scenario: Scenario) -> np.ndarray:
    """Obstacle edges as rows (x0, y0, x1, y1)."""
    rows = []
    for ob in scenario.arena.obstacles:
        p = np.asarray(ob.polygon, dtype=float)
        q = np.roll(p, -1, axis=0)
        rows.append(np.column_stack((p, q)))
    return np.concatenate(rows) if rows else np.empty((0, 4))


def _inside_obstacle(x: np.ndarray, y: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Even-odd ray casting against every obstacle edge at once (strict interior)."""
    if e.shape[0] == 0:
        return np.zeros(x.shape, dtype=bool)
    x0, y0, x1, y1 = (e[:, k][None, :] for k in range(4))
    X, Y = x[:, None], y[:, None]
    crosses = (y0 > Y) != (y1 > Y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (Y - y0) * (x1 - x0) / (y1 - y0)
    return (np.count_nonzero(crosses & (X < xc), axis=1) % 2) == 1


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


def simulate_lockstep(scenario: Scenario, seed: int = 0) -> LockstepResult:
    """Run ``scenario`` (point bodies, ideal channel) in lock-step; return a few counts."""
    rng = np.random.default_rng(seed)
    a, m, sc = scenario.algorithm, scenario.motion, scenario
    n, tau, dt, v0 = sc.swarm.n, sc.clock.tau, m.dt, m.v0
    W, H = sc.arena.width, sc.arena.height
    cs, rs = np.asarray(sc.nest.center, dtype=float), sc.nest.radius
    ct, rt = np.asarray(sc.target.center, dtype=float), sc.target.radius
    delta, sense, sigma = sc.radio.range, m.sense, math.sqrt(a.sigma2)
    edges = _edges(sc)
    # Obstacle bounding box grown by the sensing gap and one step.
    grow = sense + v0 * dt
    box = (
        (
            edges[:, [0, 2]].min() - grow,
            edges[:, [1, 3]].min() - grow,
            edges[:, [0, 2]].max() + grow,
            edges[:, [1, 3]].max() + grow,
        )
        if edges.shape[0]
        else (0.0, 0.0, 0.0, 0.0)
    )

    pos = np.zeros((n, 2))
    heading = np.zeros(n)
    state = np.full(n, INACTIVE)
    w = np.zeros((n, 2))
    u = np.zeros((n, 2, 2))
    last = np.zeros((n, 2))
    sent_delta = np.zeros(n)
    sent_v = np.zeros((n, 2))
    sent_s = np.full(n, INACTIVE)
    switches = 0
    switch_times: list[float] = []

    def release(ids: np.ndarray) -> None:
        r = rs * np.sqrt(rng.uniform(0.0, 1.0, ids.size))
        t = rng.uniform(0.0, 2 * math.pi, ids.size)
        pos[ids] = cs + np.column_stack((r * np.cos(t), r * np.sin(t)))
        heading[ids] = rng.uniform(-math.pi, math.pi, ids.size)
        state[ids] = F1
        last[ids] = pos[ids]

    pos[0] = cs
    state[0] = BEACON
    pending = np.arange(1, n)
    batch = sc.swarm.release_batch or n
    next_release = 0.0
    steps_per_cycle = int(round(tau / dt))
    cycles = int(round(sc.run.duration / tau))
    steps = 0
    for k in range(cycles):
        t = k * tau
        while pending.size and next_release <= t + 1e-9:
            release(pending[:batch])
            pending = pending[batch:]
            next_release += sc.swarm.release_every

        # -- the cycle of every robot, at once -----------------------------
        active = np.flatnonzero(state != INACTIVE)
        tree = cKDTree(pos[active])
        pairs = tree.query_pairs(delta, output_type="ndarray")
        i = np.concatenate((active[pairs[:, 0]], active[pairs[:, 1]]))
        j = np.concatenate((active[pairs[:, 1]], active[pairs[:, 0]]))  # j hears i
        mu = 1.0 + sigma * rng.standard_normal(i.size)
        is_f = (state == F1) | (state == F2)

        # Beacons: update from the forager packets of the previous cycle.
        bf = (state[j] == BEACON) & (sent_s[i] > 0)
        if bf.any():
            bi, bj, bmu = i[bf], j[bf], mu[bf]
            # The cap is on all the forager packets a beacon drains, as in the
            # simulator's drain, not per state.
            keep = _groupwise_rank(bj, rng.random(bi.size)) < a.max_signals
            bi, bj, bmu = bi[keep], bj[keep], bmu[keep]
            for s in (F1, F2):
                sel = sent_s[bi] == s
                cnt = np.bincount(bj[sel], minlength=n)
                got = cnt > 0
                mean_d = np.bincount(bj[sel], sent_delta[bi[sel]], n)[got] / cnt[got]
                mvx = np.bincount(bj[sel], bmu[sel] * sent_v[bi[sel], 0], n)[got] / cnt[got]
                mvy = np.bincount(bj[sel], bmu[sel] * sent_v[bi[sel], 1], n)[got] / cnt[got]
                w[got, s - 1] = (1 - a.rho) * w[got, s - 1] + a.rho * mean_d
                u[got, s - 1, 0] = (1 - a.rho) * u[got, s - 1, 0] - a.rho * mvx
                u[got, s - 1, 1] = (1 - a.rho) * u[got, s - 1, 1] - a.rho * mvy

        # Foragers: read the beacons in range; in Algorithm 2's order, check the
        # transition first, then reward and guide in the state now.
        fb = is_f[j] & (state[i] == BEACON)
        fi, fj, fmu = i[fb], j[fb], mu[fb]
        heard = np.bincount(fj, minlength=n) > 0
        x, y = pos[:, 0], pos[:, 1]
        in_s = (x - cs[0]) ** 2 + (y - cs[1]) ** 2 <= rs * rs
        in_t = (x - ct[0]) ** 2 + (y - ct[1]) ** 2 <= rt * rt
        flip = is_f & heard & (((state == F2) & in_s) | ((state == F1) & in_t))
        switches += int(np.count_nonzero(flip))
        switch_times.extend([t] * int(np.count_nonzero(flip)))
        state[flip] = 3 - state[flip]
        s_f = state[fj]
        own = np.abs(fmu) * w[fi, s_f - 1]
        opp = np.abs(fmu) * w[fi, 2 - s_f]
        top_own = np.zeros(n)
        np.maximum.at(top_own, fj, own)
        top_opp = np.zeros(n)
        np.maximum.at(top_opp, fj, opp)
        gx = np.bincount(fj, opp * u[fi, 2 - s_f, 0], n)
        gy = np.bincount(fj, opp * u[fi, 2 - s_f, 1], n)

        gamma = np.where(((state == F1) & in_s) | ((state == F2) & in_t), a.r, 0.0)
        new_beacon = is_f & ~heard
        sent_s = np.where(is_f & heard, state, INACTIVE)
        sent_delta = gamma + a.lam * top_own
        sent_v = (pos - last) / tau
        # The arrival packet's velocity, read as algorithm.arrival_velocity says.
        sent_v[flip] *= {"inbound": 1.0, "none": 0.0, "outbound": -1.0}[a.arrival_velocity]
        last = pos.copy()

        heading[flip] = heading[flip] + math.pi
        stay = is_f & heard & ~flip
        explore = stay & (
            (rng.random(n) < a.eps) | (top_opp < a.w_min) | ((gx == 0.0) & (gy == 0.0))
        )
        guided = stay & ~explore
        k_explore = int(np.count_nonzero(explore))
        if a.turn == "uniform":
            heading[explore] += math.pi * (1.0 - 2.0 * rng.random(k_explore))
        else:
            heading[explore] += a.turn_std * rng.standard_normal(k_explore)
        heading[guided] = np.arctan2(gy[guided], gx[guided])
        heading[:] = (heading + math.pi) % (2 * math.pi) - math.pi
        state[new_beacon] = BEACON
        w[new_beacon] = 0.0
        u[new_beacon] = 0.0

        # -- the motion steps until the next cycle -------------------------
        movers = np.flatnonzero((state == F1) | (state == F2))
        step = v0 * dt
        for _ in range(steps_per_cycle):
            steps += 1
            px, py = pos[movers, 0], pos[movers, 1]
            # Contact normals of the walls within the sensing gap, summed.
            nx = (px <= sense).astype(float) - (px >= W - sense)
            ny = (py <= sense).astype(float) - (py >= H - sense)
            # Only bodies near an obstacle's bounding box can touch it.
            near = (
                np.flatnonzero((px >= box[0]) & (px <= box[2]) & (py >= box[1]) & (py <= box[3]))
                if edges.shape[0]
                else None
            )
            if near is not None and near.size:
                qx, qy, dq = _nearest_on_edges(px[near], py[near], edges)
                hit = (dq <= sense) & (dq > 0.0)
                safe = np.where(hit, dq, 1.0)
                nx[near] += np.where(hit, (px[near] - qx) / safe, 0.0)
                ny[near] += np.where(hit, (py[near] - qy) / safe, 0.0)
            h = heading[movers]
            ex, ey = np.cos(h), np.sin(h)
            norm = np.hypot(nx, ny)
            touch = norm > 0.0
            if touch.any():
                nx, ny = nx / np.where(touch, norm, 1.0), ny / np.where(touch, norm, 1.0)
                dot = ex * nx + ey * ny
                turn = dot < 0.0
                ex = np.where(turn, ex - 2 * dot * nx, ex)
                ey = np.where(turn, ey - 2 * dot * ny, ey)
                heading[movers] = np.where(turn, np.arctan2(ey, ex), h)
            bx, by = px + step * ex, py + step * ey
            ok = (bx >= 0.0) & (bx <= W) & (by >= 0.0) & (by <= H)
            if near is not None and near.size:
                # A move from free space into an obstacle crosses one of its edges.
                ok[near] &= ~_segments_cross(px[near], py[near], bx[near], by[near], edges)
            pos[movers, 0] = np.where(ok, bx, px)
            pos[movers, 1] = np.where(ok, by, py)

    return LockstepResult(
        n=n,
        duration=sc.run.duration,
        cycles=int(cycles * n),
        motion_steps=steps,
        round_trips=switches / 2.0,
        beacons=int(np.count_nonzero(state == BEACON)),
        switch_times=np.asarray(switch_times),
        final={"pos": pos, "state": state, "heading": heading, "weights": w, "guides": u},
    )
