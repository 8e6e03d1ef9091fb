r"""How fast the swarm recovers from a fault, measured on its trip log.

The *trip rate* over a window (a, b] is the number of round trips completed
in it per second: half the number of forager switches F₁ ↔ F₂ (each is the
end of one leg, 𝒮 → 𝒯 or 𝒯 → 𝒮) with a < t ≤ b, divided by b − a.

For a fault at time t_f with window W and share q:

* the rate before is the trip rate over (t_f − W, t_f] (over (0, t_f] if
  t_f < W);
* the trailing rate at t is the trip rate over (t − W, t];
* the recovery time is 0 if the trailing rate stays at or above q times the
  rate before in every window wholly after the fault (t ≥ t_f + W) until the
  end of the run. Otherwise it drops below that level at some first
  t_d ≥ t_f + W, and the recovery time is t_r − t_f for the first t_r > t_d
  at which it is back at or above it; ``None`` if it is not back by the end
  of the run, or if the rate before is 0.

For a target that moves at t_f, the recovery time is instead the time from
t_f to the first round trip to the new target: the first F₂ → F₁ switch after
t_f of a robot whose F₁ → F₂ switch also came after t_f
(:func:`eventswarm.metrics.trips.t_conv` of the log after t_f).

Everything here is a pure function of arrays; nothing knows of SimPy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eventswarm.config.params import FaultParams
from eventswarm.metrics import trips as metrics
from eventswarm.model.states import F1, F2

__all__ = ["fault_metrics", "leg_times", "rate_before", "recovery_time", "trip_rate"]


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


def recovery_time(
    legs: ArrayLike, at: float, window: float, share: float, level: float | None, horizon: float
) -> float | None:
    """Time from ``at`` until the trailing trip rate, having dropped, is back to ``share · level``.

    The trailing rate at t is the trip rate over (t − window, t]. The drop is
    looked for in windows wholly after the fault (t ≥ ``at + window``), so that
    trips under way at the fault, and the noise of a window that still holds
    them, do not count as a drop or a recovery. If the trailing rate stays at
    or above ``share · level`` from ``at + window`` to ``horizon``, the fault
    did not lower it and the result is 0. Otherwise let t_d be the first such
    time at which it is below; the result is t_r − ``at`` for the first
    t_r > t_d at which it is at or above ``share · level`` again.

    Parameters
    ----------
    legs : array_like of float
        Sorted leg end times (:func:`leg_times`).
    at : float
        Time of the fault [s].
    window : float
        W, the length of the sliding window [s].
    share : float
        q, the share of ``level`` that counts as recovered.
    level : float or None
        The trip rate before the fault (round trips per second).
    horizon : float
        End of the run [s].

    Returns
    -------
    float or None
        t_r − at [s]; ``None`` if the rate drops and is not back by
        ``horizon``, if ``at + window`` is after ``horizon``, or if ``level``
        is ``None`` or 0.

    Notes
    -----
    The count of legs in (t − W, t] falls only at t = t_k + W (a leg leaves)
    and rises only at t = t_k (a leg enters), so t_d is ``at + W`` or one of
    the first, and t_r one of the second. Complexity: O(m log m) for m legs.
    """
    if level is None or level <= 0.0:
        return None
    t = np.asarray(legs, dtype=float)
    # Leg counts are integers: the smallest count at the recovered rate.
    need = math.ceil(share * level * 2.0 * window - 1e-9)

    def count(ends: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.searchsorted(t, ends, side="right") - np.searchsorted(
            t, ends - window, side="right"
        )

    first = at + window
    if first > horizon:
        return None
    falls = np.concatenate(([first], t[(t > at) & (t + window <= horizon)] + window))
    low = np.flatnonzero(count(falls) < need)
    if low.size == 0:
        return 0.0
    dip = falls[low[0]]
    rises = t[(t > dip) & (t <= horizon)]
    back = np.flatnonzero(count(rises) >= need)
    return float(rises[back[0]] - at) if back.size else None


def fault_metrics(
    faults: Sequence[FaultParams], trips: Mapping[str, ArrayLike], horizon: float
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

    Returns
    -------
    dict
        ``faults.<i>.kind``, ``faults.<i>.at``, ``faults.<i>.rate_before``
        (round trips per second, or ``None``) and ``faults.<i>.recovery_s``
        (seconds, or ``None``).
    """
    t = np.asarray(trips["t"], dtype=float)
    fs, ts = np.asarray(trips["from"]), np.asarray(trips["to"])
    legs = leg_times(t, fs, ts)
    out: dict[str, Any] = {}
    for i, f in enumerate(faults):
        level = rate_before(legs, f.at, f.window)
        if f.kind == "move-target":
            after = t > f.at
            first = metrics.t_conv(
                t[after], np.asarray(trips["robot"])[after], fs[after], ts[after]
            )
            recovery = None if first is None else first - f.at
        else:
            recovery = recovery_time(legs, f.at, f.window, f.recover, level, horizon)
        out[f"faults.{i}.kind"] = f.kind
        out[f"faults.{i}.at"] = f.at
        out[f"faults.{i}.rate_before"] = level
        out[f"faults.{i}.recovery_s"] = recovery
    return out
