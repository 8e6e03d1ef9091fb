"""Poisson senders around one listener: the radio medium alone, against pure ALOHA.

:func:`poisson_throughput` drives a :class:`~eventswarm.radio.medium.Medium` of static
radios with no robot (nothing of the swarm is in the loop), so it measures the simulator's
inside as ``benchmark.py`` does and is not part of the public API. The channel tests hold the
same set-up (``tests/channel_traffic.py``) with their own oracle, S = G·e^(−2G); this copy
produces the figure and table of ``docs/communication.md`` (``channel_validation.py``).
"""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np
import simpy

from eventswarm.config.params import ArenaParams, MotionParams, RadioParams, RegionParams
from eventswarm.core.state import new_state
from eventswarm.radio.medium import CAUSES, Medium
from eventswarm.radio.packets import KIND_BEACON
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion

__all__ = ["poisson_throughput"]


def _medium(
    env: simpy.Environment, radio: RadioParams, positions: list[tuple[float, float]], seed: int
) -> Medium:
    """A medium of static radios at ``positions`` in a 10 m × 10 m arena; all read beacons."""
    arena = Arena(
        ArenaParams(width=10.0, height=10.0),
        RegionParams((1.0, 1.0), 0.5),
        RegionParams((9.0, 9.0), 0.5),
    )
    motion = Motion(env, MotionParams(body="particle"), arena, len(positions))
    for i, xy in enumerate(positions):
        motion.place(i, np.asarray(xy, dtype=float), 0.0, 0.0)
    rngs = np.random.SeedSequence(seed).spawn(2)
    medium = Medium(
        radio,
        motion,
        new_state(
            len(positions), motion.pos, motion.heading, motion.speed, motion.active, motion.clock
        ),
        np.random.default_rng(rngs[0]),
        np.random.default_rng(rngs[1]),
        0.0,
    )
    medium.wants[:] = KIND_BEACON
    return medium


def poisson_throughput(
    load: float, airtime: float = 0.01, senders: int = 20, horizon: float = 40.0, seed: int = 0
) -> float:
    """Throughput S at a receive-only radio amid Poisson senders (pure ALOHA).

    ``senders`` radios on a circle of radius 0.5 m around the listener each send packets of
    ``airtime`` seconds as a Poisson process, with a total offered load of ``load`` packets
    per airtime (G). Collisions are on and there is no capture.

    Returns
    -------
    float
        S, successful packets at the listener per airtime; theory: G·e^(−2G).
    """
    ring = [
        (
            5.0 + 0.5 * math.cos(2 * math.pi * k / senders),
            5.0 + 0.5 * math.sin(2 * math.pi * k / senders),
        )
        for k in range(senders)
    ]
    env = simpy.Environment()
    radio = RadioParams(range=2.0, airtime=airtime, collisions=True)
    medium = _medium(env, radio, [*ring, (5.0, 5.0)], seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(7,)))
    mean_gap = airtime * senders / load

    def sender(i: int) -> Generator[simpy.Event, None, None]:
        while True:
            yield env.timeout(rng.exponential(mean_gap))
            medium.broadcast(i, env.now, KIND_BEACON, (0.0,) * 6)

    for i in range(senders):
        env.process(sender(i))
    env.run(until=horizon)
    medium.flush()
    return float(medium.heard_by[senders, CAUSES.index("delivered")] * airtime / horizon)
