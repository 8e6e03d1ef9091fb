r"""What a fault cost a run, measured against its fault-free twin.

A run with faults is the same as the run of the same scenario and seed
without them up to the first fault (its faults draw from their own random
streams). That run, the *twin*, is what the swarm would have done; the
measures here compare the two trip logs.

Round trips are counted as the trip rate and ``round_trips`` count them:
half the forager switches F₁ ↔ F₂ (each is the end of one leg, 𝒮 → 𝒯 or
𝒯 → 𝒮). The *trip rate* over (a, b] is half the leg ends with a < t ≤ b,
divided by b − a.

For a fault at time t_f with window W and share q:

* the rate before is the trip rate over (t_f − W, t_f] (over (0, t_f] if
  t_f < W), the same in the run and its twin;
* the deficit is the round trips of the twin minus those of the run at
  t ≥ t_f. Before t_f the two logs are the same, so it is also the difference
  over the whole run; it is negative if the run did more;
* the trailing rate at t is the trip rate over (t − W, t]. Only windows
  wholly after the fault count, t ≥ t_f + W: a window that straddles the
  fault still holds pre-fault legs, the same in both logs. The run is *level*
  with its twin at t if its trailing rate is at or above q times the twin's;
  where the twin completes no leg in (t − W, t], the run is level (it cannot
  be behind). The recovery time is t_r − t_f for the first t_r ≥ t_f + W
  from which the run stays level until T, if it has done so for at least W
  by T; ``None`` otherwise (not level at T, or censored), so a run that ends
  below q times its twin's rate has not recovered;
* the level share is the share of the time in [t_f + W, T) at which the run
  is level: how much of the time after the fault it kept up, whatever the
  order.

For a target that moves at t_f, the recovery time is instead the time from
t_f to the first round trip to the new target: the first F₂ → F₁ switch after
t_f of a robot whose F₁ → F₂ switch also came after t_f
(:func:`eventswarm.metrics.trips.t_conv` of the log after t_f).

Everything here is a pure function of arrays; nothing knows of SimPy.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eventswarm.config.params import FaultParams
from eventswarm.metrics.trips import rate_summary, t_conv
from eventswarm.model.states import F1, F2

__all__ = [
    "deficit",
    "fault_metrics",
    "leg_times",
    "level_share",
    "rate_before",
    "recovery_time",
    "round_trips_from",
    "trip_rate",
    "twin_collapse",
]

#: A twin has collapsed when the trip rate of its last window is below this share of its peak.
COLLAPSE_SHARE = 0.5


def leg_times(
    times: ArrayLike, from_states: ArrayLike, to_states: ArrayLike
) -> NDArray[np.float64]:
    """Return the times of the forager switches F₁ ↔ F₂ of a trip log, sorted."""
    t = np.asarray(times, dtype=float)
    fs, ts = np.asarray(from_states), np.asarray(to_states)
    legs = ((fs == F1) & (ts == F2)) | ((fs == F2) & (ts == F1))
    return np.sort(t[legs])


def trip_rate(legs: ArrayLike, a: float, b: float) -> float:
    """Round trips per second over (a, b]: half the leg ends in it, divided by b − a."""
    t = np.asarray(legs, dtype=float)
    count = int(np.count_nonzero((t > a) & (t <= b)))
    return count / 2.0 / (b - a)


def rate_before(legs: ArrayLike, at: float, window: float) -> float | None:
    """Trip rate over (at − window, at], or over (0, at] if at < window; ``None`` if at = 0."""
    start = max(0.0, at - window)
    if at <= start:
        return None
    return trip_rate(legs, start, at)


def round_trips_from(legs: ArrayLike, at: float) -> float:
    """Round trips from ``at`` on: half the leg ends at t ≥ ``at``.

    The instant ``at`` itself is included: a fault acts at ``at`` before the
    robots' cycles of that instant, so a leg that ends then may already differ
    from the twin's.
    """
    t = np.asarray(legs, dtype=float)
    return int(np.count_nonzero(t >= at)) / 2.0


def deficit(legs: ArrayLike, twin: ArrayLike, at: float) -> float:
    """Round trips of the twin minus those of the run from ``at`` on (:func:`round_trips_from`).

    Parameters
    ----------
    legs, twin : array_like of float
        Leg end times of the run and of its fault-free twin (:func:`leg_times`).
    at : float
        Time of the fault [s].

    Returns
    -------
    float
        A multiple of 0.5; negative if the run did more round trips than its twin.
    """
    return round_trips_from(twin, at) - round_trips_from(legs, at)


def _window_counts(
    legs: NDArray[np.float64], window: float, t: NDArray[np.float64]
) -> NDArray[np.intp]:
    """Leg ends in (t − window, t] for each t, with the same ``legs + window`` as the breakpoints.

    A leg at t_k is in the window from t_k (inclusive) until t_k + window
    (exclusive). Comparing against the array ``legs + window`` itself, and not
    ``t − window`` against ``legs``, makes a breakpoint t = t_k + window drop
    leg k exactly, whatever the rounding of the sum.
    """
    return np.searchsorted(legs, t, side="right") - np.searchsorted(legs + window, t, side="right")


def _level_pieces(
    legs: ArrayLike, twin: ArrayLike, at: float, window: float, share: float, horizon: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Pieces [begin, end) of [at + window, horizon) on which being level is constant, and whether it is.

    Only trailing windows wholly after the fault, (t − window, t] with
    t ≥ at + window, are tested: a window that straddles the fault still holds
    pre-fault legs, the same in both logs. The window counts change only when a
    leg enters (t = t_k) or leaves (t = t_k + window), of either log, so being
    level is constant from one such breakpoint up to the next.
    """
    run = np.sort(np.asarray(legs, dtype=float))
    ref = np.sort(np.asarray(twin, dtype=float))
    first = at + window
    points = np.concatenate(([first], run, run + window, ref, ref + window))
    points = np.unique(points[(points >= first) & (points < horizon)])
    mine = _window_counts(run, window, points)
    theirs = _window_counts(ref, window, points)
    # Counts are integers: the margin only absorbs the rounding of share · count.
    level = mine + 1e-9 >= share * theirs
    return points, np.append(points[1:], horizon), level


def recovery_time(
    legs: ArrayLike, twin: ArrayLike, at: float, window: float, share: float, horizon: float
) -> float | None:
    """Time from ``at`` until the run's trailing trip rate is back, up to T, to ``share`` of its twin's.

    The trailing rate at t is the trip rate over (t − ``window``, t], tested
    only for windows wholly after the fault (t ≥ ``at`` + ``window``). The run
    is level at t if its trailing rate is at or above ``share`` times the
    twin's; a window in which the twin completes no leg counts as level. The
    result is t_r − ``at`` for the first t_r ≥ ``at`` + ``window`` from which
    the run stays level until ``horizon``, if that stretch lasts at least
    ``window``.

    Parameters
    ----------
    legs : array_like of float
        Leg end times of the run (:func:`leg_times`).
    twin : array_like of float
        Leg end times of its fault-free twin.
    at : float
        Time of the fault [s].
    window : float
        W, the length of the sliding window, and the shortest stretch that
        counts as recovered [s].
    share : float
        q, the share of the twin's trailing rate that counts as level.
    horizon : float
        End of the run, T [s].

    Returns
    -------
    float or None
        t_r − at [s], at least ``window``; ``None`` if the run is not level at
        T, or has been level for less than ``window`` by T (censored), or if
        no window wholly after the fault ends by T.

    Notes
    -----
    Being level is constant between breakpoints (:func:`_level_pieces`); t_r
    is the start of the last maximal level stretch, which must end at T.
    Complexity: O(m log m) for m legs.
    """
    begin, end, level = _level_pieces(legs, twin, at, window, share, horizon)
    if begin.size == 0 or not level[-1]:
        return None
    below = np.flatnonzero(~level)
    start = begin[below[-1] + 1] if below.size else begin[0]
    return float(start - at) if horizon >= start + window else None


def level_share(
    legs: ArrayLike, twin: ArrayLike, at: float, window: float, share: float, horizon: float
) -> float | None:
    """Share of the time t in [at + window, T) at which the run is level with its twin.

    The same test as :func:`recovery_time` (trailing windows wholly after the
    fault, at or above ``share`` of the twin's leg count), measured as a share
    of time rather than as a first time; ``None`` if at + window ≥ T.
    """
    begin, end, level = _level_pieces(legs, twin, at, window, share, horizon)
    if begin.size == 0:
        return None
    return float(np.sum((end - begin)[level]) / (horizon - begin[0]))


def fault_metrics(
    faults: Sequence[FaultParams],
    trips: Mapping[str, ArrayLike],
    horizon: float,
    twin: Mapping[str, ArrayLike] | None,
) -> dict[str, Any]:
    """Return the ``faults.<i>.*`` keys of ``metrics.json`` for the faults of a run.

    Parameters
    ----------
    faults : sequence of FaultParams
        The scenario's faults, in order (``<i>`` is the index).
    trips : mapping
        The trip log: arrays ``t``, ``robot``, ``from``, ``to``.
    horizon : float
        The run's duration T [s].
    twin : mapping or None
        The trip log of the same scenario and seed without any fault; ``None``
        if it was not run (``run.fault_twin = false``).

    Returns
    -------
    dict
        Per fault: ``kind``, ``at``, ``rate_before`` (round trips per second,
        or ``None``), ``deficit`` (round trips), ``deficit_share``,
        ``recovery_s`` (seconds), ``recovered`` (bool) and ``level_share``
        (:func:`level_share`; ``None`` for a ``move-target``, whose recovery is
        its first round trip). Without a twin, ``deficit``, ``deficit_share``,
        ``recovery_s``, ``recovered`` and ``level_share`` are ``None``, except
        for a ``move-target``, whose ``recovery_s`` and ``recovered`` need no
        twin.
    """
    t = np.asarray(trips["t"], dtype=float)
    fs, ts = np.asarray(trips["from"]), np.asarray(trips["to"])
    legs = leg_times(t, fs, ts)
    ref = None if twin is None else leg_times(twin["t"], twin["from"], twin["to"])
    out: dict[str, Any] = {}
    for i, f in enumerate(faults):
        lost: float | None = None
        share: float | None = None
        recovery: float | None = None
        recovered: bool | None = None
        kept: float | None = None
        if ref is not None:
            lost = deficit(legs, ref, f.at)
            expected = round_trips_from(ref, f.at)
            share = lost / expected if expected > 0 else None
        if f.kind == "move-target":
            after = t > f.at
            first = t_conv(t[after], np.asarray(trips["robot"])[after], fs[after], ts[after])
            recovery = None if first is None else first - f.at
            recovered = recovery is not None
        elif ref is not None:
            recovery = recovery_time(legs, ref, f.at, f.window, f.recover, horizon)
            recovered = recovery is not None
            kept = level_share(legs, ref, f.at, f.window, f.recover, horizon)
        out[f"faults.{i}.kind"] = f.kind
        out[f"faults.{i}.at"] = f.at
        out[f"faults.{i}.rate_before"] = rate_before(legs, f.at, f.window)
        out[f"faults.{i}.deficit"] = lost
        out[f"faults.{i}.deficit_share"] = share
        out[f"faults.{i}.recovery_s"] = recovery
        out[f"faults.{i}.recovered"] = recovered
        out[f"faults.{i}.level_share"] = kept
    return out


def twin_collapse(
    faults: Sequence[FaultParams],
    twin: Mapping[str, ArrayLike] | None,
    horizon: float,
    window: float,
) -> dict[str, bool | None]:
    """Return ``faults.<i>.twin_collapsed``: whether the fault-free twin itself lost its path.

    The twin has collapsed when its trip rate in the last window of
    ``window`` seconds before T is below :data:`COLLAPSE_SHARE` of the largest
    rate of its windows (:func:`eventswarm.metrics.trips.rate_summary`). A run
    compared with a collapsed twin may then do as well as, or better than, its
    twin for reasons that have nothing to do with its fault. ``None`` for
    every fault when the twin was not run.
    """
    collapsed: bool | None = None
    if twin is not None:
        final, peak = rate_summary(twin["t"], twin["from"], twin["to"], horizon, window)
        collapsed = bool(final < COLLAPSE_SHARE * peak)
    return {f"faults.{i}.twin_collapsed": collapsed for i in range(len(faults))}
