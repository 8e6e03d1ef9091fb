"""A run on disk: :class:`RunResult` written as a run directory, and read back.

:func:`write_run` stores a run as a run directory and :func:`read_run` reads
one back; :func:`load_run` reads one for the viewers (``graph``, ``animate``,
``view``, ``plot RUN``), checking first what they need and naming in one line
what is wrong. The files of a run directory are a stable contract, documented
in ``docs/outputs.md``:

``config.toml``
    the resolved scenario, every key explicit, and the run's ``seed``;
``metrics.json``
    flat, dotted keys (:mod:`eventswarm.config.metric_keys`);
``timeseries.parquet``
    one row per ``run.sample_every`` seconds;
``trips.parquet``
    every change of state (releases included);
``robots.parquet``
    one row per robot: final state, packets sent, receptions by outcome;
``snapshots.npz``
    positions, headings, states, weights and guide vectors every
    ``run.snapshot_every`` seconds;
``beacons.parquet``
    every change of the beacon set and every move of a beacon (time, robot,
    kind, position);
``links.parquet``
    with ``run.log_links``: one row per reception (time, sender, receiver, cause);
``final.png``
    the swarm at the end of the run, drawn by the caller's ``picture``;
``manifest.json``
    written last: the size and SHA-256 of every other file
    (:mod:`eventswarm.rundir.manifest`).

The directory is written whole beside its place and swapped in
(:mod:`eventswarm.rundir.swap`).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import dump_scenario, load_scenario, scenario_to_dict
from eventswarm.rundir.manifest import (
    MANIFEST,
    is_replaceable,
    problem,
    read_identity,
    run_identity,
    write_manifest,
)
from eventswarm.rundir.swap import RunDirError, check_target, remove_leftovers, swap_in, temp_path

__all__ = [
    "BEACON_COLUMNS",
    "Drawer",
    "PictureWarning",
    "RunInputError",
    "RunResult",
    "check_contents",
    "check_run",
    "check_run_dir",
    "load_run",
    "read_run",
    "write_run",
]


@dataclass
class RunResult:
    """Everything one run produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario run.
    seed : int
        Its seed.
    metrics : dict
        The content of ``metrics.json``.
    timeseries : pandas.DataFrame
        One row per sample.
    trips : pandas.DataFrame
        The trip log: columns ``t``, ``robot``, ``from``, ``to``.
    snapshots : dict of ndarray
        Stacked snapshots and their times ``t``.
    robots : pandas.DataFrame
        Per-robot counters (packets sent, receptions by outcome, final state).
    links : pandas.DataFrame or None
        Per-reception table when ``run.log_links`` is on.
    beacons : pandas.DataFrame or None
        The beacon record: columns ``t``, ``robot``, ``kind``, ``x``, ``y``
        (``None`` for run directories written before it existed).
    """

    scenario: Scenario
    seed: int
    metrics: dict[str, Any]
    timeseries: pd.DataFrame
    trips: pd.DataFrame
    snapshots: dict[str, np.ndarray]
    robots: pd.DataFrame
    links: pd.DataFrame | None = None
    beacons: pd.DataFrame | None = None


#: What draws ``final.png``: called with the run and the path of the picture.
#: The callers that draw (the CLI, :func:`eventswarm.write_run`, a sweep with
#: pictures) hand in :func:`eventswarm.figures.state.draw_final`; the store
#: itself draws nothing, so that it needs no plotting library.
Drawer = Callable[[RunResult, Path], object]


class PictureWarning(UserWarning):
    """``final.png`` could not be drawn; the run directory holds everything else."""


class RunInputError(ValueError):
    """A run directory, or a time asked of it, that the beacon graph cannot use."""


def write_run(
    result: RunResult, out: str | Path, picture: Drawer | None = None, snapshots: bool = True
) -> Path:
    """Write ``result`` as a run directory ``out`` (created if needed) and return its path.

    ``picture``, when given, draws ``final.png`` (best effort: a picture that
    fails warns with :class:`PictureWarning` and the run is written without
    it); ``snapshots`` writes ``snapshots.npz``. Sweeps leave both out by
    default to keep thousands of runs small. The directory is written under a
    temporary name beside ``out``, ends with ``manifest.json`` (which names
    the run: scenario, its digest, seed), and replaces ``out`` whole: an
    earlier run directory there is removed only once this one is complete,
    and none of its files survive. Only a run directory this package wrote is
    ever replaced (:func:`eventswarm.rundir.manifest.is_replaceable`);
    temporary directories that killed writers left beside ``out`` are removed.

    Raises
    ------
    eventswarm.rundir.swap.RunDirError
        If ``out`` exists and is not a run directory this package wrote, or
        cannot be written. Should such a directory appear at ``out`` while the
        run is written, the run is kept beside it, and the message says where.
    """
    # Written whole beside its final place, then swapped in: the directory holds
    # this run and nothing of an earlier one (see eventswarm.rundir.swap).
    final = check_target(out)
    final.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(final.parent)  # of writers killed before they were done
    tmp = temp_path(final)
    tmp.mkdir()
    try:
        _write_files(result, tmp, picture, snapshots)
        write_manifest(tmp, run_identity(scenario_to_dict(result.scenario), result.seed))
        try:
            swap_in(tmp, final, replaceable=is_replaceable)
        except RunDirError as exc:
            # Known only now (something appeared at ``out``): the run is kept beside it.
            kept = final.with_name(f"{final.name}-{secrets.token_hex(4)}")
            os.rename(tmp, kept)
            raise RunDirError(f"{exc}; the run was written to {kept} instead") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def _write_files(result: RunResult, out: Path, picture: Drawer | None, snapshots: bool) -> None:
    dump_scenario(result.scenario, out / "config.toml", seed=result.seed)
    with open(out / "metrics.json", "w", encoding="utf-8") as fh:
        json.dump(result.metrics, fh, indent=2, sort_keys=True)
        fh.write("\n")
    result.timeseries.to_parquet(out / "timeseries.parquet", index=False)
    result.trips.to_parquet(out / "trips.parquet", index=False)
    result.robots.to_parquet(out / "robots.parquet", index=False)
    if result.links is not None:
        result.links.to_parquet(out / "links.parquet", index=False)
    if result.beacons is not None:
        result.beacons.to_parquet(out / "beacons.parquet", index=False)
    if snapshots:
        np.savez_compressed(out / "snapshots.npz", **result.snapshots)  # type: ignore[arg-type]
    if picture is not None:
        _draw_final(picture, result, out / "final.png")


def _draw_final(picture: Drawer, result: RunResult, path: Path) -> None:
    """Draw ``final.png`` with ``picture``, best effort: a picture that fails never loses the run."""
    try:
        picture(result, path)
    except Exception as exc:  # any drawing failure: the data are written, the picture is not
        path.unlink(missing_ok=True)
        warnings.warn(
            PictureWarning(
                f"final.png not drawn ({type(exc).__name__}: {' '.join(str(exc).split())}); "
                "the run directory holds everything else"
            ),
            stacklevel=2,
        )


def read_run(path: str | Path) -> RunResult:
    """Read a run directory written by :func:`write_run` (``eventswarm run``, or a sweep's run).

    ``snapshots`` is empty for a run directory written without ``snapshots.npz``
    (a sweep's run without ``--snapshots``).

    Raises
    ------
    eventswarm.rundir.swap.RunDirError
        If ``path`` is not a complete run directory (no such directory, or
        :func:`eventswarm.rundir.manifest.problem` says what is wrong: a sweep's
        failed run has no results).
    """
    path = Path(path)
    if not path.is_dir():
        raise RunDirError(f"{path}: no such run directory")
    if (why := problem(path)) is not None:
        raise RunDirError(f"{path} is not a complete run directory: {why}")
    for name in ("config.toml", "metrics.json", "timeseries.parquet"):
        if not (path / name).is_file():  # a sweep's failed run: complete, without results
            raise RunDirError(f"{path}: not a run directory with results (no {name})")
    scenario, _ = load_scenario(path / "config.toml")
    with open(path / "metrics.json", encoding="utf-8") as fh:
        m = json.load(fh)
    snaps: dict[str, np.ndarray] = {}
    if (path / "snapshots.npz").is_file():
        with np.load(path / "snapshots.npz") as npz:
            snaps = {k: npz[k] for k in npz.files}
    links_path = path / "links.parquet"
    beacons_path = path / "beacons.parquet"
    return RunResult(
        scenario=scenario,
        seed=int(m["seed"]),
        metrics=m,
        timeseries=pd.read_parquet(path / "timeseries.parquet"),
        trips=pd.read_parquet(path / "trips.parquet"),
        snapshots=snaps,
        robots=pd.read_parquet(path / "robots.parquet"),
        links=pd.read_parquet(links_path) if links_path.exists() else None,
        beacons=pd.read_parquet(beacons_path) if beacons_path.exists() else None,
    )


def check_run_dir(path: str | Path) -> Path:
    """Check that ``path`` is a run directory whose files are those its manifest lists.

    What every viewer (``graph``, ``animate``, ``view``, ``plot RUN``) checks
    first, before it reads a file: the manifest's word on the directory
    (:func:`eventswarm.rundir.manifest.problem`), so a garbled or foreign file is named
    in one line instead of failing deep in its reader. A directory without
    eventswarm's manifest (a foreign one, or one written by a version before
    manifests named their run) is not read: its ``config.toml`` runs it again.

    Raises
    ------
    RunInputError
        If ``path`` is not a run directory, or differs from its manifest.
    """
    path = Path(path)
    if not path.is_dir():
        raise RunInputError(f"{path} is not a run directory (no such directory)")
    if not (path / "config.toml").is_file() or not (path / "metrics.json").is_file():
        raise RunInputError(f"{path} is not a run directory (no config.toml and metrics.json)")
    if (why := problem(path)) is not None:
        if not (path / MANIFEST).exists() or read_identity(path) is None:
            raise RunInputError(
                f"{path} is not a run directory written by eventswarm ({why}); "
                f"`eventswarm run {path / 'config.toml'}` runs it again"
            )
        raise RunInputError(f"{path} is damaged: {why}")
    return path


def load_run(path: str | Path) -> RunResult:
    """Read a run directory for the beacon graph and the viewers, checking what they need.

    Parameters
    ----------
    path : str or Path
        A run directory written by ``eventswarm run``.

    Returns
    -------
    RunResult

    Raises
    ------
    RunInputError
        If ``path`` is not a run directory, has no snapshots or no beacon record,
        or is damaged (a file that differs from its manifest, cannot be read,
        or holds what a run does not write).
    """
    path = check_run_dir(path)
    if not (path / "snapshots.npz").is_file():
        raise RunInputError(
            f"{path} has no snapshots.npz (the swarm over time): sweeps leave it out unless run "
            "with `eventswarm sweep --snapshots`; for smooth playback in `view` and `animate`, "
            "run with `--set run.snapshot_every=1`"
        )
    if not (path / "beacons.parquet").is_file():
        raise RunInputError(
            f"{path} has no beacon record (beacons.parquet): rerun it with this version"
        )
    try:
        run = read_run(path)
    except Exception as exc:  # a truncated file raises whatever its reader raises
        raise RunInputError(f"{path}: cannot read it: {type(exc).__name__}: {exc}") from None
    check_contents(run, str(path))
    return run


#: Columns of the beacon record (``beacons.parquet``) that the graph replays.
BEACON_COLUMNS = ("t", "robot", "kind", "x", "y")
#: Arrays of ``snapshots.npz`` and their shapes after the time axis (n robots).
_SNAPSHOT_SHAPES = {"pos": (2,), "state": (), "weights": (2,), "guides": (2, 2)}


def check_run(run: RunResult, name: str = "the run") -> None:
    """Raise :class:`RunInputError` if ``run`` has no snapshots or no beacon record."""
    snaps = run.snapshots
    if snaps.get("t") is None or len(snaps["t"]) == 0 or "state" not in snaps:
        raise RunInputError(f"{name} has no snapshots")
    if run.beacons is None:
        raise RunInputError(
            f"{name} has no beacon record (beacons.parquet): rerun it with this version"
        )


def check_contents(run: RunResult, name: str = "the run") -> None:
    """Raise :class:`RunInputError` if a run read from disk holds what no run writes.

    What a garbled or foreign file can hold and a manifest cannot vouch for
    (a directory without one): every array of a snapshot present, with one
    row per snapshot and one entry per robot; times finite and ascending;
    positions, weights and guide vectors finite (a run never records NaN
    there); a time series with its column ``t``; a beacon record with the
    columns :data:`BEACON_COLUMNS`. Called by :func:`load_run`, once per read:
    a run simulated in this process is not checked again.
    """
    check_run(run, name)
    snaps = run.snapshots
    t = np.asarray(snaps["t"])
    if t.ndim != 1 or not np.issubdtype(t.dtype, np.number):
        raise RunInputError(
            f"{name}: snapshots.npz is not a run's snapshots (its times are not a list)"
        )
    n = np.shape(snaps["state"])[1:2]
    for key, tail in _SNAPSHOT_SHAPES.items():
        arr = snaps.get(key)
        if (
            arr is None
            or np.shape(arr) != (len(t), *n, *tail)
            or not np.issubdtype(np.asarray(arr).dtype, np.number)
        ):
            raise RunInputError(f"{name}: snapshots.npz is not a run's snapshots ({key!r})")
        if key != "state" and not np.isfinite(arr).all():
            raise RunInputError(f"{name}: snapshots.npz is damaged: {key} is not finite")
    if not np.isfinite(t).all() or np.any(np.diff(t) < 0):
        raise RunInputError(
            f"{name}: snapshots.npz is damaged: its times are not finite and ascending"
        )
    if run.timeseries is None or "t" not in run.timeseries.columns:
        raise RunInputError(f"{name}: timeseries.parquet is not a run's time series (no column t)")
    assert run.beacons is not None  # check_run
    lacking = [c for c in BEACON_COLUMNS if c not in run.beacons.columns]
    if lacking:
        raise RunInputError(
            f"{name}: beacons.parquet is not a beacon record (no column {', '.join(lacking)})"
        )
