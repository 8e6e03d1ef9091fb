"""Running one simulation: a scenario and a seed in, a :class:`RunResult` out.

:func:`simulate` runs a scenario with a seed and returns what it produced
(:class:`eventswarm.rundir.files.RunResult`); :func:`eventswarm.rundir.files.write_run`
stores it as a run directory. The keys of its metrics, and their order, are those of
:data:`eventswarm.config.metric_keys.METRICS`.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from eventswarm.config.metric_keys import METRIC_KEYS
from eventswarm.config.params import Scenario
from eventswarm.config.scenario import ScenarioError, check_seed
from eventswarm.core import jit
from eventswarm.metrics.beacons import idle_share, path_distance, weights_against_fixed_point
from eventswarm.metrics.recovery import fault_metrics, twin_collapse
from eventswarm.metrics.trips import (
    forager_stints,
    forager_time,
    navigation_delay,
    paper_navigation_delay,
    per_agent_navigation_delay,
    rate_summary,
    round_trips,
    stalled_foragers,
    t_conv,
)
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio.medium import CAUSES
from eventswarm.rundir.files import RunResult
from eventswarm.swarm.controlled import own_metrics
from eventswarm.swarm.env import SwarmEnv

__all__ = ["fault_free", "simulate"]

#: Progress callback: called with the simulated time reached.
Progress = Callable[[float], None]


def simulate(
    scenario: Scenario, seed: int = 0, progress: Progress | None = None, chunk: float = 10.0
) -> RunResult:
    """Run ``scenario`` with ``seed`` and return its result.

    A scenario with faults is run a second time without them (its twin,
    :func:`fault_free`), unless ``run.fault_twin`` is false: the
    ``faults.<i>.*`` measures compare the two trip logs
    (:func:`eventswarm.metrics.recovery.fault_metrics`). The twin is run after
    the run, from its own environment, and changes nothing of it.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (see :func:`eventswarm.config.scenario.load_scenario`).
    seed : int
        Seed of every random stream; the same scenario and seed give the same
        result, apart from ``sim.wall_s``.
    progress : callable, optional
        Called with the simulated time every ``chunk`` simulated seconds; while
        the twin runs, with T plus its simulated time (so up to 2T in all).
    chunk : float
        Simulated seconds between two progress calls.

    Returns
    -------
    RunResult

    Raises
    ------
    eventswarm.config.scenario.ScenarioError
        If ``scenario`` is not a :class:`Scenario` (a name or a path: load it
        with :func:`eventswarm.config.scenario.load_scenario`), or ``seed`` is
        not an integer from 0 to 2**63 − 1.
    """
    if not isinstance(scenario, Scenario):
        what = f"the {type(scenario).__name__} {scenario!r}"[:120]
        raise ScenarioError(
            f"simulate: expected a Scenario, got {what}; load a name or a file first: "
            "scenario, warnings = load_scenario(NAME_OR_PATH)"
        )
    seed = check_seed(seed)
    # Compiled kernels are loaded (or, once per install, compiled) before the clock starts.
    jit.warm_up()
    # One BLAS thread: numpy's dot product splits long vectors across
    # threads, and how it splits them changes the last bit of the social
    # entropy of a large swarm, which would then depend on the machine's
    # thread settings (a Dask worker's differ from a local process's).
    with _fewer_collections(), threadpool_limits(limits=1, user_api="blas"):
        return _simulate(scenario, seed, progress, chunk)


#: Allocations between two collections of the cyclic garbage collector's
#: youngest generation during a run (CPython's default is 700).
_GC_YOUNG = 50_000


@contextmanager
def _fewer_collections() -> Iterator[None]:
    """Let the cyclic garbage collector run less often, for the length of a run.

    A run allocates millions of short-lived objects, almost all freed by
    reference counting; at CPython's default threshold the collector still
    runs every few hundred allocations and keeps traversing the live state of
    the swarm (its processes, buffers and logs), a cost that grows with N
    (``analysis/outside_costs.py`` measures it). Cycles are still collected,
    only in larger batches.
    """
    old = gc.get_threshold()
    gc.set_threshold(_GC_YOUNG, *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


def _simulate(scenario: Scenario, seed: int, progress: Progress | None, chunk: float) -> RunResult:
    wall = time.perf_counter()
    world = _run_world(scenario, seed, progress, chunk, 0.0)
    result = _result(world, seed)
    trips = world.recorder.trips()
    del world  # the twin need not share memory with the finished run
    if scenario.faults:
        twin = None
        if scenario.run.fault_twin:
            horizon = scenario.run.duration
            twin = _run_world(fault_free(scenario), seed, progress, chunk, horizon).recorder.trips()
        result.metrics.update(fault_metrics(scenario.faults, trips, scenario.run.duration, twin))
        run = scenario.run
        result.metrics.update(twin_collapse(scenario.faults, twin, run.duration, run.rate_window))
    result.metrics["sim.wall_s"] = time.perf_counter() - wall
    return result


def fault_free(scenario: Scenario) -> Scenario:
    """Return ``scenario`` without its faults: the twin a fault run is measured against.

    Every fault draws from its own random stream and does nothing before its
    time, so with the same seed the twin is the same run up to the first fault.
    """
    return dataclasses.replace(scenario, faults=())


def _run_world(
    scenario: Scenario, seed: int, progress: Progress | None, chunk: float, offset: float
) -> SwarmEnv:
    """Build the run's environment, run it to T and close it; ``progress`` gets ``offset + t``."""
    world = SwarmEnv(scenario, seed)
    horizon = scenario.run.duration
    t = 0.0
    while t < horizon:
        t = min(horizon, t + chunk)
        world.run(until=t)
        if progress is not None:
            progress(offset + t)
    # SimPy stops before the events at the horizon: take the final sample and
    # snapshot explicitly, at T.
    rec = world.recorder
    if not rec.rows or rec.rows[-1]["t"] < horizon:
        rec.sample()
    if not rec.snapshot_t or rec.snapshot_t[-1] < horizon:
        rec.snapshot()
    world.finish()
    return world


def _weight_keys(sc: Scenario, weights: np.ndarray, shown: bool) -> dict[str, Any]:
    """Return the ``weights.*`` keys from the beacons' weights at T (``None`` for a controller whose beacons show none)."""
    a = sc.algorithm
    keys = weights_against_fixed_point(weights, a.rho, a.lam, a.r, sc.clock.tau)
    return keys if shown else dict.fromkeys(keys)


def _result(world: SwarmEnv, seed: int) -> RunResult:
    values = _values(world, seed)
    # The keys, and their order, are the metric table's (eventswarm.config.metric_keys).
    metrics = {key: values.pop(key) for key in METRIC_KEYS}
    if values:  # a value given without its row in the table
        raise RuntimeError(f"metrics without a row in config.metric_keys.METRICS: {sorted(values)}")
    # The controller's own measures, after the table's keys, each named policy.<name>.
    metrics.update(own_metrics(world.controller))
    robots, links = _tables(world)
    return RunResult(
        scenario=world.scenario,
        seed=int(seed),
        metrics=metrics,
        timeseries=pd.DataFrame(world.recorder.rows),
        trips=pd.DataFrame(world.recorder.trips()),
        snapshots=world.recorder.stacked_snapshots(),
        robots=robots,
        links=links,
        beacons=world.recorder.beacons(),
    )


def _trip_values(world: SwarmEnv) -> dict[str, Any]:
    """Return the keys measured from the trip log: t_conv, round trips, delays, rates, stalls."""
    sc = world.scenario
    horizon = sc.run.duration
    n = sc.swarm.n
    trips = world.recorder.trips()
    log = (trips["t"], trips["robot"], trips["from"], trips["to"])
    tc = t_conv(*log)
    starts, ends = forager_stints(*log, n)
    rate_final, rate_peak = rate_summary(
        trips["t"], trips["from"], trips["to"], horizon, sc.run.rate_window
    )
    if tc is not None:
        trips_n = round_trips(trips["t"], trips["from"], trips["to"], tc, horizon)
        f_time = forager_time(starts, ends, tc, horizon)
        delay = navigation_delay(n, tc, horizon, trips_n, f_time)
        paper = paper_navigation_delay(*log, n, tc, horizon)
        per_agent, per_agent_count = per_agent_navigation_delay(*log, n, tc, horizon)
    else:
        trips_n, delay, paper = 0.0, {"all": None, "foragers": None}, None
        per_agent, per_agent_count = None, 0
    return {
        "t_conv": tc,
        "round_trips": trips_n,
        "navigation_delay.all": delay["all"],
        "navigation_delay.foragers": delay["foragers"],
        "navigation_delay.paper": _finite_or_none(paper),
        "navigation_delay.per_agent": per_agent,
        "navigation_delay.per_agent_count": per_agent_count,
        "trips.rate_final": rate_final,
        "trips.rate_peak": rate_peak,
        "foragers.stalled": stalled_foragers(*log, horizon, sc.run.stall_window),
    }


def _values(world: SwarmEnv, seed: int) -> dict[str, Any]:
    """Return the value of every key of :data:`METRIC_KEYS` (in any order)."""
    sc = world.scenario
    states = world.states()
    length, polyline = world.arena.shortest_path()
    at_end = np.flatnonzero(states == BEACON)
    rec = world.recorder
    final = rec.rows[-1]
    counters = world.medium.counters()
    spurious = world.state.spurious()
    arrivals, paid, processed = world.state.rewards()
    ext = world.extensions
    # The compiled self-guided swarm counts its rewards; other controllers have none to count.
    rewarded = world.controller.compiled is not None
    return {
        "seed": int(seed),
        "seed_entropy": world.streams.entropy,
        "scenario": sc.name,
        "policy": sc.policy,
        "n": sc.swarm.n,
        "duration": sc.run.duration,
        **_trip_values(world),
        "lower_bound.path_length": length,
        "lower_bound.round_trip": world.arena.lower_bound_round_trip(sc.motion.v0),
        "beacons.final": int(np.count_nonzero(states == BEACON)),
        "beacons.spurious": sum(spurious),
        "beacons.spurious_channel": spurious[0],
        "beacons.spurious_motion": spurious[1],
        "beacons.spurious_other": spurious[2],
        "beacons.retired": 0 if ext is None else ext.retired,
        "beacons.rebeaconed": 0 if ext is None else ext.rebeaconed,
        "beacons.moved_distance": 0.0 if ext is None else ext.moved_distance,
        "beacons.path_distance": path_distance(
            world.motion.pos[at_end],
            world.arena.nest_center,
            polyline,
            world.arena.target_center,
        ),
        "beacons.idle_share": idle_share(rec.last_visit[at_end], rec.idle_start),
        "rewards.arrivals": arrivals if rewarded else None,
        "rewards.paid": paid if rewarded else None,
        "rewards.processed": processed if rewarded else None,
        **_weight_keys(sc, world.state.weights()[at_end], world.controller.shows_weights),
        "foragers.final": int(np.count_nonzero((states == F1) | (states == F2))),
        "entropy.final": final["entropy"],
        "entropy.final_normalised": _finite_or_none(final["entropy_normalised"]),
        **counters,
        "radio.delivery_ratio": (
            counters["radio.delivered"] / counters["radio.in_range"]
            if counters["radio.in_range"]
            else None
        ),
        "sim.cycles": world.cycles,
        "sim.wall_s": 0.0,
    }


def _tables(world: SwarmEnv) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """Return the per-robot counters and, with ``run.log_links``, the per-reception table."""
    medium = world.medium
    states = world.states()
    robots = pd.DataFrame(
        {"robot": np.arange(world.scenario.swarm.n), "state": states, "sent": medium.sent_by}
    )
    for k, cause in enumerate(CAUSES):
        robots[f"rx_{cause}"] = medium.heard_by[:, k]
    if not world.scenario.run.log_links:
        return robots, None
    table = medium.link_table()
    links = pd.DataFrame(
        {
            "t": table[:, 0],
            "sender": table[:, 1].astype(np.int64),
            "receiver": table[:, 2].astype(np.int64),
            "cause": pd.Categorical.from_codes(
                table[:, 3].astype(np.int64), categories=list(CAUSES)
            ),
        }
    )
    return robots, links


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)
