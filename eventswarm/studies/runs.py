"""The runs of a study: its expansion into resolved, validated runs, their ids, and the resolved study's text.

:func:`expand` turns a :class:`~eventswarm.studies.study.Study` into its
:class:`~eventswarm.studies.study.Run` s in a fixed order, each named by
:func:`run_id`; :func:`resolve_study` is what ``eventswarm sweep`` expands (a
study file, or a scenario with grids); :func:`study_to_toml` writes
``DIR/study.toml``; :func:`scenario_of` rebuilds a run's scenario.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import tomli_w

from eventswarm.config.labels import value_label
from eventswarm.config.params import Scenario
from eventswarm.config.scenario import (
    ScenarioError,
    apply_overrides,
    load_scenario,
    read_scenario_data,
    scenario_from_dict,
    scenario_to_dict,
)
from eventswarm.studies.study import (
    MAX_POINTS,
    MAX_RUNS,
    Run,
    Study,
    StudyError,
    is_study_file,
    load_study,
    parse_seeds,
    study_from_args,
    toml_text,
)

__all__ = ["RUN_ID_MAX", "expand", "resolve_study", "run_id", "scenario_of", "study_to_toml"]


def _slug(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | str) or (isinstance(value, float) and math.isfinite(value)):
        text = str(value)
        # Never a leading ".": a run id is never hidden, nor a temporary name's prefix.
        if re.fullmatch(r"[A-Za-z0-9_+-][A-Za-z0-9._+-]*", text):
            return text
    # Lists, tables and odd strings: their short label (eventswarm.config.labels), made safe for a
    # file name, and a short digest that keeps the id unique.
    digest = hashlib.sha256(toml_text(value).encode()).hexdigest()[:6]
    text = value_label(value).replace("@", "-at").replace(" + ", "+").replace(" ", "-")
    text = re.sub(r"[^A-Za-z0-9._+-]+", "", text.replace("=", ""))[:60].strip("-.")
    return f"{text}-h{digest}" if text else f"h{digest}"


def run_id(point: Mapping[str, Any], seed: int) -> str:
    """Directory name of a run: its grid values and seed, e.g. ``swarm.n=49_policy=random-walk_seed=3``.

    ``scenario`` contributes its value alone (``paper-open_swarm.n=49_seed=0``).
    An id that would be longer than :data:`RUN_ID_MAX` bytes (many grid keys) keeps
    its first values, then a digest of all of them, then the seed
    (``radio.loss=0.1_…-h1a2b3c4d_seed=0``): a file name takes at most 255 bytes.
    """
    parts = []
    for key, value in point.items():
        parts.append(_slug(value) if key == "scenario" else f"{key}={_slug(value)}")
    values, tail = "_".join(parts), f"seed={seed}"
    if len(values) + len(tail) + 1 > RUN_ID_MAX:
        digest = hashlib.sha256(values.encode()).hexdigest()[:8]
        values = f"{values[: RUN_ID_MAX - len(tail) - 12]}-h{digest}"
    return "_".join([*([values] if values else []), tail])


#: Longest run id [bytes]: under the 255 of a file name, with room for a temporary name's prefix.
RUN_ID_MAX = 200


def _product(grid: Mapping[str, list[Any]]) -> list[dict[str, Any]]:
    points: list[dict[str, Any]] = [{}]
    for key, values in grid.items():
        points = [{**p, key: v} for p in points for v in values]
    return points


def _scenario_name(path: Path) -> str:
    sc, _ = load_scenario(path)
    return sc.name


def expand(study: Study) -> tuple[list[Run], list[str]]:
    """Every run of ``study``, resolved and validated, in a fixed order.

    The order is: scenario, grid, point (the last key varies fastest), seed.
    A point that two grids share is run once, under the first grid's label.

    Returns
    -------
    runs : list of Run
    warnings : list of str
        The distinct warnings of the resolved scenarios.

    Raises
    ------
    StudyError
        If a point does not validate (unknown key, wrong type, value out of
        range), naming the point.
    """
    points = len(study.scenarios) * sum(math.prod(map(len, g.values())) for g in study.grids)
    if points > MAX_POINTS:
        raise StudyError(
            f"the study has {points:,} grid points (grid values x scenarios), each a scenario "
            f"to validate; at most {MAX_POINTS:,} (more seeds cost nothing to validate)"
        )
    count = points * len(study.seeds)
    if count > MAX_RUNS:
        raise StudyError(
            f"the study has {count:,} runs (grid points x seeds x scenarios); at most {MAX_RUNS:,}"
        )
    runs: list[Run] = []
    warnings: list[str] = []
    seen: set[str] = set()
    multi = len(study.scenarios) > 1
    named: dict[str, Path] = {}
    for path in study.scenarios:
        try:
            name = _scenario_name(path)
            # Read once, validated at every point (reading is half the cost of a point).
            data, stem = read_scenario_data(path)
        except ScenarioError as exc:
            raise StudyError(str(exc)) from None
        if name in named:
            # The scenario's name is its value in the grid and in the run ids: two would merge.
            raise StudyError(
                f"study.scenario: {named[name]} and {path} are both named {name!r}; "
                "a study tells its scenarios apart by name: give each its own name"
            )
        named[name] = path
        for grid, label in zip(study.grids, study.labels, strict=True):
            for values in _product(grid):
                point = {"scenario": name, **values} if multi else dict(values)
                sets = [f"{k}={toml_text(v)}" for k, v in values.items()]
                try:
                    sc, warns = scenario_from_dict(
                        apply_overrides(data, [*study.overrides, *sets]), name=stem
                    )
                except ScenarioError as exc:
                    where = ", ".join(sets) or "the scenario"
                    raise StudyError(f"{where}: {exc}") from None
                warnings += [w for w in warns if w not in warnings]
                config = scenario_to_dict(sc)
                for seed in study.seeds:
                    rid = run_id(point, seed)
                    if rid in seen:
                        continue
                    seen.add(rid)
                    runs.append(Run(rid, label, point, seed, config))
    return runs, warnings


def study_to_toml(study: Study, runs: Sequence[Run]) -> str:
    """Write the resolved study as the text of ``DIR/study.toml``.

    It holds the study (scenario paths, seeds, overrides, grids), and a digest
    of every run's id and resolved configuration, so that a sweep started
    into the same directory with anything different is recognised.
    """
    digest = hashlib.sha256()
    for r in runs:
        digest.update(r.run_id.encode())
        digest.update(tomli_w.dumps(r.config).encode())
    data: dict[str, Any] = {
        "study": {
            "scenario": [str(p) for p in study.scenarios],
            "seeds": list(study.seeds),
            "set": list(study.overrides),
            "grid": [{"label": lab, **g} for lab, g in zip(study.labels, study.grids, strict=True)],
            "runs": len(runs),
            "digest": digest.hexdigest(),
        }
    }
    if study.plot:
        data["study"]["plot"] = study.plot
    return tomli_w.dumps(data)


def scenario_of(run: Run) -> Scenario:
    """Rebuild a run's scenario from its resolved configuration."""
    sc, _ = scenario_from_dict(run.config)
    return sc


def resolve_study(
    path: str | Path,
    grids: Sequence[str] = (),
    seeds: str | int | Sequence[int] | None = None,
    overrides: Sequence[str] = (),
) -> tuple[Study, list[Run], list[str]]:
    """Build the study of a study file, or of a scenario with grids, and expand it.

    What ``eventswarm sweep PATH --grid ... --seeds ... --set ...`` runs:
    a study file keeps its own grids (``grids`` must then be empty), takes
    ``seeds`` instead of its own when given, and applies ``overrides`` after
    its own.

    Returns
    -------
    study : Study
    runs : list of Run
        Its expansion (:func:`expand`).
    warnings : list of str
        The scenarios' warnings, once each.

    Raises
    ------
    StudyError
        If ``path`` is a study file and ``grids`` are given, or anything of
        the study is invalid.
    """
    if is_study_file(path):
        if grids:
            raise StudyError(
                "--grid cannot be combined with a study file; edit its [[study.grid]] tables"
            )
        st = load_study(path)
        st = dataclasses.replace(
            st,
            seeds=parse_seeds(seeds) if seeds is not None else st.seeds,
            overrides=(*st.overrides, *overrides),
        )
    else:
        st = study_from_args(path, grids, seeds if seeds is not None else 1, overrides)
    runs, warnings = expand(st)
    return st, runs, warnings
