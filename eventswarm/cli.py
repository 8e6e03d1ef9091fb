"""The ``eventswarm`` command.

Thin by design: it parses arguments, calls the public API
(:mod:`eventswarm.config.scenario`, :mod:`eventswarm.run`) and prints. Bad input ends
with one line ``eventswarm: error: …`` on standard error and exit status 2,
never a traceback.
"""

from __future__ import annotations

import contextlib
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from eventswarm.api import write_run
from eventswarm.config.catalog import builtin_scenarios, describe, find_builtin
from eventswarm.config.scenario import ScenarioError, load_scenario
from eventswarm.metrics.recovery import COLLAPSE_SHARE
from eventswarm.run import simulate
from eventswarm.space.placement import PlacementError
from eventswarm.studies.lock import LockError, study_lock
from eventswarm.studies.study import Run, Study, StudyError
from eventswarm.studies.sweep import SweepError

__all__ = ["main"]

_SET_HELP = "Override a scenario key, e.g. --set radio.loss=0.1 (repeatable)."

# Options that several commands share, defined once.
_progress_option = click.option(
    "--progress/--no-progress", default=None, help="Progress bar [on when stderr is a terminal]."
)
_reach_option = click.option(
    "--reach",
    type=click.FloatRange(min=0.0, min_open=True),
    default=1.0,
    show_default=True,
    help="Edges join beacons within REACH times the range δ.",
)


def _deprecated(value: Any, old: str, new: str) -> Any:
    """Say in one line that ``old`` is an old spelling of ``new`` (when given); pass its value on."""
    if value is False:  # the flag's off form: --no-pictures is now --no-picture
        old, new = f"--no-{old[2:]}", f"--no-{new[2:]}"
    if value is not None:
        click.echo(f"eventswarm: note: {old} is now {new} (the old spelling still works)", err=True)
    return value


#: Highest ``animate --dpi``: 6 inches at 600 dpi is 3600 pixels, larger than any screen.
_MAX_DPI = 600.0

#: Where the warnings about the paper's assumptions are explained.
_ASSUMPTIONS_DOC = "docs/model.md §4.17"


def _load(path: str, overrides: Sequence[str], compact: bool = False) -> Any:
    scenario, warnings = load_scenario(path, overrides)
    _warn(warnings, path, compact)
    return scenario


def _warn(warnings: Sequence[str], path: str, compact: bool) -> None:
    """Print the scenario's warnings: in full (``validate``), or as one line with a pointer."""
    if not warnings:
        return
    from eventswarm.core.jit import end_progress_line

    end_progress_line()  # a first run's compile may have its progress line open
    if not compact:
        for w in warnings:
            click.echo(f"eventswarm: warning: {w}", err=True)
        return
    parts = []
    for w in warnings:
        # "nest.radius = 0.3 m < 2*... (outside paper Assumption 2.3: ...)" -> "nest.radius (2.3)"
        subject = w.split(" = ")[0].split()[-1]
        found = re.search(r"Assumption (\d+\.\d+)", w)
        parts.append(f"{subject} ({found[1]})" if found else subject)
    click.echo(
        f"eventswarm: warning: outside the paper's assumptions: {', '.join(parts)}; "
        f"in full: eventswarm validate {path}; why: {_ASSUMPTIONS_DOC}",
        err=True,
    )


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="eventswarm")
def cli() -> None:
    """Discrete-event simulator of a minimalistic self-guided foraging swarm."""


@cli.command()
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Seed of every random stream [the seed of a run's config.toml, else 0].",
)
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=_SET_HELP)
@click.option(
    "--out", type=click.Path(file_okay=False), default=None, help="Run directory [runs/NAME-seedN]."
)
@click.option("--picture/--no-picture", default=True, show_default=True, help="Draw final.png.")
@_progress_option
def run(
    scenario: str,
    seed: int | None,
    overrides: tuple[str, ...],
    out: str | None,
    picture: bool,
    progress: bool | None,
) -> None:
    """Run SCENARIO (a TOML file, or a built-in scenario's name) once and write its run directory."""
    from eventswarm.rundir.swap import RunDirError, check_target, default_run_dir
    from eventswarm.studies.study import is_study_file

    if is_study_file(scenario):
        raise click.UsageError(
            f"{scenario} is a study file (it has a [study] table), not a scenario; "
            f"run it with: eventswarm sweep {scenario} --out DIR"
        )
    sc = _load(scenario, overrides, compact=True)
    if seed is None:
        # A run's config.toml records its seed: running it again reproduces the run.
        from eventswarm.config.scenario import recorded_seed

        seed = recorded_seed(scenario)
    out_dir = Path(out) if out else default_run_dir(sc, seed, bool(overrides))
    try:  # before simulating: a run that cannot be written is not run
        check_target(out_dir)
    except RunDirError as exc:
        raise click.ClickException(str(exc)) from None
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    # A fault run is simulated twice, the second time without its faults (its twin).
    twice = bool(sc.faults) and sc.run.fault_twin
    with tqdm(
        total=sc.run.duration * (2 if twice else 1),
        unit="sim s",
        disable=not show,
        leave=False,
        desc=sc.name,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} sim s [{elapsed}<{remaining}]",
    ) as bar:
        result = simulate(sc, seed, progress=lambda t: bar.update(t - bar.n))
    import warnings

    from eventswarm.rundir.files import PictureWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PictureWarning)
        try:
            write_run(result, out_dir, picture=picture)
        except RunDirError as exc:  # known only once written; the message says where the run is
            raise click.ClickException(str(exc)) from None
    for w in caught:  # a picture that failed is one line; the run directory is complete
        click.echo(f"eventswarm: warning: {out_dir / 'final.png'}: {w.message}", err=True)
    click.echo(_summary(result.metrics, out_dir, result))


def _fmt(x: Any, unit: str = "", digits: int = 1) -> str:
    if x is None:
        return "n/a"
    return f"{x:.{digits}f}{unit}"


def _summary(m: dict[str, Any], out_dir: Path, result: Any = None) -> str:
    ratio = m["radio.delivery_ratio"]
    lines = [
        f"{m['scenario']} (seed {m['seed']}, {m['policy']}): {m['n']} robots, "
        f"{m['duration']:.0f} s simulated in {m['sim.wall_s']:.1f} s",
        f"  t_conv {_fmt(m['t_conv'], ' s')} | round trips {m['round_trips']:.1f} | navigation delay "
        f"{_fmt(m['navigation_delay.all'], ' s')} (all), {_fmt(m['navigation_delay.foragers'], ' s')} (foragers), "
        f"{_fmt(m['navigation_delay.per_agent'], ' s')} (per agent, {m['navigation_delay.per_agent_count']} robots)"
        f" | lower bound {_fmt(m['lower_bound.round_trip'], ' s')}",
        f"  beacons {m['beacons.final']} ({m['beacons.spurious']} spurious: {m['beacons.spurious_channel']} channel, "
        f"{m['beacons.spurious_motion']} motion, {m['beacons.spurious_other']} other) | foragers {m['foragers.final']}"
        f" | social entropy {_fmt(m['entropy.final_normalised'], '', 2)} of random",
        f"  radio: {m['radio.sent']} sent, {m['radio.in_range']} in range, "
        f"{_fmt(None if ratio is None else 100 * ratio, ' %')} delivered, {m['radio.collided']} collided, "
        f"{m['radio.lost']} lost, {m['radio.capped']} capped",
        *(_trip_rates(m, result) if result is not None else []),
        *(_effects(m, result) if result is not None else []),
        f"  wrote {out_dir}/",
    ]
    return "\n".join(lines)


def _effects(m: dict[str, Any], result: Any) -> list[str]:
    """Summary lines of what the extensions and the faults of a run did (none if it has neither)."""
    lines = []
    ext = result.scenario.extensions
    if ext.retire_after != float("inf") or ext.move_gain > 0:
        lines.append(
            f"  extensions: {m['beacons.retired']} beacons retired "
            f"({m['beacons.rebeaconed']} of them beacons again) | beacons moved "
            f"{m['beacons.moved_distance']:.2f} m in all"
        )
    killed = 0
    if result.beacons is not None and len(result.beacons):
        killed = int((result.beacons["kind"] == "killed").sum())
    parts = []
    for i in range(len(result.scenario.faults)):
        parts.append(_fault_effect(m, i))
    kinds = {f.kind for f in result.scenario.faults}
    if kinds & {"kill-beacons", "failures"}:
        parts.append(f"{killed} beacons killed")
    if parts:
        lines.append(f"  faults: {' | '.join(parts)}")
    lines.extend(_twin_note(m, len(result.scenario.faults)))
    return lines


def _trip_rates(m: dict[str, Any], result: Any) -> list[str]:
    """Summary line of the trip rate at the end against its peak, and of the stalled foragers."""
    if m.get("trips.rate_final") is None:
        return []
    run = result.scenario.run
    return [
        f"  trip rate {100 * m['trips.rate_final']:.1f} round trips per 100 s in the last "
        f"{run.rate_window:g} s (peak {100 * m['trips.rate_peak']:.1f}) | "
        f"{m['foragers.stalled']} of {m['foragers.final']} foragers without an arrival in the "
        f"last {run.stall_window:g} s"
    ]


def _twin_note(m: dict[str, Any], faults: int) -> list[str]:
    """Return a warning line when the fault-free twin lost its own path (``faults.<i>.twin_collapsed``)."""
    if not any(m.get(f"faults.{i}.twin_collapsed") for i in range(faults)):
        return []
    share = 100 * COLLAPSE_SHARE
    return [
        f"  the twin itself collapsed: its last trip rate is below {share:.0f} % of its peak, "
        "so the measures against it say little of the fault"
    ]


def _fault_effect(m: dict[str, Any], i: int) -> str:
    """Return what fault ``i`` cost the run, against its twin, as one summary phrase."""
    kind, at = m[f"faults.{i}.kind"], m[f"faults.{i}.at"]
    lost, share = m[f"faults.{i}.deficit"], m[f"faults.{i}.deficit_share"]
    back, recovered = m[f"faults.{i}.recovery_s"], m[f"faults.{i}.recovered"]
    text = f"{kind} at {at:g} s: "
    if lost is None:
        text += "no twin run (run.fault_twin = false)"
    else:
        # The deficit is negative when the run did more: say which, with the magnitude, and
        # the run's round trips after the fault against the twin's, signed run − twin.
        pct = "" if share is None else f" ({-100 * share:+.0f} %)"
        if lost == 0:
            text += "as many round trips as its twin"
        else:
            more = "fewer" if lost > 0 else "more"
            text += f"{abs(lost):g} {more} round trips than its twin{pct}"
    if kind == "move-target":
        done = (
            f"first round trip to the new target after {back:.1f} s"
            if recovered
            else ("no round trip to the new target by T")
        )
    elif recovered is None:
        return text
    else:
        done = f"recovered in {back:.1f} s" if recovered else "not recovered by T"
        kept = m.get(f"faults.{i}.level_share")
        if kept is not None:
            done += f", level {100 * kept:.0f} % of the time after the first window"
    return f"{text}, {done}"


@cli.command()
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=_SET_HELP)
def validate(scenario: str, overrides: tuple[str, ...]) -> None:
    """Check SCENARIO (or a study file and every run of it) without running it."""
    from eventswarm.studies.study import is_study_file

    if is_study_file(scenario):
        _, runs = _resolve_study(scenario, (), None, overrides)
        click.echo(f"{scenario}: ok (study of {len(runs)} runs)")
        return
    sc = _load(scenario, overrides)
    click.echo(
        f"{scenario}: ok ({sc.name}, policy {sc.policy}, {sc.swarm.n} robots, {sc.run.duration:g} s)"
    )


@cli.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--at", "at", type=float, default=None, help="Time [s] of the graph [the end of the run]."
)
@_reach_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object with dotted keys.")
@click.option(
    "--export",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the graph as GraphML (.graphml) or node-link JSON (.json).",
)
@click.option(
    "--picture", type=click.Path(dir_okay=False), default=None, help="Draw the graph as a PNG."
)
@click.option(
    "--colour",
    type=click.Choice(["f1", "f2"]),
    default="f1",
    show_default=True,
    help="Colour beacons in the picture by ω^{F₁} or ω^{F₂}.",
)
def graph(
    run_dir: str,
    at: float | None,
    reach: float,
    as_json: bool,
    export: str | None,
    picture: str | None,
    colour: str,
) -> None:
    """Analyse the beacon graph of RUN_DIR at one time: gradient, encoded path, convergence."""
    import json

    from eventswarm.graph.build import beacon_graph, summary
    from eventswarm.graph.export import write_graph
    from eventswarm.rundir.files import RunInputError, load_run

    try:
        run = load_run(run_dir)
        out = summary(run, at, reach)
        g = beacon_graph(run, at, reach, blocked=True) if export or picture else None
    except RunInputError as exc:
        raise click.ClickException(str(exc)) from None
    # The analysis is printed first: a bad export path does not lose it.
    click.echo(json.dumps(out) if as_json else _graph_table(run_dir, out))
    if export:
        try:
            write_graph(g, export)
        except ValueError as exc:
            raise click.ClickException(str(exc)) from None
    if picture:
        from eventswarm.figures.graph import plot_beacon_graph

        plot_beacon_graph(g, run.scenario, picture, "w1" if colour == "f1" else "w2")


def _graph_table(run_dir: str, m: dict[str, Any]) -> str:
    def path(reached: bool, end: str, length: float | None, ratio: float | None) -> str:
        if not reached:
            return f"not reached ({end})"
        return f"reached, {length:.2f} m ({_fmt(ratio, '', 2)} × shortest)"

    settled = m["convergence.time"]
    return "\n".join(
        [
            f"{run_dir} at t = {m['t']:g} s (ω and u from the snapshot at {m['snapshot_t']:g} s)",
            f"  beacons {m['beacons']} | edges {m['edges']} ({m['edges_blocked']} through obstacles left out)"
            f" | components {m['components']}"
            f" | coverage {100 * m['coverage']:.1f} % of free space",
            f"  gradient: Spearman ω^F1 ~ hops from S {_fmt(m['gradient.spearman_f1'], '', 2)},"
            f" ω^F2 ~ hops from T {_fmt(m['gradient.spearman_f2'], '', 2)} | falling edges"
            f" {_fmt(m['gradient.falling_share_f1'], '', 2)}, {_fmt(m['gradient.falling_share_f2'], '', 2)}",
            "  encoded path S→T: "
            + path(
                m["path.reaches_target"], m["path.end"], m["path.length"], m["path.length_ratio"]
            )
            + " | T→S: "
            + path(
                m["path.reaches_nest"],
                m["path.return_end"],
                m["path.return_length"],
                m["path.return_length_ratio"],
            ),
            "  convergence: "
            + (
                f"settled from {settled:g} s"
                if m["convergence.settled"]
                else "not settled (rates not below the tolerances for long enough by the end)"
            ),
        ]
    )


@cli.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--out",
    required=True,
    type=click.Path(dir_okay=False),
    help="Animation file (.gif, or .mp4 with ffmpeg).",
)
@click.option("--edges", is_flag=True, help="Draw the beacon graph's edges.")
@_reach_option
@click.option(
    "--fps",
    type=click.FloatRange(min=0.0, min_open=True),
    default=8.0,
    show_default=True,
    help="Frames (snapshots) per second.",
)
@click.option(
    "--dpi",
    type=click.FloatRange(min=10.0, max=_MAX_DPI),
    default=80.0,
    show_default=True,
    help="Resolution (the figure is 6 inches wide).",
)
@_progress_option
def animate(
    run_dir: str, out: str, edges: bool, reach: float, fps: float, dpi: float, progress: bool | None
) -> None:
    """Animate RUN_DIR from its snapshots, one frame per snapshot."""
    from tqdm import tqdm

    from eventswarm.figures.animation import animate_run
    from eventswarm.rundir.files import RunInputError, load_run

    try:
        run = load_run(run_dir)
    except RunInputError as exc:
        raise click.ClickException(str(exc)) from None
    show = sys.stderr.isatty() if progress is None else progress
    count = len(run.snapshots["t"])
    with tqdm(total=count, unit="frame", disable=not show, leave=False, desc="animate") as bar:
        try:
            animate_run(run, out, edges, fps, reach, dpi, progress=lambda k: bar.update(k - bar.n))
        except ValueError as exc:
            raise click.ClickException(str(exc)) from None
        except MemoryError:
            raise click.ClickException(
                f"--dpi {dpi:g}: {count} frames {6 * dpi:.0f} pixels wide do not fit in "
                "memory; choose a smaller --dpi"
            ) from None
    click.echo(f"wrote {out} ({count} frames)")


@cli.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="HTML file [RUN_DIR/view.html]."
)
@click.option("--open", "open_page", is_flag=True, help="Open the page in a web browser.")
@_reach_option
@click.option(
    "--max-frames",
    type=click.IntRange(min=2),
    default=500,
    show_default=True,
    help="Most snapshots shown; above, every k-th one.",
)
def view(run_dir: str, out: str | None, open_page: bool, reach: float, max_frames: int) -> None:
    """Write an interactive page of RUN_DIR: one HTML file that works offline."""
    from eventswarm.view.command import view_command

    view_command(run_dir, out, open_page, reach, max_frames)


@cli.command()
def scenarios() -> None:
    """List the built-in scenarios, one a line: name and description."""
    found = builtin_scenarios()
    width = max((len(name) for name in found), default=0)
    for name, res in found.items():
        click.echo(f"{name:<{width}}  {describe(res)}".rstrip())


def _resolve_study(
    path: str,
    grids: Sequence[str],
    seeds: str | None,
    overrides: Sequence[str],
    compact: bool = False,
) -> tuple[Study, list[Run]]:
    """Resolve the study of ``eventswarm sweep`` and print its warnings."""
    from eventswarm.studies.study import resolve_study

    st, runs, warnings = resolve_study(path, grids, seeds, overrides)
    _warn(warnings, path, compact)
    return st, runs


@cli.command()
@click.argument("study", metavar="SCENARIO", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), required=True, help="Sweep directory.")
@click.option(
    "--grid",
    "grids",
    multiple=True,
    metavar="KEY=V1,V2,...",
    help="Values of a key (repeatable: the product).",
)
@click.option(
    "--seeds",
    default=None,
    metavar="K|S1,S2,...",
    help="Seeds 0..K-1, or a list [1, or the study file's].",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a key in every run (repeatable).",
)
@click.option(
    "--workers",
    type=int,
    default=None,
    help="Local worker processes [every core].",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on the Dask cluster of this scheduler.",
)
@click.option(
    "--scheduler-file",
    default=None,
    metavar="PATH",
    type=click.Path(dir_okay=False),
    help="Run on the Dask cluster whose scheduler wrote this file (dask scheduler --scheduler-file).",
)
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=10.0,
    show_default=True,
    help="Seconds to reach the scheduler.",
)
@click.option(
    "--picture/--no-picture",
    "pictures",
    default=False,
    show_default=True,
    help="Draw final.png of every run (as run --picture does).",
)
@click.option(
    "--pictures/--no-pictures",
    "pictures_old",
    default=None,
    hidden=True,
    callback=lambda ctx, param, value: _deprecated(value, "--pictures", "--picture"),
)
@click.option(
    "--snapshots/--no-snapshots",
    default=False,
    show_default=True,
    help="Write snapshots.npz of every run.",
)
@click.option("--retry-failed", is_flag=True, help="Run again the runs that failed before.")
@_progress_option
def sweep(
    study: str,
    out: str,
    grids: tuple[str, ...],
    seeds: str | None,
    overrides: tuple[str, ...],
    workers: int | None,
    scheduler: str | None,
    scheduler_file: str | None,
    timeout: float,
    pictures: bool,
    pictures_old: bool | None,
    snapshots: bool,
    retry_failed: bool,
    progress: bool | None,
) -> None:
    """Run SCENARIO over a grid of values and seeds, or the study file SCENARIO, into --out."""
    pictures = pictures if pictures_old is None else pictures_old
    from tqdm import tqdm

    from eventswarm.figures.state import draw_final
    from eventswarm.studies.sweep import dask_executor, local_executor
    from eventswarm.studies.sweep import sweep as run_sweep

    if scheduler and scheduler_file:
        raise click.UsageError("give --scheduler ADDRESS or --scheduler-file PATH, not both")
    if not Path(study).exists() and find_builtin(study) is None:
        load_scenario(study)  # neither a file nor a built-in: its one line, with a did-you-mean
    st, runs = _resolve_study(study, grids, seeds, overrides, compact=True)
    if scheduler or scheduler_file:
        executor = dask_executor(scheduler, timeout, scheduler_file=scheduler_file)
    else:
        executor = local_executor(workers)
    show = sys.stderr.isatty() if progress is None else progress
    bars: list[Any] = []
    failed = 0

    def started(total: int, todo: int) -> None:
        # Runs done by an earlier sweep count as done; the time left is that of this one.
        bars.append(
            tqdm(
                total=total,
                initial=total - todo,
                unit="run",
                disable=not show,
                desc="sweep",
                leave=False,
            )
        )

    def finished(run_id: str, status: str) -> None:
        nonlocal failed
        failed += status == "failed"
        bars[0].set_postfix(failed=failed, refresh=False)
        bars[0].update()

    try:
        summary = run_sweep(
            st,
            runs,
            out,
            executor,
            pictures=draw_final if pictures else None,
            snapshots=snapshots,
            retry_failed=retry_failed,
            progress=finished,
            on_start=started,
            on_incomplete=lambda rid, why: click.echo(
                f"eventswarm: warning: {Path(out) / 'runs' / rid} is incomplete ({why}); running it again",
                err=True,
            ),
        )
    finally:
        for bar in bars:
            bar.close()
    click.echo(
        f"sweep: {summary.total} runs ({summary.skipped} already done, {summary.done} run now), "
        f"{summary.failed} failed; wrote {summary.table}"
    )
    if summary.failed:
        _fail(
            f"{summary.failed} of {summary.total} runs failed (status and error in {summary.table})",
            status=1,
        )


@cli.command()
@click.argument("directory", metavar="DIR", type=click.Path())
@click.option("--x", "x", default=None, metavar="KEY", help="Grid key (or metric) on the x axis.")
@click.option(
    "--y",
    "ys",
    multiple=True,
    metavar="METRIC",
    help="Metric on the y axis (repeatable: one panel each).",
)
@click.option("--hue", default=None, metavar="KEY", help="One series per value of this column.")
@click.option(
    "--col", default=None, metavar="KEY", help="One column of panels per value of this column."
)
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Figure file [DIR/<y1>+<y2>...-vs-<x>.png].",
)
@click.option(
    "--format", "fmt", type=click.Choice(["png", "svg"]), default="png", show_default=True
)
@click.option(
    "--table",
    type=click.Path(dir_okay=False),
    default=None,
    help="CSV of the plotted means [beside the figure].",
)
def plot(
    directory: str,
    x: str | None,
    ys: tuple[str, ...],
    hue: str | None,
    col: str | None,
    out: str | None,
    fmt: str,
    table: str | None,
) -> None:
    """Plot the mean and spread over seeds of metrics of the sweep in DIR, or a run's time series.

    DIR is a sweep directory (eventswarm sweep --out), or a run directory:
    then --y names columns of its timeseries.parquet, drawn against time.
    """
    from eventswarm.figures.study import plot_study, plot_timeseries

    if not Path(directory).is_dir():
        raise click.ClickException(
            f"{directory}: no such directory (plot takes a sweep directory or a run directory)"
        )
    if (Path(directory) / "timeseries.parquet").exists():
        for name, given in (("--x", x), ("--hue", hue), ("--col", col)):
            if given is not None:
                raise click.UsageError(f"{name}: a run directory is drawn against time only")
        fig, csv = plot_timeseries(directory, list(ys) or None, out=out, fmt=fmt, table=table)
    else:
        # A plot that writes into DIR (the default) is refused while a sweep uses DIR;
        # a directory that is no sweep's is only read (plot_study refuses it) and never locked.
        inside = (Path(directory) / "study.toml").is_file() and (
            out is None
            or any(
                Path(p).resolve().is_relative_to(Path(directory).resolve())
                for p in (out, table)
                if p
            )
        )
        with study_lock(directory, "eventswarm plot") if inside else contextlib.nullcontext():
            fig, csv = plot_study(
                directory,
                x=x,
                ys=list(ys) or None,
                hue=hue,
                col=col,
                out=out,
                fmt=fmt,
                table=table,
                report=lambda line: click.echo(f"eventswarm: note: {line}", err=True),
            )
    click.echo(f"wrote {fig} and {csv}")


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the ``eventswarm`` console script."""
    try:
        cli.main(
            args=list(argv) if argv is not None else None,
            prog_name="eventswarm",
            standalone_mode=False,
        )
    except (ScenarioError, PlacementError, StudyError, SweepError, LockError) as exc:
        _fail(str(exc))
    except click.exceptions.Abort:
        _fail("interrupted", status=130)
    except click.ClickException as exc:
        _fail(exc.format_message())
    except OSError as exc:
        _fail(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": "), status=1)
    sys.exit(0)


def _fail(message: str, status: int = 2) -> None:
    click.echo(f"eventswarm: error: {' '.join(message.split())}", err=True)
    sys.exit(status)


if __name__ == "__main__":
    main()
