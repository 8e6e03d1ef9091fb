"""The validation rules of a scenario: ranges, geometry, faults, and the paper's assumptions.

:func:`validate_scenario` raises :class:`~eventswarm.config.convert.ScenarioError`
(one line naming the dotted key) for what cannot be run, and returns
warnings for parameters that are valid but outside the paper's Assumption 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from shapely.geometry import Point, Polygon, box
from shapely.ops import unary_union
from shapely.validation import explain_validity

from eventswarm.config.bounds import check_bounds, crowding
from eventswarm.config.convert import ScenarioError, key_types, suggest
from eventswarm.config.params import FAULT_KINDS, FaultParams, Scenario
from eventswarm.config.policy import check_policy

__all__ = ["validate_scenario"]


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
    "run.idle_window",
    "run.rate_window",
    "run.stall_window",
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
    "extensions.retire_weight",
    "extensions.move_speed_max",
    "extensions.move_decay",
    "extensions.move_stale",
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
    "extensions.retire_hold",
    "extensions.move_gain",
    "extensions.move_dead_band",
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
_INFINITE_OK = frozenset(
    {"radio.capture", "extensions.retire_after", "extensions.move_decay", "extensions.move_stale"}
)

#: ``dotted key -> allowed strings``.
_CHOICES: dict[str, tuple[str, ...]] = {
    "clock.mode": ("sync", "async"),
    "motion.body": ("disc", "particle"),
    "radio.loss_model": ("bernoulli", "distance", "gilbert-elliott"),
    "algorithm.cap_policy": ("random", "first"),
    "algorithm.velocity_signal": ("heading", "displacement"),
    "algorithm.turn": ("normal", "uniform"),
    "algorithm.arrival_velocity": ("inbound", "none", "outbound"),
    "radio.csma_fallback": ("send", "drop"),
    "extensions.retire_rule": ("idle", "weight"),
    "extensions.move_rule": ("bisector", "sum"),
}


def _get(scenario: Scenario, key: str) -> Any:
    value: Any = scenario
    for part in key.split("."):
        value = getattr(value, part)
    return value


#: Longest ``description`` [characters]: it is copied into every run's ``config.toml``.
MAX_DESCRIPTION = 10_000


def _check_values(scenario: Scenario) -> None:
    if not scenario.name.strip():
        raise ScenarioError("name: must not be empty", key="name")
    if len(scenario.description) > MAX_DESCRIPTION:
        raise ScenarioError(
            f"description: at most {MAX_DESCRIPTION:,} characters, got "
            f"{len(scenario.description):,}",
            key="description",
        )
    for key, hint in key_types().items():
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
            hint_text = suggest(value, _CHOICES[key]) if isinstance(value, str) else ""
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
            f"{key}.kind: must be one of {allowed}, got {kind!r}{suggest(kind, FAULT_KINDS)}",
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
    """Check a :class:`~eventswarm.config.params.Scenario` and list its warnings.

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
    check_policy(scenario)  # the controller, and its own [policy_params]
    _check_geometry(scenario)
    for i, fault in enumerate(scenario.faults):
        _check_fault(scenario, fault, f"faults[{i}]")
    check_bounds(scenario, ScenarioError)  # what the model means, and what a run can afford
    return _warnings(scenario)
