"""Names and units of the keys a figure shows, and short labels of grid values.

:data:`LABELS` maps a key of ``metrics.json``, a column of
``timeseries.parquet`` or a scenario key to its name on an axis and its unit
(``""`` for a count or a ratio). Those of ``metrics.json`` come from its one
table, :data:`eventswarm.config.metric_keys.METRICS`, which also writes the table
of ``docs/outputs.md``, so a figure and the documentation always agree.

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

from eventswarm.config.metric_keys import METRICS

__all__ = ["LABELS", "axis_label", "label_of", "value_label"]

#: Key → (name on an axis, unit): the keys of ``metrics.json`` that have a label
#: (:data:`eventswarm.config.metric_keys.METRICS`), the columns of
#: ``timeseries.parquet`` and the scenario keys studies vary.
LABELS: dict[str, tuple[str, str]] = {
    **{m.key: (m.label, m.unit) for m in METRICS if m.label is not None},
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
    "grid": ("grid", ""),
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
