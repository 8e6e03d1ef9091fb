"""What a run records: the trip log, the beacon record, a time series and snapshots.

The recorder holds facts, not formulas: state switches as they happen, every
change of the beacon set with its position, periodic samples of counts and of
the foragers' social entropy, periodic copies of the swarm state, and, over
the last ``run.idle_window`` seconds, the last time a forager was within
range δ of each beacon. Metrics are computed from these by
:mod:`eventswarm.metrics.trips` after the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Mapping
from typing import Any

import numpy as np
import pandas as pd
import simpy
from scipy.spatial import cKDTree

from eventswarm.config.params import Scenario
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import RunState
from eventswarm.core.streams import Streams
from eventswarm.metrics import entropy
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio.medium import Medium
from eventswarm.space.arena import Arena
from eventswarm.space.motion import Motion

__all__ = ["BEACON_KINDS", "Recorder"]

#: Kinds of change of the beacon set, in the order of their codes in the
#: beacon record: a robot becomes a beacon, a beacon moves, a beacon goes
#: back to foraging, a beacon fails.
BEACON_KINDS = ("created", "moved", "retired", "killed")

#: Forager counts up to which the entropy normaliser is computed exactly.
_EXACT_MAX = 1000
#: Ratio of two neighbouring counts of the interpolation grid above it.
_GRID_STEP = 1.25


class Recorder:
    """Collects the trip log, samples and snapshots of one run.

    Parameters
    ----------
    env : simpy.Environment
        The run's environment; the recorder starts its sampling process in it.
    scenario : Scenario
        What is run (sampling intervals, body size, entropy samples).
    arena : Arena
        The arena (the entropy normaliser samples its free space).
    streams : Streams
        The run's random streams (``entropy/<n>`` for the normaliser).
    state : RunState
        The run's arrays (states, weights, guide vectors, spurious counters).
    motion : Motion
        The bodies (positions and headings).
    medium : Medium
        The channel (its counters).
    """

    def __init__(
        self,
        env: simpy.Environment,
        scenario: Scenario,
        arena: Arena,
        streams: Streams,
        state: RunState,
        motion: Motion,
        medium: Medium,
    ) -> None:
        self.env = env
        self.scenario = scenario
        self.arena = arena
        self.streams = streams
        self.state = state
        self.motion = motion
        self.medium = medium
        self.trip_t: list[float] = []
        self.trip_robot: list[int] = []
        self.trip_from: list[int] = []
        self.trip_to: list[int] = []
        self.forager_switches = 0
        self.beacon_t: list[float] = []
        self.beacon_robot: list[int] = []
        self.beacon_kind: list[int] = []
        self.beacon_xy: list[tuple[float, float]] = []
        self.rows: list[dict[str, Any]] = []
        #: The controller's own columns of a sample (``policy.<name>``), or None.
        self.series: Callable[[], Mapping[str, float]] | None = None
        self.snapshots: list[dict[str, np.ndarray]] = []
        self.snapshot_t: list[float] = []
        self._norm: dict[int, float] = {}
        self.h_min = scenario.motion.diameter
        run = scenario.run
        #: Start T − W of the window of ``beacons.idle_share`` [s].
        self.idle_start = max(0.0, run.duration - run.idle_window)
        #: Per robot, the last look in the window (one every clock.tau) at
        #: which it was a beacon with a forager within δ (−∞: none).
        self.last_visit = np.full(scenario.swarm.n, -np.inf)
        env.process(self._run())
        env.process(self._watch())

    def switch(self, t: float, i: int, old: int, new: int) -> None:
        """Log a change of state of robot ``i`` (releases included, from ``INACTIVE``)."""
        self.trip_t.append(t)
        self.trip_robot.append(i)
        self.trip_from.append(old)
        self.trip_to.append(new)
        if (old, new) in ((F1, F2), (F2, F1)):
            self.forager_switches += 1
        if new == BEACON:
            x, y = self.motion.pos[i].tolist()
            self.beacon_event(t, i, "created", x, y)

    def beacon_event(self, t: float, i: int, kind: str, x: float, y: float) -> None:
        """Log a change of beacon ``i`` at time ``t``, with its position (x, y).

        Parameters
        ----------
        t : float
            Time of the change [s].
        i : int
            Robot id.
        kind : str
            One of :data:`BEACON_KINDS`: ``"created"`` (a robot became a
            beacon), ``"moved"`` (a moving beacon, at each of its cycles at
            which its position differs from its last logged one),
            ``"retired"`` (it turned back into a forager) or ``"killed"`` (a
            fault stopped it).
        x, y : float
            Its position then [m].
        """
        self.beacon_t.append(t)
        self.beacon_robot.append(i)
        self.beacon_kind.append(BEACON_KINDS.index(kind))
        self.beacon_xy.append((x, y))

    def beacons(self) -> pd.DataFrame:
        """Return the beacon record: columns ``t``, ``robot``, ``kind`` (categorical), ``x``, ``y``."""
        xy = np.asarray(self.beacon_xy, dtype=float).reshape(-1, 2)
        return pd.DataFrame(
            {
                "t": np.asarray(self.beacon_t, dtype=float),
                "robot": np.asarray(self.beacon_robot, dtype=np.int64),
                "kind": pd.Categorical.from_codes(self.beacon_kind, categories=list(BEACON_KINDS)),
                "x": xy[:, 0],
                "y": xy[:, 1],
            }
        )

    def trips(self) -> dict[str, np.ndarray]:
        """Return the trip log as arrays ``t``, ``robot``, ``from``, ``to``."""
        return {
            "t": np.asarray(self.trip_t, dtype=float),
            "robot": np.asarray(self.trip_robot, dtype=np.int64),
            "from": np.asarray(self.trip_from, dtype=np.int64),
            "to": np.asarray(self.trip_to, dtype=np.int64),
        }

    def _run(self) -> Generator[simpy.Event, None, None]:
        run = self.scenario.run
        k_sample = k_snap = 0
        while True:
            t_sample, t_snap = k_sample * run.sample_every, k_snap * run.snapshot_every
            t = min(t_sample, t_snap)
            yield self.env.timeout(t - self.env.now)
            if t == t_sample:
                self.sample()
                k_sample += 1
            if t == t_snap:
                self.snapshot()
                k_snap += 1

    def _watch(self) -> Generator[simpy.Event, None, None]:
        """Look, every τ in [T − W, T), for foragers within δ of each beacon.

        Once per τ is the rate at which a forager broadcasts, so a forager that
        stays within δ of a beacon for a cycle is seen. Looking at every motion
        step instead would cost a range query per step, a third of the run's
        time for N = 3000 and W = 30 s of a 100-s run.
        """
        dt = self.scenario.clock.tau
        k = math.ceil(self.idle_start / dt - SLACK)
        while k * dt < self.scenario.run.duration:
            yield self.env.timeout(max(0.0, k * dt - self.env.now))
            self.visit()
            k += 1

    def visit(self) -> None:
        """Mark the beacons that have a forager within δ now (positions of the last motion step)."""
        role = self.state.role
        beacons = np.flatnonzero(role == BEACON)
        foragers = np.flatnonzero((role == F1) | (role == F2))
        if beacons.size == 0 or foragers.size == 0:
            return
        pos = self.motion.pos
        near = cKDTree(pos[foragers]).query_ball_point(
            pos[beacons], r=self.scenario.radio.range, return_length=True
        )
        self.last_visit[beacons[near > 0]] = self.env.now

    def normaliser(self, n: int) -> float:
        """Mean social entropy of ``n`` uniformly random points in free space (cached per n).

        Up to ``_EXACT_MAX`` foragers it is computed for ``n`` itself. Above,
        the forager count changes at almost every sample of a large swarm, so
        it is interpolated between counts on a grid 25 % apart, linearly in
        log(value) against log(n): the normaliser of a fixed arena falls
        almost as a power of ``n``, so the interpolation error is several
        times below the spread of the mean of its ``run.entropy_samples``
        layouts (both measured by ``analysis/normaliser_grid.py``, in
        ``docs/performance.md``), while the recorder computes about ten grid
        counts per tenfold growth of the swarm.
        """
        if n <= _EXACT_MAX:
            return self._exact_normaliser(n)
        k = math.log(n / _EXACT_MAX) / math.log(_GRID_STEP)
        lo = round(_EXACT_MAX * _GRID_STEP ** math.floor(k))
        hi = round(_EXACT_MAX * _GRID_STEP ** math.ceil(k))
        if hi <= lo:
            return self._exact_normaliser(lo)
        s_lo, s_hi = self._exact_normaliser(lo), self._exact_normaliser(hi)
        f = math.log(n / lo) / math.log(hi / lo)
        if s_lo <= 0.0 or s_hi <= 0.0:
            return (1.0 - f) * s_lo + f * s_hi
        return math.exp((1.0 - f) * math.log(s_lo) + f * math.log(s_hi))

    def _exact_normaliser(self, n: int) -> float:
        if n not in self._norm:
            # One stream per n: the value for n does not depend on which
            # counts were sampled before it.
            arena, rng = self.arena, self.streams.generator(f"entropy/{n}")
            self._norm[n] = entropy.entropy_normaliser(
                lambda m: arena.sample_free(rng, m),
                n,
                self.scenario.run.entropy_samples,
                self.h_min,
            )
        return self._norm[n]

    def sample(self) -> None:
        """Append one row of the time series at the current time."""
        states = self.state.states()
        foragers = (states == F1) | (states == F2)
        pts = self.motion.pos[foragers]
        h = entropy.social_entropy(pts, self.h_min) if pts.shape[0] > 1 else 0.0
        norm = self.normaliser(pts.shape[0]) if pts.shape[0] > 1 else 0.0
        channel, motion, other = self.state.spurious()
        row: dict[str, Any] = {
            "t": float(self.env.now),
            "released": int(np.count_nonzero(states >= 0)),
            "beacons": int(np.count_nonzero(states == BEACON)),
            "foragers_f1": int(np.count_nonzero(states == F1)),
            "foragers_f2": int(np.count_nonzero(states == F2)),
            "round_trips": self.forager_switches / 2.0,
            "entropy": h,
            "entropy_normalised": h / norm if norm > 0.0 else float("nan"),
            "beacons_spurious": channel + motion + other,
            "beacons_spurious_channel": channel,
            "beacons_spurious_motion": motion,
            "beacons_spurious_other": other,
        }
        row.update(self.medium.counters())
        if self.series is not None:
            row.update(self.series())
        self.rows.append(row)

    def snapshot(self) -> None:
        """Keep a copy of positions, states, weights and guide vectors."""
        self.snapshot_t.append(float(self.env.now))
        self.snapshots.append(
            {
                "pos": self.motion.pos.copy(),
                "heading": self.motion.heading.copy(),
                "state": self.state.states(),
                "weights": self.state.weights(),
                "guides": self.state.guides(),
            }
        )

    def stacked_snapshots(self) -> dict[str, np.ndarray]:
        """Snapshots stacked along a leading time axis, plus their times ``t``."""
        out = {"t": np.asarray(self.snapshot_t, dtype=float)}
        if self.snapshots:
            for key in self.snapshots[0]:
                out[key] = np.stack([s[key] for s in self.snapshots])
        return out
