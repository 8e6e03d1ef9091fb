"""Loading, overriding, validating and writing scenario files.

A scenario file is TOML with one table per section of :class:`~eventswarm.config.params.Scenario`
(``[run]``, ``[swarm]``, ``[algorithm]``, ``[clock]``, ``[radio]``, ``[motion]``,
``[arena]``, ``[nest]``, ``[target]``) and the top-level keys ``name``,
``description`` and ``policy``. Obstacles are ``[[arena.obstacles]]`` tables with a
``polygon = [[x, y], ...]`` key. Missing keys take the defaults of
:mod:`eventswarm.config.params`.

Every key is addressed by its dotted name ``<section>.<field>`` (e.g.
``radio.loss``). All problems raise :class:`ScenarioError`, whose message is
one line naming the dotted key. Parameters that are valid but outside the
assumptions of the paper (Assumption 2) produce warnings, returned as
strings. The conversion to dataclasses is :mod:`eventswarm.config.convert`,
the rules :mod:`eventswarm.config.rules`; this module reads, overrides and
writes scenarios.

Examples
--------
>>> from eventswarm.config.scenario import scenario_from_dict
>>> scenario, warnings = scenario_from_dict({"radio": {"loss": 0.1}}, name="demo")
>>> scenario.radio.loss
0.1

"""

from __future__ import annotations

import copy
import numbers
import tomllib
from collections.abc import Mapping, Sequence
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import tomli_w

from eventswarm.config.catalog import builtin_scenarios, find_builtin
from eventswarm.config.convert import (
    MAX_FILE_BYTES,
    ScenarioError,
    build,
    check_nesting,
    flat_keys,
    is_free_key,
    key_types,
    parse_value,
    scenario_to_dict,
    show,
    suggest,
    suggest_key,
    unknown_key,
)
from eventswarm.config.params import Scenario
from eventswarm.config.rules import validate_scenario

__all__ = [
    "ScenarioError",
    "MAX_SEED",
    "apply_overrides",
    "check_seed",
    "dump_scenario",
    "flat_keys",
    "load_scenario",
    "read_scenario_data",
    "recorded_seed",
    "scenario_from_dict",
    "scenario_to_dict",
    "suggest_key",
    "validate_scenario",
]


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
        section. Missing keys take the defaults of :mod:`eventswarm.config.params`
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
        raise ScenarioError(f"scenario: expected a table, got {show(data)}")
    check_nesting(data, "scenario")
    if "seed" in data:
        # The seed a run's config.toml records (recorded_seed): not part of the scenario.
        check_seed(data["seed"])
        data = {k: v for k, v in data.items() if k != "seed"}
    base = Scenario() if "name" in data else Scenario(name=name)
    scenario = build(Scenario, data, "", base)
    return scenario, validate_scenario(scenario)


#: Largest seed: the results table stores seeds as int64.
MAX_SEED = 2**63 - 1


def check_seed(value: Any, key: str = "seed") -> int:
    """Return ``value`` as a seed: an integer from 0 to :data:`MAX_SEED` (not a bool, a float, text).

    Raises
    ------
    ScenarioError
        Naming ``key`` and what was given.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ScenarioError(
            f"{key}: expected an integer from 0 to 2**63 - 1, got {show(value)}", key=key
        )
    value = int(value)
    if not 0 <= value <= MAX_SEED:
        raise ScenarioError(
            f"{key}: must be from 0 to 2**63 - 1 (the largest seed the results table stores "
            f"as int64), got {value}",
            key=key,
        )
    return value


def recorded_seed(path: str | Path) -> int:
    """Return the top-level ``seed`` of a scenario file (a run's ``config.toml``), else 0.

    ``eventswarm run config.toml`` runs with it, so that it reproduces the run
    the file was written by; ``--seed`` overrides it.

    Raises
    ------
    ScenarioError
        If the seed is not an integer >= 0.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8")) if p.is_file() else {}
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return 0  # load_scenario has already reported what is wrong with the file
    return check_seed(data["seed"]) if "seed" in data else 0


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
    check_nesting(data, "scenario")  # before deepcopy, which recurses once per level
    out = copy.deepcopy(data)
    keys = key_types()
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"malformed override {item!r}: expected KEY=VALUE")
        key, _, text = item.partition("=")
        key = key.strip()
        if not key:
            raise ScenarioError(f"malformed override {item!r}: empty key")
        if key not in keys and not is_free_key(key):
            raise unknown_key(key, list(keys), where=f" in override {item!r}")
        *parents, leaf = key.split(".")
        table = out
        path = ""
        for part in parents:
            path = f"{path}{part}"
            sub = table.setdefault(part, {})
            if not isinstance(sub, dict):
                raise ScenarioError(f"{path}: expected a table, got {show(sub)}", key=path)
            table = sub
            path += "."
        table[leaf] = parse_value(text)
    return out


def _suggest_builtin(name: str) -> str:
    """`` (did you mean '...'?)`` for a bare name close to a built-in scenario's, or ``""``."""
    if "/" in name or "\\" in name:
        return ""
    stem = name.removesuffix(".toml")
    # Compared whole (suggest compares dotted keys part by part): a name is one part.
    names = {n.replace(".", "_"): n for n in builtin_scenarios()}
    hint = suggest(stem.replace(".", "_"), list(names))
    return hint and f" (did you mean '{names[hint.split(chr(39))[1]]}'?)"


def load_scenario(path: str | Path, overrides: Sequence[str] = ()) -> tuple[Scenario, list[str]]:
    """Read a scenario TOML file, apply overrides and validate.

    Parameters
    ----------
    path : str or Path
        The TOML file, or the name of a built-in scenario (``"paper-obstacle"``;
        see :func:`eventswarm.config.catalog.builtin_scenarios`) when no such file exists.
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
    data, stem = read_scenario_data(path)
    data = apply_overrides(data, overrides)
    return scenario_from_dict(data, name=stem)


def read_scenario_data(path: str | Path) -> tuple[dict[str, Any], str]:
    """Read a scenario file (or a built-in scenario) as nested data, not yet validated.

    Returns
    -------
    data : dict
        As TOML reads it.
    stem : str
        The name of a scenario without a ``name`` key.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is too large, not valid TOML, or nested too deeply.
    """
    path = Path(path)
    source: Path | Traversable = path
    builtin = None if path.exists() else find_builtin(str(path))
    if builtin is not None:
        # A bare name such as "paper-obstacle" is a built-in scenario.
        source, path = builtin, Path(builtin.name)
    try:
        raw = _read_capped(source)
    except FileNotFoundError:
        raise ScenarioError(
            f"{path}: no such scenario file or built-in scenario{_suggest_builtin(str(path))} "
            "(eventswarm scenarios lists them)"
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
    check_nesting(data, str(path))
    return data, path.stem


def _read_capped(source: Path | Traversable) -> bytes:
    """Read a scenario file, refusing one larger than :data:`MAX_FILE_BYTES` before parsing it."""
    with source.open("rb") as fh:
        raw = fh.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{source}: larger than {MAX_FILE_BYTES:,} bytes; not a scenario file "
            "(parsing it would take minutes)"
        )
    return raw


def dump_scenario(scenario: Scenario, path: str | Path, seed: int | None = None) -> None:
    """Write a scenario as TOML (round trip: loading the file gives an equal scenario).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    path : str or Path
        Output file, overwritten.
    seed : int, optional
        Recorded as the top-level key ``seed`` (a run's ``config.toml``): see
        :func:`recorded_seed`.

    """
    data = scenario_to_dict(scenario)
    if seed is not None:
        data = {"seed": int(seed), **data}
    Path(path).write_text(tomli_w.dumps(data), encoding="utf-8")
