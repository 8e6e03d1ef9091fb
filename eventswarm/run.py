"""Running one simulation, its result, and the run directory on disk.

:func:`simulate` runs a scenario with a seed and returns a :class:`RunResult`;
:func:`write_run` stores it as a run directory and :func:`read_run` reads one
back. The files of a run directory, and the keys of ``metrics.json``, are a
stable contract documented in ``docs/outputs.md``:

``config.toml``
    the resolved scenario, every key explicit, and the run's ``seed``;
``metrics.json``
    flat, dotted keys (see :data:`METRIC_KEYS`);
``timeseries.parquet``
    one row per ``run.sample_every`` seconds;
``trips.parquet``
    every change of state (releases included);
``snapshots.npz``
    positions, headings, states, weights and guide vectors every
    ``run.snapshot_every`` seconds;
``beacons.parquet``
    every change of the beacon set and every move of a beacon (time, robot,
    kind, position);
``links.parquet``
    with ``run.log_links``: one row per reception (time, sender, receiver, cause);
``final.png``
    the swarm at the end of the run;
``manifest.json``
    written last: the size and SHA-256 of every other file (:mod:`eventswarm.rundir`).
"""

from __future__ import annotations

import dataclasses
import gc
import json
import math
import os
import secrets
import shutil
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import (
    ScenarioError,
    check_seed,
    dump_scenario,
    load_scenario,
    scenario_to_dict,
)
from eventswarm.core import jit
from eventswarm.metrics import beacons as beacon_metrics
from eventswarm.metrics import trips as metrics
from eventswarm.metrics.recovery import fault_metrics, twin_collapse
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio.medium import CAUSES
from eventswarm.rundir import (
    RunDirError,
    check_target,
    is_replaceable,
    problem,
    remove_leftovers,
    run_identity,
    swap_in,
    temp_path,
    write_manifest,
)
from eventswarm.swarm.env import SwarmEnv
from eventswarm.swarm.policies import COMPILED

__all__ = [
    "METRIC_KEYS",
    "PictureWarning",
    "RunResult",
    "fault_free",
    "read_run",
    "simulate",
    "write_run",
]

#: Keys always present in ``metrics.json``.
METRIC_KEYS = (
    "seed",
    "seed_entropy",
    "scenario",
    "policy",
    "n",
    "duration",
    "t_conv",
    "round_trips",
    "navigation_delay.all",
    "navigation_delay.foragers",
    "navigation_delay.paper",
    "navigation_delay.per_agent",
    "navigation_delay.per_agent_count",
    "lower_bound.path_length",
    "lower_bound.round_trip",
    "beacons.final",
    "beacons.spurious",
    "beacons.spurious_channel",
    "beacons.spurious_motion",
    "beacons.spurious_other",
    "beacons.retired",
    "beacons.rebeaconed",
    "beacons.moved_distance",
    "beacons.path_distance",
    "beacons.idle_share",
    "rewards.arrivals",
    "rewards.paid",
    "trips.rate_final",
    "trips.rate_peak",
    "rewards.processed",
    "weights.fixed_point",
    "weights.time_constant_s",
    "weights.max_over_fixed_point",
    "foragers.final",
    "foragers.stalled",
    "entropy.final",
    "entropy.final_normalised",
    "radio.sent",
    "radio.in_range",
    *(f"radio.{c}" for c in CAUSES),
    "radio.delivery_ratio",
    "radio.backoffs",
    "radio.csma_dropped",
    "sim.cycles",
    "sim.wall_s",
)

#: Progress callback: called with the simulated time reached.
Progress = Callable[[float], None]


@dataclass
class RunResult:
    """Everything one run produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario run.
    seed : int
        Its seed.
    metrics : dict
        The content of ``metrics.json``.
    timeseries : pandas.DataFrame
        One row per sample.
    trips : pandas.DataFrame
        The trip log: columns ``t``, ``robot``, ``from``, ``to``.
    snapshots : dict of ndarray
        Stacked snapshots and their times ``t``.
    robots : pandas.DataFrame
        Per-robot counters (packets sent, receptions by outcome, final state).
    links : pandas.DataFrame or None
        Per-reception table when ``run.log_links`` is on.
    beacons : pandas.DataFrame or None
        The beacon record: columns ``t``, ``robot``, ``kind``, ``x``, ``y``
        (``None`` for run directories written before it existed).
    """

    scenario: Scenario
    seed: int
    metrics: dict[str, Any]
    timeseries: pd.DataFrame
    trips: pd.DataFrame
    snapshots: dict[str, np.ndarray]
    robots: pd.DataFrame
    links: pd.DataFrame | None = None
    beacons: pd.DataFrame | None = None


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


def _weight_keys(sc: Scenario, weights: np.ndarray, rewarded: bool) -> dict[str, Any]:
    """Return the ``weights.*`` keys from the beacons' weights at T (``None`` without weights)."""
    a = sc.algorithm
    keys = beacon_metrics.weights_against_fixed_point(weights, a.rho, a.lam, a.r, sc.clock.tau)
    return keys if rewarded else dict.fromkeys(keys)


def _result(world: SwarmEnv, seed: int) -> RunResult:
    sc = world.scenario
    horizon = sc.run.duration
    trips = world.recorder.trips()
    tc = metrics.t_conv(trips["t"], trips["robot"], trips["from"], trips["to"])
    states = world.states()
    n = sc.swarm.n

    starts, ends = metrics.forager_stints(trips["t"], trips["robot"], trips["from"], trips["to"], n)
    log = (trips["t"], trips["robot"], trips["from"], trips["to"])
    rate_final, rate_peak = metrics.rate_summary(
        trips["t"], trips["from"], trips["to"], horizon, sc.run.rate_window
    )
    if tc is not None:
        trips_n = metrics.round_trips(trips["t"], trips["from"], trips["to"], tc, horizon)
        f_time = metrics.forager_time(starts, ends, tc, horizon)
        delay = metrics.navigation_delay(n, tc, horizon, trips_n, f_time)
        paper = metrics.paper_navigation_delay(*log, n, tc, horizon)
        per_agent, per_agent_count = metrics.per_agent_navigation_delay(*log, n, tc, horizon)
    else:
        trips_n, delay, paper = 0.0, {"all": None, "foragers": None}, None
        per_agent, per_agent_count = None, 0

    length, polyline = world.arena.shortest_path()
    at_end = np.flatnonzero(states == BEACON)
    rec = world.recorder
    final = world.recorder.rows[-1]
    counters = world.medium.counters()
    spurious = world.state.spurious()
    arrivals, paid, processed = world.state.rewards()
    # Only the self-guided swarm rewards arrivals; other policies have none to count.
    rewarded = sc.policy in COMPILED
    m: dict[str, Any] = {
        "seed": int(seed),
        "seed_entropy": world.streams.entropy,
        "scenario": sc.name,
        "policy": sc.policy,
        "n": n,
        "duration": horizon,
        "t_conv": tc,
        "round_trips": trips_n,
        "navigation_delay.all": delay["all"],
        "navigation_delay.foragers": delay["foragers"],
        "navigation_delay.paper": _finite_or_none(paper),
        "navigation_delay.per_agent": per_agent,
        "navigation_delay.per_agent_count": per_agent_count,
        "lower_bound.path_length": length,
        "lower_bound.round_trip": world.arena.lower_bound_round_trip(sc.motion.v0),
        "beacons.final": int(np.count_nonzero(states == BEACON)),
        "beacons.spurious": sum(spurious),
        "beacons.spurious_channel": spurious[0],
        "beacons.spurious_motion": spurious[1],
        "beacons.spurious_other": spurious[2],
        "beacons.retired": 0 if world.extensions is None else world.extensions.retired,
        "beacons.rebeaconed": 0 if world.extensions is None else world.extensions.rebeaconed,
        "beacons.moved_distance": 0.0
        if world.extensions is None
        else world.extensions.moved_distance,
        "beacons.path_distance": beacon_metrics.path_distance(
            world.motion.pos[at_end],
            world.arena.nest_center,
            polyline,
            world.arena.target_center,
        ),
        "beacons.idle_share": beacon_metrics.idle_share(rec.last_visit[at_end], rec.idle_start),
        "rewards.arrivals": arrivals if rewarded else None,
        "rewards.paid": paid if rewarded else None,
        "trips.rate_final": rate_final,
        "trips.rate_peak": rate_peak,
        "rewards.processed": processed if rewarded else None,
        **_weight_keys(sc, world.state.weights()[at_end], rewarded),
        "foragers.final": int(np.count_nonzero((states == F1) | (states == F2))),
        "foragers.stalled": metrics.stalled_foragers(*log, horizon, sc.run.stall_window),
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
    medium = world.medium
    robots = pd.DataFrame({"robot": np.arange(n), "state": states, "sent": medium.sent_by})
    for k, cause in enumerate(CAUSES):
        robots[f"rx_{cause}"] = medium.heard_by[:, k]
    links = None
    if sc.run.log_links:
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
    return RunResult(
        scenario=sc,
        seed=int(seed),
        metrics=m,
        timeseries=pd.DataFrame(world.recorder.rows),
        trips=pd.DataFrame(trips),
        snapshots=world.recorder.stacked_snapshots(),
        robots=robots,
        links=links,
        beacons=world.recorder.beacons(),
    )


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def write_run(
    result: RunResult, out: str | Path, picture: bool = True, snapshots: bool = True
) -> Path:
    """Write ``result`` as a run directory ``out`` (created if needed) and return its path.

    ``picture`` and ``snapshots`` write ``final.png`` and ``snapshots.npz``;
    sweeps leave both out by default to keep thousands of runs small. The
    directory is written under a temporary name beside ``out``, ends with
    ``manifest.json`` (which names the run: scenario, its digest, seed), and
    replaces ``out`` whole: an earlier run directory there is removed only
    once this one is complete, and none of its files survive. Only a run
    directory this package wrote is ever replaced
    (:func:`eventswarm.rundir.is_replaceable`); temporary directories that
    killed writers left beside ``out`` are removed.

    Raises
    ------
    eventswarm.rundir.RunDirError
        If ``out`` exists and is not a run directory this package wrote, or
        cannot be written. Should such a directory appear at ``out`` while the
        run is written, the run is kept beside it, and the message says where.
    """
    # Written whole beside its final place, then swapped in: the directory holds
    # this run and nothing of an earlier one (see eventswarm.rundir).
    final = check_target(out)
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(final.parent)  # of writers killed before they were done
    tmp = temp_path(final)
    tmp.mkdir()
    try:
        _write_files(result, tmp, picture, snapshots)
        write_manifest(tmp, run_identity(scenario_to_dict(result.scenario), result.seed))
        try:
            swap_in(tmp, final, replaceable=is_replaceable)
        except RunDirError as exc:
            # Known only now (something appeared at ``out``): the run is kept beside it.
            kept = final.with_name(f"{final.name}-{secrets.token_hex(4)}")
            os.rename(tmp, kept)
            raise RunDirError(f"{exc}; the run was written to {kept} instead") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def _write_files(result: RunResult, out: Path, picture: bool, snapshots: bool) -> None:
    dump_scenario(result.scenario, out / "config.toml", seed=result.seed)
    with open(out / "metrics.json", "w", encoding="utf-8") as fh:
        json.dump(result.metrics, fh, indent=2, sort_keys=True)
        fh.write("\n")
    result.timeseries.to_parquet(out / "timeseries.parquet", index=False)
    result.trips.to_parquet(out / "trips.parquet", index=False)
    result.robots.to_parquet(out / "robots.parquet", index=False)
    if result.links is not None:
        result.links.to_parquet(out / "links.parquet", index=False)
    if result.beacons is not None:
        result.beacons.to_parquet(out / "beacons.parquet", index=False)
    if snapshots:
        np.savez_compressed(out / "snapshots.npz", **result.snapshots)  # type: ignore[arg-type]
    if picture:
        _draw_final(result, out / "final.png")


class PictureWarning(UserWarning):
    """``final.png`` could not be drawn; the run directory holds everything else."""


def _draw_final(result: RunResult, path: Path) -> None:
    """Draw ``final.png``, best effort: a picture that fails never loses the run."""
    from eventswarm.figures.state import plot_state

    try:
        plot_state(result.scenario, result.snapshots, -1, path, seed=result.seed)
    except Exception as exc:  # any drawing failure: the data are written, the picture is not
        path.unlink(missing_ok=True)
        warnings.warn(
            PictureWarning(
                f"final.png not drawn ({type(exc).__name__}: {' '.join(str(exc).split())}); "
                "the run directory holds everything else"
            ),
            stacklevel=2,
        )


def read_run(path: str | Path) -> RunResult:
    """Read a run directory written by :func:`write_run` (``eventswarm run``, or a sweep's run).

    ``snapshots`` is empty for a run directory written without ``snapshots.npz``
    (a sweep's run without ``--snapshots``).

    Raises
    ------
    eventswarm.rundir.RunDirError
        If ``path`` is not a complete run directory (no such directory, or
        :func:`eventswarm.rundir.problem` says what is wrong: a sweep's failed run has no results).
    """
    path = Path(path)
    if not path.is_dir():
        raise RunDirError(f"{path}: no such run directory")
    if (why := problem(path)) is not None:
        raise RunDirError(f"{path} is not a complete run directory: {why}")
    for name in ("config.toml", "metrics.json", "timeseries.parquet"):
        if not (path / name).is_file():  # a sweep's failed run: complete, without results
            raise RunDirError(f"{path}: not a run directory with results (no {name})")
    scenario, _ = load_scenario(path / "config.toml")
    with open(path / "metrics.json", encoding="utf-8") as fh:
        m = json.load(fh)
    snaps: dict[str, np.ndarray] = {}
    if (path / "snapshots.npz").is_file():
        with np.load(path / "snapshots.npz") as npz:
            snaps = {k: npz[k] for k in npz.files}
    links_path = path / "links.parquet"
    beacons_path = path / "beacons.parquet"
    return RunResult(
        scenario=scenario,
        seed=int(m["seed"]),
        metrics=m,
        timeseries=pd.read_parquet(path / "timeseries.parquet"),
        trips=pd.read_parquet(path / "trips.parquet"),
        snapshots=snaps,
        robots=pd.read_parquet(path / "robots.parquet"),
        links=pd.read_parquet(links_path) if links_path.exists() else None,
        beacons=pd.read_parquet(beacons_path) if beacons_path.exists() else None,
    )
