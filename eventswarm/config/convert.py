"""Scenario data as TOML reads it ↔ the frozen dataclasses of :mod:`eventswarm.config.params`.

Every key is addressed by its dotted name ``<section>.<field>`` (e.g.
``radio.loss``); :func:`flat_keys` lists them, derived from the dataclasses.
The conversion checks every type and names the dotted key of what is wrong,
in one line (:class:`ScenarioError`), with the nearest known key when a key
is unknown.

The conversion is written here rather than delegated to cattrs or pydantic:
the parameters are plain frozen dataclasses (documented with the paper's
symbols and units, read by the kernels' set-up code), and what a user needs
from the conversion is a one-line message naming the dotted key and the
nearest valid one, which either library would have to be wrapped to give.
"""

from __future__ import annotations

import dataclasses
import difflib
import reprlib
import tomllib
import typing
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any

from eventswarm.config.params import Scenario

__all__ = [
    "ScenarioError",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "build",
    "check_nesting",
    "flat_keys",
    "is_free_key",
    "key_types",
    "parse_value",
    "scenario_to_dict",
    "show",
    "suggest",
    "suggest_key",
    "unknown_key",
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


#: Most levels of tables and arrays in a scenario or study (the deepest key of a scenario,
#: a vertex of an obstacle, is 5 levels down); deeper data is refused before it is copied.
MAX_DEPTH = 32
#: Largest scenario or study file read [bytes]: 1000 obstacle vertices take some 40 kB.
MAX_FILE_BYTES = 1_000_000


def check_nesting(data: Any, where: str, limit: int = MAX_DEPTH) -> None:
    """Refuse ``data`` nested more than ``limit`` levels deep, without recursing.

    ``copy.deepcopy`` and the conversion recurse once per level, so data nested
    thousands of levels deep (``[a.a.a....]``) would end in a ``RecursionError``.

    Raises
    ------
    ScenarioError
        Naming ``where`` and the limit.
    """
    stack = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if depth > limit:
            raise ScenarioError(
                f"{where}: tables or arrays nested too deeply (more than {limit} levels)"
            )
        if isinstance(value, Mapping):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list | tuple):
            stack.extend((v, depth + 1) for v in value)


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
def key_types() -> dict[str, Any]:
    """Return every dotted scenario key with its type hint (cached: the dataclasses do not change)."""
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

    Derived from the dataclasses of :mod:`eventswarm.config.params` with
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
    return dict(key_types())


#: Names a user may guess for a key, and the key they mean (suggested when unknown).
_KEY_ALIASES = {
    "n": "swarm.n",
    "n_robots": "swarm.n",
    "robots": "swarm.n",
    "num_robots": "swarm.n",
    "duration": "run.duration",
    "loss": "radio.loss",
    "range": "radio.range",
}


def suggest_key(key: str, candidates: Sequence[str]) -> str:
    """`` (did you mean '...'?)`` for an unknown key, or ``""``: what ``--set`` and ``--grid`` say.

    Parameters
    ----------
    key : str
        The unknown key.
    candidates : sequence of str
        The valid keys.

    Returns
    -------
    str
        The hint, with a leading space, or ``""`` when nothing is close.
    """
    alias = _KEY_ALIASES.get(key)
    if alias is not None and alias in candidates:
        return f" (did you mean '{alias}'?)"
    hint = suggest(key, candidates)
    if hint or "." in key:
        return hint
    # A bare name that is the last part of exactly one dotted key (``airtime``).
    close = [c for c in candidates if c.split(".")[-1] == key]
    return f" (did you mean '{close[0]}'?)" if len(close) == 1 else ""


def suggest(key: str, candidates: Sequence[str]) -> str:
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


def unknown_key(key: str, candidates: Sequence[str], where: str = "") -> ScenarioError:
    """Return the error for an unknown ``key``, with the nearest of ``candidates``."""
    return ScenarioError(f"unknown key '{key}'{where}{suggest_key(key, candidates)}", key=key)


def _level_candidates(cls: type, prefix: str) -> list[str]:
    """Dotted names valid at and below the level of ``cls`` (for suggestions)."""
    names = [f"{prefix}{f.name}" for f in _fields(cls)]
    return names + [k for k in key_types() if k.startswith(prefix) and k not in names]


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


def show(value: Any) -> str:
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
        return ScenarioError(f"{key}: expected {_describe(hint)}, got {show(value)}", key=key)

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
        return build(hint, value, f"{key}.", base)
    if typing.get_origin(hint) is dict:
        return _free_table(value, key)
    raise TypeError(f"{key}: unsupported annotation {hint!r}")  # pragma: no cover


def _free_table(value: Any, key: str) -> dict[str, Any]:
    """Check a table whose keys the scenario does not know (``policy_params``): names to scalars.

    Its keys and types are checked later, against what the controller declares
    (:func:`eventswarm.config.policy.policy_values`).
    """
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{key}: expected a table, got {show(value)}", key=key)
    out: dict[str, Any] = {}
    for name, v in value.items():
        if not isinstance(v, bool | int | float | str):
            raise ScenarioError(
                f"{key}.{name}: expected a boolean, a number or a string, got {show(v)}",
                key=f"{key}.{name}",
            )
        out[str(name)] = v
    return out


def is_free_key(key: str) -> bool:
    """Whether ``key`` is one of a free table's (``policy_params.<name>``), valid in ``--set`` and ``--grid``."""
    head, dot, name = key.partition(".")
    return bool(dot) and name.isidentifier() and typing.get_origin(key_types().get(head)) is dict


def build(cls: type, data: Mapping[str, Any], prefix: str, base: Any = None) -> Any:
    """Build dataclass ``cls`` from a table, keeping ``base``'s values for missing keys."""
    hints = _hints(cls)
    fields = {f.name: f for f in _fields(cls)}
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        key = f"{prefix}{name}"
        if name not in fields:
            raise unknown_key(key, _level_candidates(cls, prefix))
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


def parse_value(text: str) -> Any:
    """Parse ``text`` as a TOML value (``1``, ``0.5``, ``"x"``, ``[1, 2]``, ``true``), or keep it as a bare string.

    The one reading of a ``VALUE`` on the command line, for ``--set`` and ``--grid`` alike.
    """
    try:
        parsed = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text.strip()
    if set(parsed) != {"v"}:
        return text.strip()
    return parsed["v"]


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
    if not plain["policy_params"]:
        # A scenario without them writes no empty table (its config.toml is as it was).
        del plain["policy_params"]
    return plain
