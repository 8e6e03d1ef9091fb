"""The scenario's ``policy``: which controller runs the robots, and its ``[policy_params]`` table.

A policy is named in one of three ways, tried in this order:

1. an import path ``"module:Class"`` (``"mypkg.controllers:HopCount"``): the
   module is imported and the class read from it;
2. a built-in name (``self-guided``, ``random-walk``, ``static``), which stands
   for the import path of :data:`BUILTIN` (the built-ins are controllers like any
   other, in :mod:`eventswarm.controllers.builtin`);
3. the name of an entry point of the group ``eventswarm.controllers`` of an
   installed package.

A controller declares its parameters as :class:`Param` rows (name, type,
default, bounds); :func:`policy_values` checks the scenario's
``[policy_params]`` against them and gives every value, defaults included.
Every error is one :class:`~eventswarm.config.convert.ScenarioError` line that
names the key, as for every other key of a scenario.

This module knows a controller only by what it declares (``params`` and the
marker attribute ``__eventswarm_controller__``), so that the scenario does not
import the simulator: the class itself is :class:`eventswarm.controllers.Controller`.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from typing import Any

from eventswarm.config.convert import ScenarioError, show, suggest
from eventswarm.config.params import Scenario

__all__ = [
    "BUILTIN",
    "ENTRY_POINTS",
    "POLICY_PARAMS",
    "Param",
    "check_policy",
    "policy_values",
    "resolve_policy",
]

#: The built-in policies, by name: the import path of each one's controller.
BUILTIN: dict[str, str] = {
    "self-guided": "eventswarm.controllers.builtin:SelfGuided",
    "random-walk": "eventswarm.controllers.builtin:RandomWalk",
    "static": "eventswarm.controllers.builtin:Static",
}
#: The entry-point group under which installed packages register controllers by name.
ENTRY_POINTS = "eventswarm.controllers"
#: The scenario table of a controller's own parameters.
POLICY_PARAMS = "policy_params"

_TYPES: dict[type, str] = {
    bool: "a boolean (true or false)",
    int: "an integer",
    float: "a number",
    str: "a string",
}


@dataclass(frozen=True)
class Param:
    """One parameter a controller declares: a key of the scenario's ``[policy_params]`` table.

    Parameters
    ----------
    name : str
        The key (``policy_params.<name>``).
    type : type
        ``bool``, ``int``, ``float`` or ``str``. An integer given for a float
        parameter is widened, as everywhere in a scenario.
    default : bool, int, float or str
        The value when the scenario does not give one.
    low, high : float, optional
        Inclusive bounds of a number (None: unbounded on that side).
    choices : tuple of str, optional
        The allowed values of a string (empty: any).
    doc : str
        What it means, with its unit.
    """

    name: str
    type: type
    default: Any
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    doc: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"Param {self.name!r}: the name must be a Python identifier")
        if self.type not in _TYPES:
            raise ValueError(f"Param {self.name!r}: type must be bool, int, float or str")
        self.check(self.default, f"Param {self.name!r} default")

    def check(self, value: Any, key: str) -> Any:
        """Return ``value`` converted to the parameter's type, or raise one :class:`ScenarioError` line naming ``key``."""
        kind = self.type
        ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value, ok = float(value), True
        if not ok:
            raise ScenarioError(f"{key}: expected {_TYPES[kind]}, got {show(value)}", key=key)
        if kind is float and not math.isfinite(value):
            raise ScenarioError(f"{key}: must be finite, got {value!r}", key=key)
        if kind in (int, float):
            low = -math.inf if self.low is None else self.low
            high = math.inf if self.high is None else self.high
            if not low <= value <= high:
                raise ScenarioError(
                    f"{key}: must be in [{_bound(self.low, '-inf')}, {_bound(self.high, 'inf')}], "
                    f"got {value!r}",
                    key=key,
                )
        if self.choices and value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            raise ScenarioError(
                f"{key}: must be one of {allowed}, got {value!r}{suggest(value, self.choices)}",
                key=key,
            )
        return value


def _bound(x: float | None, none: str) -> str:
    return none if x is None else f"{x:g}"


def _import(path: str) -> Any:
    """Import ``module:attribute``; one ScenarioError line for what fails."""
    module_name, _, attr = path.partition(":")
    if not module_name or not attr:
        raise ScenarioError(f"policy: an import path is 'module:Class', got {path!r}", key="policy")
    try:
        module = importlib.import_module(module_name)
    except ScenarioError:
        raise
    except Exception as exc:  # the user's module: whatever it raises is reported in one line
        raise ScenarioError(
            f"policy: cannot import {module_name!r} ({type(exc).__name__}: {exc}); install its "
            "package or put the folder that holds it on PYTHONPATH",
            key="policy",
        ) from None
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ScenarioError(f"policy: module {module_name!r} has no {attr!r}", key="policy")
        obj = getattr(obj, part)
    if not getattr(obj, "__eventswarm_controller__", False) or not isinstance(obj, type):
        raise ScenarioError(
            f"policy: {path!r} is not a controller (a subclass of eventswarm.controllers.Controller)",
            key="policy",
        )
    return obj


@cache
def _entry_points() -> dict[str, str]:
    try:
        found = metadata.entry_points(group=ENTRY_POINTS)
    except Exception:  # a broken installed distribution must not stop every run
        return {}
    return {ep.name: ep.value for ep in found}


def _path_of(policy: str) -> str:
    """Return the import path a policy name stands for."""
    if ":" in policy:
        return policy
    if policy in BUILTIN:
        return BUILTIN[policy]
    registered = _entry_points()
    if policy in registered:
        return registered[policy]
    names = [*BUILTIN, *registered]
    allowed = ", ".join(repr(n) for n in names)
    raise ScenarioError(
        f"policy: must be one of {allowed} or an import path 'module:Class', got {policy!r}"
        f"{suggest(policy, names)}",
        key="policy",
    )


def resolve_policy(policy: str) -> Any:
    """Return the controller class a scenario's ``policy`` names.

    Raises
    ------
    ScenarioError
        One line: an unknown name, a module that cannot be imported, a missing
        attribute, or an object that is not a controller.
    """
    if not isinstance(policy, str) or not policy.strip():
        raise ScenarioError(
            f"policy: expected a controller's name, got {show(policy)}", key="policy"
        )
    return _import(_path_of(policy.strip()))


def policy_values(scenario: Scenario, controller: Any = None) -> dict[str, Any]:
    """Return every parameter of the scenario's controller: ``[policy_params]`` checked, defaults added.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    controller : type, optional
        Its controller class (resolved from ``scenario.policy`` when not given).

    Raises
    ------
    ScenarioError
        One line naming ``policy_params.<name>``: an unknown parameter (with
        the nearest declared one), a wrong type, a value out of bounds.
    """
    cls = resolve_policy(scenario.policy) if controller is None else controller
    declared: dict[str, Param] = {p.name: p for p in getattr(cls, "params", ())}
    given: Mapping[str, Any] = scenario.policy_params
    out: dict[str, Any] = {}
    for name, value in given.items():
        key = f"{POLICY_PARAMS}.{name}"
        if name not in declared:
            if declared:
                known = ", ".join(sorted(declared))
                what = f"{scenario.policy!r} declares {known}"
            else:
                what = f"{scenario.policy!r} declares no parameters"
            hint = suggest(name, list(declared))
            raise ScenarioError(f"unknown key '{key}': {what}{hint}", key=key)
        out[name] = declared[name].check(value, key)
    for name, p in declared.items():
        out.setdefault(name, p.default)
    return out


def check_policy(scenario: Scenario) -> None:
    """Check that the scenario's controller exists and that its ``[policy_params]`` are valid."""
    policy_values(scenario)
