"""Synthetic traffic on a bare channel, for validating the medium against theory.

Robots here are only radios: static bodies with no control law. Used by the
channel tests and by ``analysis/channel_validation.py``.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence

import numpy as np
import simpy

from .arena import Arena
from .medium import CAUSES, KIND_BEACON, Medium
from .motion import Motion
from .params import ArenaParams, MotionParams, RadioParams, RegionParams

__all__ = ["bare_channel", "poisson_throughput"]


def bare_channel(
    radio: RadioParams, positions: Sequence[tuple[float, float]], seed: int = 0
) -> tuple[simpy.Environment, Motion, Medium]:
    """Build a channel of static radios at ``positions`` in a 10 m × 10 m arena.

    Every radio reads beacon-kind packets (``medium.wants``); noise is off.

    Returns
    -------
    env, motion, medium
    """
    env = simpy.Environment()
    arena = Arena(ArenaParams(width=10.0, height=10.0), RegionParams((1.0, 1.0), 0.5), RegionParams((9.0, 9.0), 0.5))
    motion = Motion(env, MotionParams(body="particle"), arena, len(positions))
    for i, xy in enumerate(positions):
        motion.place(i, np.asarray(xy, dtype=float), 0.0, 0.0)
    rngs = np.random.SeedSequence(seed).spawn(2)
    medium = Medium(radio, motion, len(positions), np.random.default_rng(rngs[0]), np.random.default_rng(rngs[1]), 0.0)
    medium.wants[:] = KIND_BEACON
    return env, motion, medium


def poisson_throughput(
    load: float, airtime: float = 0.01, senders: int = 20, horizon: float = 40.0, seed: int = 0
) -> float:
    """Throughput S at a receive-only radio amid Poisson senders (pure ALOHA).

    ``senders`` radios on a circle of radius 0.5 m around the listener each
    send packets of ``airtime`` seconds as a Poisson process, with a total
    offered load of ``load`` packets per airtime (G). Collisions are on and
    there is no capture.

    Returns
    -------
    float
        S, successful packets at the listener per airtime; theory: G·e^(−2G).
    """
    ring = [
        (5.0 + 0.5 * math.cos(2 * math.pi * k / senders), 5.0 + 0.5 * math.sin(2 * math.pi * k / senders))
        for k in range(senders)
    ]
    radio = RadioParams(range=2.0, airtime=airtime, collisions=True)
    env, _, medium = bare_channel(radio, ring + [(5.0, 5.0)], seed)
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
