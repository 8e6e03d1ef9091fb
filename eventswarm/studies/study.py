"""Studies: a scenario, seeds, fixed overrides and grids of values, expanded into runs.

A study is written on the command line (``eventswarm sweep SCENARIO --grid
KEY=V1,V2 --seeds K --set KEY=VALUE``) or as a study file, a TOML file with a
``[study]`` table::

    [study]
    scenario = "paper-obstacle.toml"      # or a list of scenario files
    seeds = 3                             # seeds 0, 1, 2; or a list [3, 7, 11]
    set = { "swarm.n" = 100 }             # applied to every run

    [[study.grid]]                        # one grid: the product of its keys
    label = "loss"
    "radio.loss" = [0.0, 0.1, 0.3]

    [[study.grid]]                        # the study is the union of its grids
    label = "airtime"
    "radio.airtime" = [0.001, 0.01]
    "radio.collisions" = [true]

Scenario paths are relative to the study file. Every grid point is run with
every seed (common random numbers: the same seeds at every point), and the run
of a point with seed ``S`` is the run of ``eventswarm run SCENARIO --seed S``
with the study's ``set`` followed by the point's values as ``--set``
overrides. :func:`eventswarm.studies.runs.expand` resolves and validates every
point before anything runs, so bad input fails at once.

This module holds the study itself (:class:`Study`, :class:`Run`) and its
grammar on the command line and in a study file; :mod:`eventswarm.studies.runs`
expands it into runs.
"""

from __future__ import annotations

import numbers
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from eventswarm.config.catalog import find_builtin
from eventswarm.config.convert import MAX_FILE_BYTES, check_nesting, is_free_key, parse_value
from eventswarm.config.scenario import (
    ScenarioError,
    check_seed,
    flat_keys,
    suggest_key,
)

__all__ = [
    "MAX_POINTS",
    "MAX_RUNS",
    "Run",
    "Study",
    "StudyError",
    "flatten",
    "is_study_file",
    "load_study",
    "locate",
    "parse_grid",
    "parse_seeds",
    "study_from_args",
    "study_from_grid",
    "toml_text",
]

#: Keys of a ``[[study.grid]]`` table that are not scenario keys.
_GRID_META = ("label",)


class StudyError(ValueError):
    """An invalid study: unknown key, empty grid, no seeds, a point that does not validate.

    The message is always one line.
    """

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


@dataclass(frozen=True)
class Study:
    """A study, as written by its author (before expansion).

    Attributes
    ----------
    scenarios : tuple of Path
        Scenario files, absolute. More than one makes ``scenario`` a grid
        axis, whose values are the scenarios' names.
    seeds : tuple of int
        Seeds, the same at every grid point.
    overrides : tuple of str
        ``KEY=VALUE`` overrides applied to every run, before the grid values.
    grids : tuple of dict
        Each maps dotted keys to their list of values; a grid is the product
        of its keys, the study the union of its grids. An empty dict is a
        single point (the scenario as it is).
    labels : tuple of str
        One label per grid, the ``grid`` column of the results table.
    plot : dict
        Defaults of ``eventswarm plot`` for this study (``x``, ``y``, ``hue``, ``col``).
    """

    scenarios: tuple[Path, ...]
    seeds: tuple[int, ...]
    overrides: tuple[str, ...] = ()
    grids: tuple[dict[str, list[Any]], ...] = ({},)
    labels: tuple[str, ...] = ("grid0",)
    plot: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Run:
    """One run of an expanded study.

    Attributes
    ----------
    run_id : str
        Its directory name under ``DIR/runs``: readable and deterministic.
    grid : str
        Label of the grid it comes from.
    point : dict
        Grid key to value (``scenario`` to the scenario's name).
    seed : int
        Its seed.
    config : dict
        The resolved scenario (:func:`eventswarm.config.scenario.scenario_to_dict`):
        what a worker rebuilds the run from.
    """

    run_id: str
    grid: str
    point: dict[str, Any]
    seed: int
    config: dict[str, Any]


# --------------------------------------------------------------------------- #
# Parsing
# --------------------------------------------------------------------------- #


def parse_grid(item: str) -> tuple[str, list[Any]]:
    """Parse ``KEY=V1,V2,...`` of ``--grid``.

    The values are read as the items of a TOML array (so ``nest.center=[0.5,1],[0.6,1]``
    gives two lists); if that fails they are split at commas and each is read
    as a TOML value or else a bare string (``policy=self-guided,random-walk``).

    Raises
    ------
    StudyError
        On a missing ``=``, an empty key or no values.
    """
    if "=" not in item:
        raise StudyError(f"malformed grid {item!r}: expected KEY=V1,V2,...")
    key, _, text = item.partition("=")
    key = key.strip()
    if not key:
        raise StudyError(f"malformed grid {item!r}: empty key")
    if not text.strip():
        raise StudyError(f"grid {key}: no values")
    try:
        values = tomllib.loads(f"v = [{text}]")["v"]
    except tomllib.TOMLDecodeError:
        values = [parse_value(v) for v in text.split(",") if v.strip()]
    if not values:
        raise StudyError(f"grid {key}: no values")
    return key, list(values)


def parse_seeds(spec: int | str | Sequence[int]) -> tuple[int, ...]:
    """Seeds from ``K`` (seeds 0 … K−1) or an explicit list (``"3,7,11"`` or ``[3, 7, 11]``).

    Raises
    ------
    StudyError
        On zero seeds, negative or repeated seeds, or text that is not integers.
    """
    if isinstance(spec, str):
        text = spec.strip()
        try:
            if "," in text:
                seeds: tuple[int, ...] = tuple(int(s) for s in text.split(",") if s.strip())
            else:
                count = int(text)
        except ValueError:
            raise StudyError(
                f"seeds: expected a count K or a list like 3,7,11, got {spec!r}"
            ) from None
        if "," not in text:
            return parse_seeds(count)
    elif isinstance(spec, bool) or not isinstance(spec, numbers.Integral | Sequence):
        # A float (2.0, 7.9), a flag: neither a count nor a list, whatever it rounds to.
        raise StudyError(f"seeds: expected a count or a list of integers, got {spec!r}")
    elif isinstance(spec, numbers.Integral):
        count = int(spec)
        if count < 0:
            raise StudyError(f"seeds: a count must be >= 1, got {count}")
        if count > MAX_RUNS:
            raise StudyError(f"seeds: at most {MAX_RUNS:,} seeds, got {count:,}")
        seeds = tuple(range(count))
    else:
        # A list is the seeds themselves, even of one element ([3] is seed 3).
        if not all(isinstance(s, numbers.Integral) and not isinstance(s, bool) for s in spec):
            raise StudyError(f"seeds: expected a list of integers, got {list(spec)!r}")
        seeds = tuple(int(s) for s in spec)
    if not seeds:
        raise StudyError("seeds: zero seeds, nothing to run")
    if any(s < 0 for s in seeds):
        raise StudyError(f"seeds: must be >= 0, got {list(seeds)}")
    for s in seeds:
        try:
            check_seed(s, "seeds")
        except ScenarioError as exc:
            raise StudyError(str(exc)) from None
    if len(seeds) > MAX_RUNS:
        raise StudyError(f"seeds: at most {MAX_RUNS:,} seeds, got {len(seeds):,}")
    if len(set(seeds)) != len(seeds):
        raise StudyError(f"seeds: repeated seed in {list(seeds)}")
    return seeds


#: Most runs in a study, counted before it is expanded.
MAX_RUNS = 100_000
#: Most scenarios a study validates (scenario files x grid points), counted before it is
#: expanded: each is loaded and validated (a few ms), the seeds of a point are not.
MAX_POINTS = 1_000


def flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Turn nested TOML tables into dotted keys (``{"radio": {"loss": x}}`` to ``{"radio.loss": x}``)."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        if isinstance(v, Mapping):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _check_key(key: str, where: str) -> None:
    keys = flat_keys()
    if key == "scenario":
        raise StudyError(
            f"{where}: 'scenario' is not a grid key; list several scenario files instead"
        )
    if key not in keys and not is_free_key(key):
        # The same suggestion as an unknown key of --set gets.
        raise StudyError(f"{where}: unknown key '{key}'{suggest_key(key, list(keys))}")


def _check_grid(grid: Mapping[str, Any], where: str) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {}
    for key, values in grid.items():
        _check_key(key, where)
        if not isinstance(values, list):
            raise StudyError(f"{where}: {key}: expected a list of values, got {values!r}")
        if not values:
            raise StudyError(f"{where}: {key}: empty list of values")
        out[key] = list(values)
    return out


def study_from_args(
    scenario: str | Path,
    grids: Sequence[str] = (),
    seeds: str | int | Sequence[int] = 1,
    overrides: Sequence[str] = (),
) -> Study:
    """Build the study of ``eventswarm sweep SCENARIO --grid ... --seeds ... --set ...``.

    Repeated ``--grid`` options make one grid: their product.
    """
    grid: dict[str, list[Any]] = {}
    for item in grids:
        key, values = parse_grid(item)
        if key in grid:
            raise StudyError(f"grid {key}: given twice")
        grid[key] = values
    return study_from_grid(scenario, grid, seeds, overrides, where="--grid")


def study_from_grid(
    scenario: str | Path,
    grid: Mapping[str, Sequence[Any]],
    seeds: str | int | Sequence[int] = 1,
    overrides: Sequence[str] = (),
    where: str = "grid",
) -> Study:
    """Build the study of a scenario over ``grid``: dotted keys to the values they take (their product).

    The values are Python values (a list for a list-valued key such as
    ``nest.center``), as a study file's ``[[study.grid]]`` table holds them.
    """
    if not isinstance(grid, Mapping):
        raise StudyError(f"{where}: expected a table of keys and their values")
    values = {
        str(k): list(v) if isinstance(v, Sequence) and not isinstance(v, str) else v
        for k, v in grid.items()
    }
    return Study(
        scenarios=(locate(scenario).resolve(),),
        seeds=parse_seeds(seeds),
        overrides=tuple(overrides),
        grids=(_check_grid(values, where),),
        labels=("grid0",),
    )


def is_study_file(path: str | Path) -> bool:
    """Whether ``path`` is a TOML file with a ``[study]`` table (else it is a scenario)."""
    try:
        p = locate(path)
        if p.stat().st_size > MAX_FILE_BYTES:  # not parsed: load_scenario refuses it
            return False
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False
    return isinstance(data.get("study"), dict)


def locate(path: str | Path) -> Path:
    """Return ``path``, or the built-in file of that name when no such file exists.

    A study shipped with the package (``paper-study``) can so be named from any
    directory, as a built-in scenario can (:func:`eventswarm.config.catalog.find_builtin`).
    """
    p = Path(path)
    if p.exists():
        return p
    builtin = find_builtin(str(path))
    return Path(str(builtin)) if builtin is not None else p


def load_study(path: str | Path) -> Study:
    """Read a study file.

    Raises
    ------
    StudyError
        On unknown keys, missing ``scenario`` or ``seeds``, empty grids.
    """
    path = locate(path)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise StudyError(f"{path}: larger than {MAX_FILE_BYTES:,} bytes; not a study file")
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        check_nesting(data, str(path))
    except ScenarioError as exc:
        raise StudyError(str(exc)) from None
    except FileNotFoundError:
        raise StudyError(f"{path}: no such study file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(f"{path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{path}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise StudyError(f"{path}: tables or arrays nested too deeply") from None
    table = data.get("study")
    if not isinstance(table, dict):
        raise StudyError(f"{path}: no [study] table")
    unknown = set(table) - {"scenario", "seeds", "set", "grid", "plot"}
    if unknown:
        raise StudyError(f"{path}: unknown key 'study.{sorted(unknown)[0]}'")
    if "scenario" not in table:
        raise StudyError(f"{path}: study.scenario: required key missing")
    if "seeds" not in table:
        raise StudyError(f"{path}: study.seeds: required key missing")
    names = table["scenario"]
    names = [names] if isinstance(names, str) else names
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise StudyError(f"{path}: study.scenario: expected a file name or a list of them")
    overrides = []
    for key, value in flatten(table.get("set", {})).items():
        _check_key(key, f"{path}: study.set")
        overrides.append(f"{key}={toml_text(value)}")
    grids, labels = [], []
    for i, raw in enumerate(table.get("grid", [{}])):
        if not isinstance(raw, dict):
            raise StudyError(f"{path}: study.grid[{i}]: expected a table")
        label = raw.get("label", f"grid{i}")
        body = flatten({k: v for k, v in raw.items() if k not in _GRID_META})
        grids.append(_check_grid(body, f"{path}: study.grid[{i}]"))
        labels.append(str(label))
    if len(set(labels)) != len(labels):
        raise StudyError(f"{path}: study.grid: repeated label in {labels}")
    plot = table.get("plot", {})
    if not isinstance(plot, dict):
        raise StudyError(f"{path}: study.plot: expected a table")
    return Study(
        scenarios=tuple((path.parent / n).resolve() for n in names),
        seeds=_seeds_value(path, table["seeds"]),
        overrides=tuple(overrides),
        grids=tuple(grids),
        labels=tuple(labels),
        plot=dict(plot),
    )


def _seeds_value(path: Path, value: Any) -> tuple[int, ...]:
    """Return the seeds of ``study.seeds``: a TOML integer or array, never text ("3")."""
    if isinstance(value, str):
        raise StudyError(
            f"{path}: study.seeds: expected a count or a list of integers, got the text {value!r}"
        )
    try:
        return parse_seeds(value)
    except StudyError as exc:
        raise StudyError(f"{path}: study.{exc}") from None


def toml_text(value: Any) -> str:
    """``value`` as the one-line TOML text of an override (so ``--set`` parses it back to ``value``).

    Lists and tables are written inline (``[1, 2]``, ``{ kind = "blackout", at = 1.0 }``), so
    that a list of tables, such as a ``faults`` grid value, stays one value.
    """
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(k)} = {toml_text(v)}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    text = tomli_w.dumps({"v": value}).strip()
    return text.partition("=")[2].strip()


def _toml_key(key: str) -> str:
    if re.fullmatch(r"[A-Za-z0-9_-]+", key):
        return key
    return tomli_w.dumps({key: 0}).partition("=")[0].strip()
