"""``eventswarm graph``, ``animate`` and ``view``: the beacon graph, the animation and the page of a run directory."""

from __future__ import annotations

import sys
from typing import Any

import click

from eventswarm.cli.common import fmt, progress_option, reach_option

__all__ = ["animate", "graph", "view"]

#: Highest ``animate --dpi``: 6 inches at 600 dpi is 3600 pixels, larger than any screen.
_MAX_DPI = 600.0


@click.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--at", "at", type=float, default=None, help="Time [s] of the graph [the end of the run]."
)
@reach_option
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
        return f"reached, {length:.2f} m ({fmt(ratio, '', 2)} × shortest)"

    settled = m["convergence.time"]
    return "\n".join(
        [
            f"{run_dir} at t = {m['t']:g} s (ω and u from the snapshot at {m['snapshot_t']:g} s)",
            f"  beacons {m['beacons']} | edges {m['edges']} ({m['edges_blocked']} through obstacles left out)"
            f" | components {m['components']}"
            f" | coverage {100 * m['coverage']:.1f} % of free space",
            f"  gradient: Spearman ω^F1 ~ hops from S {fmt(m['gradient.spearman_f1'], '', 2)},"
            f" ω^F2 ~ hops from T {fmt(m['gradient.spearman_f2'], '', 2)} | falling edges"
            f" {fmt(m['gradient.falling_share_f1'], '', 2)}, {fmt(m['gradient.falling_share_f2'], '', 2)}",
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


@click.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--out",
    required=True,
    type=click.Path(dir_okay=False),
    help="Animation file (.gif, or .mp4 with ffmpeg).",
)
@click.option("--edges", is_flag=True, help="Draw the beacon graph's edges.")
@reach_option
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
@progress_option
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


@click.command()
@click.argument("run_dir", metavar="RUN_DIR", type=click.Path())
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="HTML file [RUN_DIR/view.html]."
)
@click.option("--open", "open_page", is_flag=True, help="Open the page in a web browser.")
@reach_option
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
