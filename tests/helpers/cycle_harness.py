"""One robot event in, state and packet out: the adapter the cycle tests use.

The tests of one control-law cycle (``tests/swarm/test_cycle.py``) talk only to
this module. It is the single place that knows how a run is built inside
(the world, the motion arrays, the medium's buffers, the policy stream), so
that a rewrite of those internals changes this file and not the tests.

A :class:`Cycle` is a small world of a shipped scenario (the paper's open
arena) with no process running: robots are put in a state at a position,
beacons are given their ω and u, packets are put into a robot's window with
the μ of their reception, and one robot event is run at a given time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eventswarm.core.state import PI, POOL
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio import rules
from eventswarm.radio.packets import KIND_BEACON, KIND_FORAGER, SCALARS
from eventswarm.swarm.env import SwarmEnv
from helpers import scenario

__all__ = ["BEACON", "F1", "F2", "Cycle", "Outcome"]

Vec = tuple[float, float]


class ControlledDraws:
    """The policy's uniform and normal draws, set by the test (NaN once they run out)."""

    def __init__(self, world: SwarmEnv) -> None:
        self._pools = world.view.pools
        self.set((), ())

    def set(self, uniforms: Sequence[float], normals: Sequence[float]) -> None:
        for k, values in ((POOL.UNIFORM, uniforms), (POOL.NORMAL, normals)):
            self._pools.rand[k] = np.nan
            self._pools.rand[k, : len(values)] = values
            self._pools.at[k] = 0

    @property
    def used_u(self) -> int:
        return int(self._pools.at[POOL.UNIFORM])

    @property
    def used_n(self) -> int:
        return int(self._pools.at[POOL.NORMAL])


@dataclass(frozen=True)
class Outcome:
    """What one robot event left behind.

    ``kind`` is ``"beacon"``, ``"forager"`` or ``None`` (silent); ``payload``
    is the broadcast's scalars in the order they are sent.
    """

    state: int
    heading: float
    speed: float
    kind: str | None
    payload: tuple[float, ...]
    w: tuple[float, float]
    u: tuple[Vec, Vec]
    uniforms_drawn: int
    normals_drawn: int


class Cycle:
    """A world in which single robot events can be run by hand.

    Parameters
    ----------
    policy : str
        The scenario's ``policy``.
    n : int
        Robots in the world; none is placed until :meth:`place` is called.
    overrides : str
        Further ``KEY=VALUE`` scenario overrides (e.g. ``"algorithm.eps=0.0"``).
    """

    def __init__(self, policy: str = "self-guided", n: int = 12, *overrides: str) -> None:
        sc = scenario("paper-open", f'policy="{policy}"', f"swarm.n={n}", *overrides)
        self.scenario = sc
        self.world = SwarmEnv(sc, seed=0)
        self.stream = ControlledDraws(self.world)
        self._t0 = 0.0

    # -- geometry of the arena ----------------------------------------------------

    @property
    def nest(self) -> Vec:
        c = self.world.arena.nest_center
        return float(c[0]), float(c[1])

    @property
    def target(self) -> Vec:
        c = self.world.arena.target_center
        return float(c[0]), float(c[1])

    @property
    def nest_radius(self) -> float:
        return float(self.world.arena.nest_radius)

    @property
    def target_radius(self) -> float:
        return float(self.world.arena.target_radius)

    # -- setting up a situation -----------------------------------------------------

    def place(self, i: int, xy: Vec, state: int, heading: float = 0.0) -> None:
        """Put robot ``i`` at ``xy`` in ``state`` with ``heading``, moving at v₀ unless a beacon."""
        speed = 0.0 if state == BEACON else self.scenario.motion.v0
        self.world.motion.place(i, (float(xy[0]), float(xy[1])), heading, speed)  # type: ignore[arg-type]
        robot = self.world.robots[i]
        self.world.switch(robot, state, 0.0)
        robot.alive = True
        robot.last_xy = (float(xy[0]), float(xy[1]))
        robot.last_t = self.world.motion.t_pos

    def set_beacon(self, i: int, w: Vec, u: tuple[Vec, Vec]) -> None:
        """Give beacon ``i`` the weights (ω^{F₁}, ω^{F₂}) and guides (u^{F₁}, u^{F₂})."""
        robot = self.world.robots[i]
        robot.w = [float(w[0]), float(w[1])]
        robot.u = [(float(u[0][0]), float(u[0][1])), (float(u[1][0]), float(u[1][1]))]

    def moved(self, i: int, from_xy: Vec, since: float, now: float) -> None:
        """Say that robot ``i`` was at ``from_xy`` at time ``since`` and its position is from ``now``."""
        robot = self.world.robots[i]
        robot.last_xy = (float(from_xy[0]), float(from_xy[1]))
        robot.last_t = since
        self.world.motion.t_pos = now

    def controlled_draws(
        self, uniforms: Sequence[float] = (), normals: Sequence[float] = ()
    ) -> None:
        """The policy stream hands out exactly these draws, in this order."""
        self.stream.set(uniforms, normals)

    def _deliver(
        self, i: int, sender: int, kind: int, payload: tuple[float, ...], mu: float, at: float
    ) -> None:
        # A successful reception put straight into the buffer of ``i`` by the
        # radio's own rule (radio.rules.receive), with the chosen noise μ.
        medium = self.world.medium
        s = self.world.view.ready()
        medium.state.pi[PI.IN_RANGE] += 1
        rules.receive(s, i, sender, at, at, kind, np.asarray(payload, dtype=float), mu, 0.1, 0)

    def hear_beacon(
        self, i: int, sender: int, w: Vec, u: tuple[Vec, Vec], mu: float = 1.0, at: float = 0.5
    ) -> None:
        """Robot ``i`` received, in its window, a beacon packet of ``sender`` carrying ω and u, with noise μ."""
        payload = (float(w[0]), float(w[1]), u[0][0], u[0][1], u[1][0], u[1][1])
        self._deliver(i, sender, KIND_BEACON, tuple(float(x) for x in payload), mu, at)

    def hear_forager(
        self,
        i: int,
        sender: int,
        state: int,
        delta: float,
        v: Vec,
        mu: float = 1.0,
        at: float = 0.5,
    ) -> None:
        """Robot ``i`` received a forager packet of ``sender``: its state, Δ and velocity, with noise μ."""
        self._deliver(
            i, sender, KIND_FORAGER, (float(state), float(delta), float(v[0]), float(v[1])), mu, at
        )

    def move(self, i: int, xy: Vec) -> None:
        """Move robot ``i`` to ``xy`` (as the motion process would have)."""
        self.world.motion.place(
            i,
            (float(xy[0]), float(xy[1])),
            float(self.world.motion.heading[i]),  # type: ignore[arg-type]
            float(self.world.motion.speed[i]),
        )

    def broadcast(self, j: int, at: float) -> None:
        """Beacon ``j`` broadcasts what it holds at time ``at``, through the scenario's channel."""
        robot = self.world.robots[j]
        payload = (robot.w[0], robot.w[1], *robot.u[0], *robot.u[1])
        self.world.medium.broadcast(j, at, KIND_BEACON, tuple(float(x) for x in payload))

    def forager_broadcast(
        self, j: int, at: float, state: int, delta: float, v: Vec = (0.0, 0.0)
    ) -> None:
        """Forager ``j`` broadcasts (s, Δ, ṽ) at time ``at``, through the scenario's channel."""
        payload = (float(state), float(delta), float(v[0]), float(v[1]))
        self.world.medium.broadcast(j, at, KIND_FORAGER, payload)

    # -- running one event ----------------------------------------------------------

    def step(self, i: int, t: float = 1.0) -> Outcome:
        """Run one cycle of robot ``i`` at time ``t`` and return what it left."""
        world = self.world
        robot = world.robots[i]
        u0, n0 = self.stream.used_u, self.stream.used_n
        world.state.out[0] = -1
        packet = world.robot_cycle(robot, t, t + robot.period)
        if packet is None:
            # The compiled event sent its packet itself; it is left in the store.
            out = world.state.out
            if out[0] >= 0:
                size = SCALARS[int(out[0])]
                packet = (int(out[0]), tuple(out[1 : 1 + size].tolist()))
        kind = (
            None if packet is None else {KIND_BEACON: "beacon", KIND_FORAGER: "forager"}[packet[0]]
        )
        payload = () if packet is None else tuple(float(x) for x in packet[1])
        return Outcome(
            state=robot.state,
            heading=float(world.motion.heading[i]),
            speed=float(world.motion.speed[i]),
            kind=kind,
            payload=payload,
            w=(float(robot.w[0]), float(robot.w[1])),
            u=(tuple(robot.u[0]), tuple(robot.u[1])),  # type: ignore[arg-type]
            uniforms_drawn=self.stream.used_u - u0,
            normals_drawn=self.stream.used_n - n0,
        )

    @property
    def spurious(self) -> dict[str, int]:
        """Spurious-beacon counters of the world, total and by cause."""
        w = self.world
        channel, motion, other = w.state.spurious()
        return {"total": w.spurious, "channel": channel, "motion": motion, "other": other}
