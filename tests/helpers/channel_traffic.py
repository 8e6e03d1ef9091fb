"""Channel set-ups for validating the medium against theory.

The channel tests' own (``tests/radio/test_rules.py``); the figures of
docs/communication.md come from the same set-ups (``scenarios/channel-study.toml``,
``analysis/channel_aloha.py``).
:func:`channel_scenario` is a whole run of static robots; :func:`bare_channel`
and :func:`poisson_throughput` drive radios with no robot at all.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence

import numpy as np
import simpy

from eventswarm.config.params import ArenaParams, MotionParams, RadioParams, RegionParams, Scenario
from eventswarm.config.scenario import scenario_from_dict
from eventswarm.core.state import new_state
from eventswarm.core.view import StateView
from eventswarm.radio.medium import CAUSES, Medium
from eventswarm.radio.packets import KIND_BEACON
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion

__all__ = ["bare_channel", "channel_scenario", "poisson_throughput"]


def channel_scenario(n: int, airtime: float, duration: float, **radio: object) -> Scenario:
    """n static robots, all within range of each other, broadcasting once per τ = 1 s.

    Clocks are async with a 5 % drift so that the relative phases of every pair
    sweep the period during a run.
    """
    data = {
        "policy": "static",
        "run": {"duration": duration, "sample_every": duration, "snapshot_every": duration},
        "swarm": {"n": n},
        "algorithm": {"max_signals": 0},
        "clock": {"mode": "async", "drift": 0.05, "tau": 1.0},
        "radio": {
            "range": 1.0,
            "airtime": airtime,
            "collisions": True,
            "half_duplex": True,
            **radio,
        },
        "motion": {"body": "particle"},
        "arena": {"width": 0.6, "height": 0.6},
        "nest": {"center": [0.15, 0.3], "radius": 0.1},
        "target": {"center": [0.45, 0.3], "radius": 0.1},
    }
    sc, _ = scenario_from_dict(data)
    return sc


def bare_channel(
    radio: RadioParams, positions: Sequence[tuple[float, float]], seed: int = 0
) -> tuple[simpy.Environment, Motion, Medium]:
    """Build a channel of static radios at ``positions`` in a 10 m × 10 m arena.

    Every radio reads beacon-kind packets (``medium.state.wants``); noise is off.

    Returns
    -------
    env, motion, medium
    """
    env = simpy.Environment()
    arena = Arena(
        ArenaParams(width=10.0, height=10.0),
        RegionParams((1.0, 1.0), 0.5),
        RegionParams((9.0, 9.0), 0.5),
    )
    view = StateView(new_state(len(positions)))
    motion = Motion(env, MotionParams(body="particle"), arena, view)
    for i, xy in enumerate(positions):
        motion.place(i, np.asarray(xy, dtype=float), 0.0, 0.0)
    rngs = np.random.SeedSequence(seed).spawn(2)
    medium = Medium(
        radio,
        view,
        np.random.default_rng(rngs[0]),
        np.random.default_rng(rngs[1]),
        0.0,
    )
    medium.state.wants[:] = KIND_BEACON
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
        (
            5.0 + 0.5 * math.cos(2 * math.pi * k / senders),
            5.0 + 0.5 * math.sin(2 * math.pi * k / senders),
        )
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
