"""The bare-SimPy floor of a run: eventswarm's processes and timeouts, with no work at all.

``analysis/benchmark.py`` times it beside each eventswarm run. A run of
eventswarm is one SimPy process per robot with its own clock, the motion
process, the release and the recorder's two clocks. :func:`simulate_floor`
builds the same processes in a bare ``simpy.Environment`` and lets each wait
for the same instants as in the run, and does nothing when it wakes:

- each robot waits for its first cycle, then for each next instant of its
  clock, t₀ + kτᵢ (async) or the grid kτ (sync), plus the jitter of
  ``clock.jitter`` drawn from the run's ``jitter`` stream, in the order the
  run draws it; its period τᵢ = τ(1 + dᵢ) and phase come from the run's
  ``clock`` stream, drawn as the run draws them, and its first cycle follows
  its release, taken from the run's trip log (the time it left ``INACTIVE``):
  the initial beacon at once, a forager after one full period (plus the phase
  in async mode). Listen and broadcast windows are no SimPy events in
  eventswarm (a window is a time stamp in the run's arrays), so there is none
  here either;
- the motion process wakes at every k·dt;
- the release wakes every ``swarm.release_every`` until the last batch is out;
- the recorder wakes at every sample and snapshot time and, in the idle
  window [T − W, T), every τ.

It needs the eventswarm run only for the release times (placement can delay a
batch in a crowded nest), and it counts its robot cycles, which must equal the
run's ``sim.cycles``: the same number of events, at the same times.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass

import numpy as np
import simpy

from eventswarm.config.params import Scenario
from eventswarm.core.numeric import SLACK
from eventswarm.core.streams import Streams

INACTIVE = -1


@dataclass
class FloorResult:
    cycles: int
    motion_steps: int
    #: Every SimPy event processed (timeouts and process starts).
    events: int


def release_times(trips: dict[str, np.ndarray] | object, n: int) -> np.ndarray:
    """The time each robot left ``INACTIVE`` in a run's trip log (NaN: never released)."""
    t = np.asarray(trips["t"], dtype=float)  # type: ignore[index]
    robot = np.asarray(trips["robot"], dtype=np.int64)  # type: ignore[index]
    first = np.asarray(trips["from"]) == INACTIVE  # type: ignore[index]
    out = np.full(n, np.nan)
    # The first release of each robot (a trip log is in time order).
    ids, at = np.unique(robot[first], return_index=True)
    out[ids] = t[first][at]
    return out


def simulate_floor(sc: Scenario, seed: int, released: np.ndarray) -> FloorResult:
    """Run the processes and timeouts of ``sc`` with seed ``seed``, with no work, to T."""
    env = simpy.Environment()
    streams = Streams(seed)
    clock, tau, n = sc.clock, sc.clock.tau, sc.swarm.n
    rng = streams.generator("clock")
    if clock.mode == "async":
        drift = rng.uniform(-clock.drift, clock.drift, n) if clock.drift > 0.0 else np.zeros(n)
        phase = rng.uniform(0.0, tau, n)
    else:
        drift, phase = np.zeros(n), np.zeros(n)
    period = tau * (1.0 + drift)
    jitter = streams.buffered("jitter") if clock.jitter > 0.0 else None
    count = [0, 0, 0]  # cycles, motion steps, other wake-ups

    def robot(t0: float, p: float) -> Generator[simpy.Event, None, None]:
        timeout = env.timeout
        if clock.mode == "sync":
            origin, first = 0.0, round(t0 / p)
        else:
            origin, first = t0, 0

        def instant(k: int) -> float:
            t = origin + (first + k) * p
            if jitter is not None:
                bound = 0.45 * p
                t += min(bound, max(-bound, clock.jitter * jitter.normal()))
            return t

        yield timeout(t0 - env.now)
        k = 1
        nxt = instant(k)
        while True:
            count[0] += 1
            yield timeout(nxt - env.now)
            k += 1
            nxt = origin + (first + k) * p if jitter is None else instant(k)

    def release(order: list[tuple[float, int]]) -> Generator[simpy.Event, None, None]:
        # As the run's release: a round at t = 0, then one every release_every
        # while robots are left; each robot's process starts in its round.
        k = 0
        while k < len(order):
            while k < len(order) and order[k][0] <= env.now:
                t, i = order[k]
                env.process(robot(_first_cycle(sc, t, i == 0, period[i], phase[i]), period[i]))
                k += 1
            if k < len(order):
                yield env.timeout(sc.swarm.release_every)
                count[2] += 1

    def motion() -> Generator[simpy.Event, None, None]:
        k = 0
        while True:
            k += 1
            yield env.timeout(k * sc.motion.dt - env.now)
            count[1] += 1

    def recorder() -> Generator[simpy.Event, None, None]:
        run = sc.run
        k_sample = k_snap = 0
        while True:
            t_sample, t_snap = k_sample * run.sample_every, k_snap * run.snapshot_every
            t = min(t_sample, t_snap)
            yield env.timeout(t - env.now)
            count[2] += 1
            k_sample += t == t_sample
            k_snap += t == t_snap

    def watch() -> Generator[simpy.Event, None, None]:
        k = math.ceil(max(0.0, sc.run.duration - sc.run.idle_window) / tau - SLACK)
        while k * tau < sc.run.duration:
            yield env.timeout(max(0.0, k * tau - env.now))
            count[2] += 1
            k += 1

    order = sorted((float(t), int(i)) for i, t in enumerate(released) if not math.isnan(t))
    env.process(motion())
    env.process(recorder())
    env.process(watch())
    env.process(release(order))
    env.run(until=sc.run.duration)
    return FloorResult(count[0], count[1], sum(count) + len(order))


def _first_cycle(sc: Scenario, t: float, beacon: bool, period: float, phase: float) -> float:
    """The first cycle of a robot released at ``t``: as the run's ``SwarmEnv._first_cycle``."""
    tau = sc.clock.tau
    wait = 0.0 if beacon else tau
    if sc.clock.mode == "sync":
        return math.ceil((t + wait) / tau - SLACK) * tau
    return t + (period if wait else 0.0) + phase
