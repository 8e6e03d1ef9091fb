"""Loading, overriding, validating and writing scenario files.

A scenario file is TOML with one table per section of :class:`~eventswarm.params.Scenario`
(``[run]``, ``[swarm]``, ``[algorithm]``, ``[clock]``, ``[radio]``, ``[motion]``,
``[arena]``, ``[nest]``, ``[target]``) and the top-level keys ``name``,
``description`` and ``policy``. Obstacles are ``[[arena.obstacles]]`` tables with a
``polygon = [[x, y], ...]`` key. Missing keys take the defaults of
:mod:`eventswarm.params`.

Every key is addressed by its dotted name ``<section>.<field>`` (e.g.
``radio.loss``); :func:`flat_keys` lists them, derived from the dataclasses. All
problems raise :class:`ScenarioError`, whose message is one line naming the
dotted key. Parameters that are valid but outside the assumptions of the paper
(Assumption 2) produce warnings, returned as strings.

Examples
--------
>>> from eventswarm.scenario import scenario_from_dict
>>> scenario, warnings = scenario_from_dict({"radio": {"loss": 0.1}}, name="demo")
>>> scenario.radio.loss
0.1

"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import reprlib
import tomllib
import typing
from collections.abc import Callable, Mapping, Sequence
from functools import cache
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import tomli_w
from shapely.geometry import Point, Polygon, box
from shapely.ops import unary_union
from shapely.validation import explain_validity

from eventswarm.bounds import check_bounds, crowding
from eventswarm.catalog import find_builtin
from eventswarm.params import FAULT_KINDS, POLICIES, FaultParams, Scenario

__all__ = [
    "ScenarioError",
    "apply_overrides",
    "dump_scenario",
    "flat_keys",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_dict",
    "validate_scenario",
]


class ScenarioError(ValueError):
    """An invalid scenario: unknown key, wrong type, value out of range, bad geometry.

    Parameters
    ----------
    message : str
        Description of the problem. Newlines are replaced by spaces so that the
        message is always a single line.
    key : str or None, optional
        Dotted key the problem is about (``"radio.range"``,
        ``"arena.obstacles[0]"``), if there is one.

    Attributes
    ----------
    key : str or None
        The dotted key the problem is about.

    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(" ".join(str(message).split()))
        self.key = key


# --------------------------------------------------------------------------- #
# Keys and types, derived from the dataclasses
# --------------------------------------------------------------------------- #


def _is_dataclass_type(hint: Any) -> bool:
    return isinstance(hint, type) and dataclasses.is_dataclass(hint)


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if f.init]


@cache
def _flat_keys() -> dict[str, Any]:
    keys: dict[str, Any] = {}

    def walk(cls: type, prefix: str) -> None:
        hints = _hints(cls)
        for f in _fields(cls):
            hint = hints[f.name]
            if _is_dataclass_type(hint):
                walk(hint, f"{prefix}{f.name}.")
            else:
                keys[f"{prefix}{f.name}"] = hint

    walk(Scenario, "")
    return keys


def flat_keys() -> dict[str, Any]:
    """Every valid dotted key and its expected Python type.

    Derived from the dataclasses of :mod:`eventswarm.params` with
    :func:`dataclasses.fields` and :func:`typing.get_type_hints`: a field whose
    type is itself a dataclass is a section, and its fields become
    ``<section>.<field>``.

    Returns
    -------
    dict of str to type
        Dotted key to type annotation, e.g. ``"radio.range": float``,
        ``"nest.center": tuple[float, float]``,
        ``"arena.obstacles": tuple[Obstacle, ...]`` (generic annotations are
        :class:`types.GenericAlias`, not classes). Top-level keys (``name``,
        ``description``, ``policy``) have no dot.

    """
    return dict(_flat_keys())


def _suggest(key: str, candidates: Sequence[str]) -> str:
    """`` (did you mean '...'?)`` for the closest candidate, or ``""``.

    Dotted keys are compared part by part (a candidate must have as many parts
    and every part must be close), so ``swarm.zzz`` does not suggest
    ``swarm.n`` merely because the section matches.
    """
    parts = key.split(".")
    best, best_score = "", (0.0, 0.0)
    for candidate in candidates:
        cparts = candidate.split(".")
        if len(cparts) != len(parts) or candidate == key:
            continue
        ratios = [
            difflib.SequenceMatcher(None, a, b).ratio() for a, b in zip(parts, cparts, strict=True)
        ]
        score = (min(ratios), sum(ratios) / len(ratios))
        if score > best_score:
            best, best_score = candidate, score
    return f" (did you mean '{best}'?)" if best and best_score[0] >= 0.6 else ""


def _unknown_key(key: str, candidates: Sequence[str], where: str = "") -> ScenarioError:
    return ScenarioError(f"unknown key '{key}'{where}{_suggest(key, candidates)}", key=key)


def _level_candidates(cls: type, prefix: str) -> list[str]:
    """Dotted names valid at and below the level of ``cls`` (for suggestions)."""
    names = [f"{prefix}{f.name}" for f in _fields(cls)]
    return names + [k for k in _flat_keys() if k.startswith(prefix) and k not in names]


# --------------------------------------------------------------------------- #
# Conversion of TOML data into the dataclasses, with type checks
# --------------------------------------------------------------------------- #

_repr = reprlib.Repr()
_repr.maxstring = 40
_repr.maxother = 40
_repr.maxlist = 6
_repr.maxtuple = 6
_repr.maxdict = 4
_repr.maxlevel = 3


def _show(value: Any) -> str:
    """Short one-line description of a value: its type and (abbreviated) repr."""
    if isinstance(value, Mapping):
        return "a table"
    return f"{type(value).__name__} {_repr.repr(value)}"


def _describe(hint: Any) -> str:
    if hint is bool:
        return "a boolean (true or false)"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a number"
    if hint is str:
        return "a string"
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return "a list"
        if all(a is float for a in args):
            return f"a list of {len(args)} numbers"
        return f"a list of {len(args)} values"
    if _is_dataclass_type(hint):
        return "a table"
    return str(hint)


def _convert(value: Any, hint: Any, key: str, base: Any = None) -> Any:
    """Check ``value`` against the annotation ``hint`` and convert it.

    Parameters
    ----------
    value : Any
        Value as read from TOML.
    hint : Any
        Type annotation of the field.
    key : str
        Dotted key, for error messages.
    base : Any, optional
        For dataclass-typed fields, the default instance whose missing fields
        are kept.

    Returns
    -------
    Any
        The converted value (ints widened to float, lists to tuples, tables to
        dataclasses).

    """

    def wrong() -> ScenarioError:
        return ScenarioError(f"{key}: expected {_describe(hint)}, got {_show(value)}", key=key)

    if hint is bool:
        if not isinstance(value, bool):
            raise wrong()
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise wrong()
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise wrong()
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise wrong()
        return value
    if typing.get_origin(hint) is tuple:
        if isinstance(value, str | bytes | Mapping) or not isinstance(value, list | tuple):
            raise wrong()
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise wrong()
        return tuple(
            _convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if _is_dataclass_type(hint):
        if not isinstance(value, Mapping):
            raise wrong()
        return _build(hint, value, f"{key}.", base)
    raise TypeError(f"{key}: unsupported annotation {hint!r}")  # pragma: no cover


def _build(cls: type, data: Mapping[str, Any], prefix: str, base: Any = None) -> Any:
    """Build dataclass ``cls`` from a table, keeping ``base``'s values for missing keys."""
    hints = _hints(cls)
    fields = {f.name: f for f in _fields(cls)}
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        key = f"{prefix}{name}"
        if name not in fields:
            raise _unknown_key(key, _level_candidates(cls, prefix))
        sub_base = getattr(base, name) if base is not None else None
        if sub_base is None and _is_dataclass_type(hints[name]):
            sub_base = _default_of(fields[name])
        kwargs[name] = _convert(value, hints[name], key, sub_base)
    if base is not None:
        return dataclasses.replace(base, **kwargs)
    for name, f in fields.items():
        no_default = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if name not in kwargs and no_default:
            raise ScenarioError(f"{prefix}{name}: required key missing", key=f"{prefix}{name}")
    return cls(**kwargs)


def _default_of(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


# --------------------------------------------------------------------------- #
# Value rules
# --------------------------------------------------------------------------- #

_Check = Callable[[float], bool]

#: ``dotted key -> (predicate on the value, description of the valid range)``.
_RANGES: dict[str, tuple[_Check, str]] = {}


def _rule(check: _Check, text: str, *keys: str) -> None:
    for key in keys:
        _RANGES[key] = (check, text)


_rule(
    lambda v: v > 0,
    "must be > 0",
    "run.duration",
    "run.sample_every",
    "run.snapshot_every",
    "swarm.release_every",
    "clock.tau",
    "radio.range",
    "radio.path_loss_exponent",
    "motion.v0",
    "motion.dt",
    "motion.diameter",
    "arena.width",
    "arena.height",
    "nest.radius",
    "target.radius",
    "extensions.retire_after",
    "extensions.move_speed_max",
)
_rule(
    lambda v: v >= 0,
    "must be >= 0",
    "swarm.release_batch",
    "algorithm.r",
    "algorithm.sigma2",
    "algorithm.max_signals",
    "algorithm.turn_std",
    "algorithm.w_min",
    "clock.jitter",
    "radio.airtime",
    "radio.preamble",
    "radio.bitrate",
    "radio.header_bits",
    "radio.scalar_bits",
    "radio.capture",
    "radio.backoff",
    "radio.max_retries",
    "motion.sense",
    "extensions.move_gain",
)
_rule(
    lambda v: 0 <= v <= 1,
    "must be in [0, 1]",
    "algorithm.rho",
    "algorithm.lam",
    "algorithm.eps",
    "radio.loss",
    "radio.distance_loss_onset",
    "radio.ge_p_good_bad",
    "radio.ge_p_bad_good",
    "radio.ge_loss_good",
    "radio.ge_loss_bad",
)
_rule(lambda v: 0 <= v < 1, "must be in [0, 1)", "clock.drift")
_rule(lambda v: 0 < v <= 1, "must be in (0, 1]", "clock.listen")
_rule(
    lambda v: 2 <= v <= 10_000_000,
    "must be between 2 (one initial beacon plus a forager) and 10000000",
    "swarm.n",
)
_rule(lambda v: v >= 1, "must be >= 1", "run.entropy_samples")

#: Float keys that may be infinite (all others must be finite).
_INFINITE_OK = frozenset({"radio.capture", "extensions.retire_after"})

#: ``dotted key -> allowed strings``.
_CHOICES: dict[str, tuple[str, ...]] = {
    "policy": tuple(POLICIES),
    "clock.mode": ("sync", "async"),
    "motion.body": ("disc", "particle"),
    "radio.loss_model": ("bernoulli", "distance", "gilbert-elliott"),
    "algorithm.cap_policy": ("random", "first"),
    "algorithm.velocity_signal": ("heading", "displacement"),
    "radio.csma_fallback": ("send", "drop"),
}


def _get(scenario: Scenario, key: str) -> Any:
    value: Any = scenario
    for part in key.split("."):
        value = getattr(value, part)
    return value


def _check_values(scenario: Scenario) -> None:
    if not scenario.name.strip():
        raise ScenarioError("name: must not be empty", key="name")
    for key, hint in _flat_keys().items():
        value = _get(scenario, key)
        if hint is float and not math.isfinite(value):
            if not (key in _INFINITE_OK and value == math.inf):
                raise ScenarioError(f"{key}: must be finite, got {value!r}", key=key)
        if key in _RANGES:
            check, text = _RANGES[key]
            if not check(value):
                raise ScenarioError(f"{key}: {text}, got {value!r}", key=key)
        if key in _CHOICES and value not in _CHOICES[key]:
            allowed = ", ".join(repr(c) for c in _CHOICES[key])
            hint_text = _suggest(value, _CHOICES[key]) if isinstance(value, str) else ""
            raise ScenarioError(
                f"{key}: must be one of {allowed}, got {value!r}{hint_text}", key=key
            )


# --------------------------------------------------------------------------- #
# Geometry
# --------------------------------------------------------------------------- #


def _fmt(x: float) -> str:
    return f"{x:g}"


def _polygon(points: Sequence[Sequence[float]], key: str, arena: Polygon, what: str) -> Polygon:
    """Return the valid polygon of ``points`` inside ``arena``; raise a ScenarioError naming ``key``."""
    if len(points) < 3:
        raise ScenarioError(f"{key}.polygon: needs at least 3 points, got {len(points)}", key=key)
    for j, point in enumerate(points):
        if len(point) != 2 or not all(math.isfinite(c) for c in point):
            raise ScenarioError(
                f"{key}.polygon[{j}]: must be 2 finite numbers, got {point!r}", key=key
            )
    poly = Polygon(points)
    if poly.convex_hull.area <= 0:
        raise ScenarioError(f"{key}: invalid polygon: zero area (points on a line)", key=key)
    if not poly.is_valid:
        raise ScenarioError(f"{key}: invalid polygon: {explain_validity(poly)}", key=key)
    if poly.area <= 0:  # pragma: no cover - a valid polygon has positive area
        raise ScenarioError(f"{key}: invalid polygon: zero area", key=key)
    if not arena.covers(poly):
        x0, y0, x1, y1 = arena.bounds
        raise ScenarioError(
            f"{key}: {what} is not inside the arena [0, {_fmt(x1)}] x [0, {_fmt(y1)}]",
            key=key,
        )
    return poly


def _check_geometry(scenario: Scenario) -> None:
    width, height = scenario.arena.width, scenario.arena.height
    arena = box(0.0, 0.0, width, height)

    obstacles = [
        _polygon(obstacle.polygon, f"arena.obstacles[{i}]", arena, "obstacle")
        for i, obstacle in enumerate(scenario.arena.obstacles)
    ]

    for name in ("nest", "target"):
        region = getattr(scenario, name)
        key = f"{name}.center"
        (cx, cy), r = region.center, region.radius
        if not math.isfinite(cx) or not math.isfinite(cy):
            raise ScenarioError(f"{key}: must be 2 finite numbers, got {region.center!r}", key=key)
        inside = r <= cx <= width - r and r <= cy <= height - r
        if not inside:
            raise ScenarioError(
                f"{key}: {name} disc (center ({_fmt(cx)}, {_fmt(cy)}), radius {_fmt(r)}) is not "
                f"entirely inside the arena [0, {_fmt(width)}] x [0, {_fmt(height)}]",
                key=key,
            )
        disc = Point(cx, cy)
        for i, poly in enumerate(obstacles):
            if poly.distance(disc) < r:
                raise ScenarioError(
                    f"{key}: {name} disc (center ({_fmt(cx)}, {_fmt(cy)}), radius {_fmt(r)}) "
                    f"intersects arena.obstacles[{i}]",
                    key=key,
                )

    nest, target = scenario.nest, scenario.target
    gap = math.dist(nest.center, target.center)
    if gap < nest.radius + target.radius:
        raise ScenarioError(
            f"target.center: target disc overlaps the nest disc (centers {_fmt(gap)} apart, "
            f"radii sum to {_fmt(nest.radius + target.radius)})",
            key="target.center",
        )
    if obstacles:
        free = arena.difference(unary_union(obstacles))
        parts = list(getattr(free, "geoms", [free]))
        home = next(p for p in parts if p.covers(Point(*nest.center)))
        if not home.covers(Point(*target.center)):
            raise ScenarioError(
                "arena.obstacles: they cut the target off from the nest (no free path joins them)",
                key="arena.obstacles",
            )
    if scenario.motion.body == "disc" and scenario.motion.diameter / 2 >= nest.radius:
        raise ScenarioError(
            f"motion.diameter: a body of diameter {_fmt(scenario.motion.diameter)} m does not fit "
            f"in the nest of radius {_fmt(nest.radius)} m",
            key="motion.diameter",
        )


# --------------------------------------------------------------------------- #
# Faults
# --------------------------------------------------------------------------- #

#: Keys of a ``[[faults]]`` table that only some kinds take.
_FAULT_KEYS_OF = {
    "until": ("failures", "blackout"),
    "share": ("kill-beacons",),
    "polygon": ("kill-beacons", "blackout"),
    "rate": ("failures",),
    "center": ("move-target",),
    "radius": ("move-target",),
}


def _check_fault(scenario: Scenario, fault: FaultParams, key: str) -> None:
    """Check one ``[[faults]]`` table; errors name ``faults[i].<key>``."""
    kind = fault.kind
    if kind not in FAULT_KINDS:
        allowed = ", ".join(repr(c) for c in FAULT_KINDS)
        raise ScenarioError(
            f"{key}.kind: must be one of {allowed}, got {kind!r}{_suggest(kind, FAULT_KINDS)}",
            key=f"{key}.kind",
        )
    default = FaultParams(kind=kind, at=0.0)
    for name, kinds in _FAULT_KEYS_OF.items():
        if kind not in kinds and getattr(fault, name) != getattr(default, name):
            raise ScenarioError(
                f"{key}.{name}: not a key of a {kind!r} fault (only of {', '.join(map(repr, kinds))})",
                key=f"{key}.{name}",
            )
    duration = scenario.run.duration
    for name in ("at", "until", "share", "rate", "radius", "window", "recover"):
        value = getattr(fault, name)
        if not math.isfinite(value) and not (name == "until" and value == math.inf):
            raise ScenarioError(f"{key}.{name}: must be finite, got {value!r}", key=f"{key}.{name}")
    if not 0.0 <= fault.at < duration:
        raise ScenarioError(
            f"{key}.at: must be inside the run, in [0, run.duration = {_fmt(duration)}), got {fault.at!r}",
            key=f"{key}.at",
        )
    if not (fault.at < fault.until and (fault.until <= duration or fault.until == math.inf)):
        raise ScenarioError(
            f"{key}.until: must be after {key}.at = {_fmt(fault.at)} and at most run.duration = "
            f"{_fmt(duration)}, got {fault.until!r}",
            key=f"{key}.until",
        )
    if fault.window <= 0.0:
        raise ScenarioError(f"{key}.window: must be > 0, got {fault.window!r}", key=f"{key}.window")
    if not 0.0 < fault.recover <= 1.0:
        raise ScenarioError(
            f"{key}.recover: must be in (0, 1], got {fault.recover!r}", key=f"{key}.recover"
        )
    arena = box(0.0, 0.0, scenario.arena.width, scenario.arena.height)
    if fault.polygon:
        _polygon(fault.polygon, key, arena, "fault region")
    if kind == "kill-beacons":
        if fault.polygon and fault.share:
            raise ScenarioError(
                f"{key}.share: give a share or a polygon, not both", key=f"{key}.share"
            )
        if not fault.polygon and not 0.0 < fault.share <= 1.0:
            raise ScenarioError(
                f"{key}.share: must be in (0, 1] (or give a polygon), got {fault.share!r}",
                key=f"{key}.share",
            )
    elif kind == "failures" and fault.rate <= 0.0:
        raise ScenarioError(f"{key}.rate: must be > 0, got {fault.rate!r}", key=f"{key}.rate")
    elif kind == "move-target":
        _check_new_target(scenario, fault, key)


def _check_new_target(scenario: Scenario, fault: FaultParams, key: str) -> None:
    if len(fault.center) != 2:
        raise ScenarioError(
            f"{key}.center: a move-target fault needs the new centre [x, y], got {list(fault.center)!r}",
            key=f"{key}.center",
        )
    if fault.radius < 0.0:
        raise ScenarioError(
            f"{key}.radius: must be >= 0, got {fault.radius!r}", key=f"{key}.radius"
        )
    (cx, cy), r = fault.center, fault.radius or scenario.target.radius
    width, height = scenario.arena.width, scenario.arena.height
    if not r <= cx <= width - r or not r <= cy <= height - r:
        raise ScenarioError(
            f"{key}.center: target disc (center ({_fmt(cx)}, {_fmt(cy)}), radius {_fmt(r)}) is not "
            f"entirely inside the arena [0, {_fmt(width)}] x [0, {_fmt(height)}]",
            key=f"{key}.center",
        )
    disc = Point(cx, cy)
    for i, obstacle in enumerate(scenario.arena.obstacles):
        if Polygon(obstacle.polygon).distance(disc) < r:
            raise ScenarioError(
                f"{key}.center: target disc (center ({_fmt(cx)}, {_fmt(cy)}), radius {_fmt(r)}) "
                f"intersects arena.obstacles[{i}]",
                key=f"{key}.center",
            )
    if math.dist(fault.center, scenario.nest.center) < r + scenario.nest.radius:
        raise ScenarioError(
            f"{key}.center: the new target disc overlaps the nest disc", key=f"{key}.center"
        )


# --------------------------------------------------------------------------- #
# Warnings (paper Assumption 2)
# --------------------------------------------------------------------------- #


def _warnings(scenario: Scenario) -> list[str]:
    out: list[str] = []
    v0, tau = scenario.motion.v0, scenario.clock.tau
    delta = scenario.radio.range
    step = v0 * tau
    if step >= delta / 2:
        out.append(
            f"step length motion.v0*clock.tau = {_fmt(step)} m >= radio.range/2 = "
            f"{_fmt(delta / 2)} m (outside paper Assumption 2.2: step < delta/2)"
        )
    for name in ("nest", "target"):
        radius = getattr(scenario, name).radius
        if radius < 2 * step:
            out.append(
                f"{name}.radius = {_fmt(radius)} m < 2*motion.v0*clock.tau = {_fmt(2 * step)} m "
                f"(outside paper Assumption 2.3: region radius >= 2 steps)"
            )
    motion = scenario.motion
    if motion.body == "disc" and motion.dt * motion.v0 >= motion.sense:
        out.append(
            f"motion.dt*motion.v0 = {_fmt(motion.dt * motion.v0)} m >= motion.sense = "
            f"{_fmt(motion.sense)} m: a disc body can cross the avoidance band in one step"
        )
    radio = scenario.radio
    if radio.csma and radio.max_retries * radio.backoff >= tau:
        out.append(
            f"radio.max_retries*radio.backoff = {_fmt(radio.max_retries * radio.backoff)} s >= "
            f"clock.tau = {_fmt(tau)} s: carrier sense can make a robot miss whole cycles"
        )
    if radio.bitrate > 0:
        airtime = radio.preamble + radio.header_bits / radio.bitrate
        what = "radio.preamble + radio.header_bits/radio.bitrate"
    else:
        airtime, what = radio.airtime, "radio.airtime"
    if airtime >= tau:
        out.append(
            f"{what} = {_fmt(airtime)} s >= clock.tau = {_fmt(tau)} s: "
            "a packet lasts at least a whole cycle"
        )
    out += crowding(scenario)
    return out


def validate_scenario(scenario: Scenario) -> list[str]:
    """Check a :class:`~eventswarm.params.Scenario` and list its warnings.

    Used by :func:`scenario_from_dict`; call it directly on scenarios built in
    code.

    Parameters
    ----------
    scenario : Scenario
        The scenario to check.

    Returns
    -------
    list of str
        One-line warnings for parameters that are valid but outside the paper's
        Assumption 2 (step length ``v0*tau >= delta/2``, nest or target radius
        ``< 2*v0*tau``), for a disc body that can cross its avoidance band in one
        motion step, and for packets lasting at least one cycle.

    Raises
    ------
    ScenarioError
        If a value is out of range, an enum is unknown or the geometry is
        inconsistent (regions outside the arena, overlapping or hitting an
        obstacle; invalid obstacle polygons or obstacles outside the arena).

    """
    _check_values(scenario)
    _check_geometry(scenario)
    for i, fault in enumerate(scenario.faults):
        _check_fault(scenario, fault, f"faults[{i}]")
    check_bounds(scenario, ScenarioError)  # what the model means, and what a run can afford
    return _warnings(scenario)


# --------------------------------------------------------------------------- #
# Public API
# --------------------------------------------------------------------------- #


def scenario_from_dict(
    data: Mapping[str, Any], name: str = "scenario"
) -> tuple[Scenario, list[str]]:
    """Build and validate a scenario from nested data as read from TOML.

    Parameters
    ----------
    data : Mapping
        Top-level keys ``name``, ``description``, ``policy`` and one table per
        section. Missing keys take the defaults of :mod:`eventswarm.params`
        (a partially given section keeps the defaults of its other fields, e.g.
        ``target.center`` stays ``(2.5, 1.25)`` when only ``target.radius`` is set).
    name : str, optional
        Name of the scenario when ``data`` has no ``name`` key.

    Returns
    -------
    scenario : Scenario
        The validated scenario.
    warnings : list of str
        See :func:`validate_scenario`.

    Raises
    ------
    ScenarioError
        On unknown keys, wrong types, out-of-range values or bad geometry.

    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"scenario: expected a table, got {_show(data)}")
    base = Scenario() if "name" in data else Scenario(name=name)
    scenario = _build(Scenario, data, "", base)
    return scenario, validate_scenario(scenario)


def _parse_value(text: str) -> Any:
    try:
        parsed = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text.strip()
    if set(parsed) != {"v"}:
        return text.strip()
    return parsed["v"]


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``KEY=VALUE`` overrides with dotted keys to nested scenario data.

    Parameters
    ----------
    data : dict
        Nested data as read from TOML. It is not modified.
    overrides : sequence of str
        Each ``"KEY=VALUE"``, e.g. ``"radio.loss=0.2"``, ``"nest.center=[0.6, 1]"``,
        ``"policy=random-walk"``, ``"arena.obstacles=[]"``. ``VALUE`` is parsed
        as a TOML value; if that fails it is taken as a bare string. Later
        overrides win.

    Returns
    -------
    dict
        A deep copy of ``data`` with the overrides applied (values are not
        type-checked here; :func:`scenario_from_dict` does that).

    Raises
    ------
    ScenarioError
        If an override has no ``=`` or an empty key, or if the key is not one
        of :func:`flat_keys` (whether or not it is present in ``data``).

    """
    out = copy.deepcopy(data)
    keys = _flat_keys()
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"malformed override {item!r}: expected KEY=VALUE")
        key, _, text = item.partition("=")
        key = key.strip()
        if not key:
            raise ScenarioError(f"malformed override {item!r}: empty key")
        if key not in keys:
            raise _unknown_key(key, list(keys), where=f" in override {item!r}")
        *parents, leaf = key.split(".")
        table = out
        path = ""
        for part in parents:
            path = f"{path}{part}"
            sub = table.setdefault(part, {})
            if not isinstance(sub, dict):
                raise ScenarioError(f"{path}: expected a table, got {_show(sub)}", key=path)
            table = sub
            path += "."
        table[leaf] = _parse_value(text)
    return out


def load_scenario(path: str | Path, overrides: Sequence[str] = ()) -> tuple[Scenario, list[str]]:
    """Read a scenario TOML file, apply overrides and validate.

    Parameters
    ----------
    path : str or Path
        The TOML file, or the name of a built-in scenario (``"paper-obstacle"``;
        see :func:`eventswarm.catalog.builtin_scenarios`) when no such file exists.
    overrides : sequence of str, optional
        ``KEY=VALUE`` overrides, see :func:`apply_overrides`.

    Returns
    -------
    scenario : Scenario
        The validated scenario; its name is the file's ``name`` key (or an
        override of it), else the file stem.
    warnings : list of str
        See :func:`validate_scenario`.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is not valid TOML, or the scenario is
        invalid.

    """
    path = Path(path)
    source: Path | Traversable = path
    builtin = None if path.exists() else find_builtin(str(path))
    if builtin is not None:
        # A bare name such as "paper-obstacle" is a built-in scenario.
        source, path = builtin, Path(builtin.name)
    try:
        raw = source.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(
            f"{path}: no such scenario file or built-in scenario (eventswarm scenarios lists them)"
        ) from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text: {exc.reason}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}: tables or arrays nested too deeply") from None
    data = apply_overrides(data, overrides)
    return scenario_from_dict(data, name=path.stem)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """Nested, TOML-serialisable form of a scenario.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    dict
        Top-level ``name``, ``description``, ``policy`` and one table per
        section; tuples become lists, obstacles a list of
        ``{"polygon": [[x, y], ...]}``, infinite floats stay ``float("inf")``.
        :func:`scenario_from_dict` of it gives back an equal scenario.

    """
    plain: dict[str, Any] = _plain(dataclasses.asdict(scenario))
    return plain


def dump_scenario(scenario: Scenario, path: str | Path) -> None:
    """Write a scenario as TOML (round trip: loading the file gives an equal scenario).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    path : str or Path
        Output file, overwritten.

    """
    Path(path).write_text(tomli_w.dumps(scenario_to_dict(scenario)), encoding="utf-8")
