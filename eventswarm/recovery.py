r"""How fast the swarm recovers from a fault, measured on its trip log.

The *trip rate* over a window (a, b] is the number of round trips completed
in it per second: half the number of forager switches F₁ ↔ F₂ (each is the
end of one leg, 𝒮 → 𝒯 or 𝒯 → 𝒮) with a < t ≤ b, divided by b − a.

For a fault at time t_f with window W and share q:

* the rate before is the trip rate over (t_f − W, t_f] (over (0, t_f] if
  t_f < W);
* the recovery time is the smallest d ≥ 0 such that the trip rate over
  (t_f + d, t_f + d + W] is at least q times the rate before, with the window
  inside the run; ``None`` if there is none, or if the rate before is 0.
  A fault that does not lower the rate thus recovers in d = 0.

For a target that moves at t_f, the recovery time is instead the time from
t_f to the first round trip to the new target: the first F₂ → F₁ switch after
t_f of a robot whose F₁ → F₂ switch also came after t_f
(:func:`eventswarm.metrics.t_conv` of the log after t_f).

Everything here is a pure function of arrays; nothing knows of SimPy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import metrics
from .params import FaultParams
from .states import F1, F2

__all__ = ["fault_metrics", "leg_times", "rate_before", "recovery_time", "trip_rate"]


def leg_times(times: ArrayLike, from_states: ArrayLike, to_states: ArrayLike) -> NDArray[np.float64]:
    """Return the times of the forager switches F₁ ↔ F₂ of a trip log, sorted."""
    t = np.asarray(times, dtype=float)
    fs, ts = np.asarray(from_states), np.asarray(to_states)
    legs = ((fs == F1) & (ts == F2)) | ((fs == F2) & (ts == F1))
    return np.sort(t[legs])


def trip_rate(legs: ArrayLike, a: float, b: float) -> float:
    """Round trips per second over (a, b]: half the leg ends in it, divided by b − a."""
    t = np.asarray(legs, dtype=float)
    count = np.count_nonzero((t > a) & (t <= b))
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
    """Smallest d ≥ 0 with the trip rate over (at + d, at + d + window] ≥ share · level.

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
        End of the run: windows must end by then.

    Returns
    -------
    float or None
        d [s], or ``None`` if no complete window reaches the level, or if
        ``level`` is ``None`` or 0.

    Notes
    -----
    The count in (s, s + W] only rises when the right end reaches a leg end,
    at s = t_k − W; so the first s that reaches the level is ``at`` or one of
    those. Complexity: O(m log m) for m legs.
    """
    if level is None or level <= 0.0:
        return None
    t = np.asarray(legs, dtype=float)
    need = share * level * 2.0 * window  # leg ends in a window at the recovered rate
    starts = np.concatenate(([at], t[t - window > at] - window))
    starts = starts[starts + window <= horizon]
    if starts.size == 0:
        return None
    counts = np.searchsorted(t, starts + window, side="right") - np.searchsorted(t, starts, side="right")
    # Leg counts are integers: compare with the smallest integer that reaches the level.
    ok = np.flatnonzero(counts >= math.ceil(need - 1e-9))
    return float(starts[ok[0]] - at) if ok.size else None


def fault_metrics(faults: Sequence[FaultParams], trips: Mapping[str, ArrayLike], horizon: float) -> dict[str, Any]:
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
            first = metrics.t_conv(t[after], np.asarray(trips["robot"])[after], fs[after], ts[after])
            recovery = None if first is None else first - f.at
        else:
            recovery = recovery_time(legs, f.at, f.window, f.recover, level, horizon)
        out[f"faults.{i}.kind"] = f.kind
        out[f"faults.{i}.at"] = f.at
        out[f"faults.{i}.rate_before"] = level
        out[f"faults.{i}.recovery_s"] = recovery
    return out
