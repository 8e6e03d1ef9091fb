"""Names and units of the keys a figure shows, and short labels of grid values.

:data:`LABELS` maps a key of ``metrics.json``, a column of
``timeseries.parquet`` or a scenario key to its name on an axis and its unit
(``""`` for a count or a ratio). Its units are those of ``docs/outputs.md``
(a test compares the two), so a figure and the documentation always agree.

:func:`axis_label` is what the plots put on an axis (``"navigation delay,
foragers [s]"``), and :func:`value_label` the short text of a grid value
that is a list or a table (a ``faults`` value becomes ``"kill-beacons@200
share=0.25"`` instead of its JSON text).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from functools import cache
from typing import Any

__all__ = ["LABELS", "axis_label", "label_of", "value_label"]

#: Key → (name on an axis, unit). The metric and time-series units are those of docs/outputs.md.
LABELS: dict[str, tuple[str, str]] = {
    # metrics.json
    "t_conv": ("first round trip t_conv", "s"),
    "round_trips": ("round trips", ""),
    "navigation_delay.all": ("navigation delay, all robots", "s"),
    "navigation_delay.foragers": ("navigation delay, foragers", "s"),
    "navigation_delay.per_agent": ("navigation delay, per agent", "s"),
    "navigation_delay.per_agent_count": ("robots with a round trip", ""),
    "navigation_delay.paper": ("navigation delay, paper's formula", "s"),
    "lower_bound.path_length": ("shortest path L", "m"),
    "lower_bound.round_trip": ("lower bound 2L/v₀", "s"),
    "beacons.final": ("beacons at T", ""),
    "beacons.spurious": ("spurious beacons", ""),
    "beacons.spurious_channel": ("spurious beacons, channel", ""),
    "beacons.spurious_motion": ("spurious beacons, motion", ""),
    "beacons.spurious_other": ("spurious beacons, other", ""),
    "beacons.retired": ("beacons retired", ""),
    "beacons.rebeaconed": ("retired robots that became beacons again", ""),
    "beacons.moved_distance": ("distance moved by beacons", "m"),
    "rewards.arrivals": ("arrivals at 𝒮 or 𝒯", ""),
    "rewards.paid": ("arrivals rewarded γ = r", ""),
    "rewards.processed": ("arrivals whose reward a beacon processed", ""),
    "weights.fixed_point": ("fixed point ω* = r/(1 − λ)", ""),
    "weights.time_constant_s": ("time constant τ/(ρ(1 − λ))", "s"),
    "weights.max_over_fixed_point": ("largest beacon weight / ω*", ""),
    "beacons.path_distance": ("beacons' median distance to the shortest path", "m"),
    "beacons.idle_share": ("share of beacons no forager came by", ""),
    "faults.<i>.at": ("time of fault <i>", "s"),
    "faults.<i>.rate_before": ("trip rate before fault <i>", "1/s"),
    "faults.<i>.deficit": ("round trips lost to fault <i>", ""),
    "faults.<i>.deficit_share": ("share of the round trips lost to fault <i>", ""),
    "faults.<i>.recovery_s": ("recovery time after fault <i>", "s"),
    "faults.<i>.recovered": ("recovered from fault <i> by T", ""),
    "faults.<i>.twin_collapsed": ("fault <i>'s twin lost its path", ""),
    "trips.rate_final": ("trip rate in the last window", "1/s"),
    "trips.rate_peak": ("largest trip rate of a window", "1/s"),
    "faults.<i>.level_share": ("share of the time level with the twin after fault <i>", ""),
    "foragers.final": ("foragers at T", ""),
    "foragers.stalled": ("foragers without an arrival in the last window", ""),
    "entropy.final": ("social entropy at T", "m·bit"),
    "entropy.final_normalised": ("social entropy at T / random", ""),
    "radio.sent": ("packets sent", ""),
    "radio.in_range": ("receptions in range", ""),
    "radio.delivered": ("receptions delivered", ""),
    "radio.half_duplex": ("receptions lost, half-duplex", ""),
    "radio.not_listening": ("receptions lost, not listening", ""),
    "radio.collided": ("receptions collided", ""),
    "radio.lost": ("receptions lost", ""),
    "radio.capped": ("receptions capped", ""),
    "radio.delivery_ratio": ("delivery ratio", ""),
    "radio.backoffs": ("carrier-sense backoffs", ""),
    "radio.csma_dropped": ("packets dropped by carrier sense", ""),
    "sim.cycles": ("robot cycles", ""),
    "sim.wall_s": ("wall-clock time", "s"),
    # timeseries.parquet
    "t": ("time t", "s"),
    "released": ("robots working", ""),
    "beacons": ("beacons", ""),
    "foragers_f1": ("foragers F₁ (to 𝒯)", ""),
    "foragers_f2": ("foragers F₂ (to 𝒮)", ""),
    "entropy": ("social entropy", "m·bit"),
    "entropy_normalised": ("social entropy / random", ""),
    "beacons_spurious": ("spurious beacons so far", ""),
    "beacons_spurious_channel": ("spurious beacons so far, channel", ""),
    "beacons_spurious_motion": ("spurious beacons so far, motion", ""),
    "beacons_spurious_other": ("spurious beacons so far, other", ""),
    # Scenario keys that studies vary (units as in docs/scenarios.md).
    "swarm.n": ("swarm size N", ""),
    "radio.loss": ("loss probability", ""),
    "radio.airtime": ("airtime", "s"),
    "radio.range": ("range δ", "m"),
    "motion.v0": ("speed v₀", "m/s"),
    "clock.tau": ("cycle τ", "s"),
    "extensions.retire_after": ("retire after", "s"),
    "extensions.move_gain": ("move gain k (m/s for the bisector rule, no unit for sum)", ""),
    "extensions.retire_hold": ("hold after retiring", "s"),
    "extensions.move_rule": ("moving rule", ""),
    "extensions.retire_rule": ("retirement rule", ""),
    "faults": ("faults", ""),
    "policy": ("policy", ""),
    "scenario": ("scenario", ""),
    "grid": ("grid", ""),
    "seed": ("seed", ""),
}

_FAULT = re.compile(r"faults\.(\d+)\.(.+)")


def label_of(key: str) -> tuple[str, str] | None:
    """Return (name, unit) of ``key``, or None for a key the table does not know.

    ``faults.<i>.<measure>`` keys are looked up as ``faults.<i>.<measure>``
    with ``<i>`` filled in.
    """
    if key in LABELS:
        return LABELS[key]
    m = _FAULT.fullmatch(key)
    if m and f"faults.<i>.{m[2]}" in LABELS:
        name, unit = LABELS[f"faults.<i>.{m[2]}"]
        return name.replace("<i>", m[1]), unit
    return None


def axis_label(key: str) -> str:
    """Return the text of an axis that shows ``key``: ``"name [unit]"``, or the key itself."""
    found = label_of(key)
    if found is None:
        return key
    name, unit = found
    return f"{name} [{unit}]" if unit else name


def _number(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


@cache
def _fault_defaults() -> dict[str, Any]:
    """Default entries of a ``[[faults]]`` table, as TOML gives them (lists, not tuples)."""
    from eventswarm.config.params import FaultParams

    return {
        f.name: list(f.default) if isinstance(f.default, tuple) else f.default
        for f in dataclasses.fields(FaultParams)
        if f.default is not dataclasses.MISSING and f.name not in ("kind", "at")
    }


def _points(value: Any) -> bool:
    """Whether ``value`` is a non-empty list of lists (the vertices of a polygon)."""
    return (
        isinstance(value, list | tuple)
        and bool(value)
        and all(isinstance(v, list | tuple) for v in value)
    )


def value_label(value: Any) -> str:
    """Return a short, readable label of a grid value.

    Scalars are written as they are (floats with ``%g``). A list of numbers is
    ``(x, y)``, a list of points (a polygon) is ``polygon(k)`` for its ``k``
    vertices, an empty list is ``none``; a table with a ``kind`` (a fault) is
    ``kind@at`` followed by its other entries as ``key=value`` (``polygon(k)``
    for a polygon), and a list of
    tables joins their labels with ``" + "``.

    Examples
    --------
    >>> value_label([{"kind": "kill-beacons", "at": 200.0, "share": 0.25}])
    'kill-beacons@200 share=0.25'
    >>> value_label([])
    'none'
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return _number(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return value
    if isinstance(value, Mapping):
        items = dict(value)
        if "kind" in items:
            # A fault table: the entries that differ from their defaults (a run's
            # config.toml lists them all; a study file only those it sets).
            defaults = _fault_defaults()
            items = {k: v for k, v in items.items() if k not in defaults or v != defaults[k]}
        head = str(items.pop("kind", ""))
        if "at" in items and head:
            head += f"@{value_label(items.pop('at'))}"
        rest = [
            f"{k}({len(v)})" if _points(v) else f"{k}={value_label(v)}" for k, v in items.items()
        ]
        return " ".join([head, *rest] if head else rest) or "{}"
    if isinstance(value, list | tuple):
        if not value:
            return "none"
        if all(isinstance(v, Mapping) for v in value):
            return " + ".join(value_label(v) for v in value)
        if _points(value):
            return f"polygon({len(value)})"
        return "(" + ", ".join(value_label(v) for v in value) + ")"
    return str(value)
