"""What ``eventswarm view`` says and does around :func:`eventswarm.view.page.write_view`."""

from __future__ import annotations

import webbrowser
from pathlib import Path

import click

from eventswarm.view.frames import SIZE_BUDGET, ViewError, ViewReport
from eventswarm.view.page import write_view

__all__ = ["report_lines", "view_command"]

#: Snapshot periods above this [s] get the advice to record more often.
_SMOOTH_EVERY = 2.0


def report_lines(report: ViewReport) -> tuple[str, list[str]]:
    """Return the line ``view`` prints and its warnings for what it wrote.

    Parameters
    ----------
    report : ViewReport
        What :func:`eventswarm.view.page.write_view` returned.

    Returns
    -------
    line : str
        ``wrote FILE (K frames, …, S MB)``.
    warnings : list of str
        Thinned frames, a page above the size budget, coarse snapshots.
    """
    mb = report.size / 1e6
    line = (
        f"wrote {report.path} ({report.frames} frames of the run's {report.snapshots} snapshots, "
        f"one every {report.snapshot_every:g} s; {mb:.1f} MB)"
    )
    warnings: list[str] = []
    if report.thinned:
        warnings.append(
            f"showing {report.frames} of {report.snapshots} snapshots (every k-th one, and the "
            "last); --max-frames sets how many"
        )
    if report.over_budget:
        warnings.append(
            f"the page is {mb:.1f} MB, above the {SIZE_BUDGET / 1e6:g} MB budget: a browser may "
            "load it slowly; a smaller --max-frames makes it smaller"
        )
    if report.snapshot_every > _SMOOTH_EVERY:
        warnings.append(
            f"snapshots are {report.snapshot_every:g} s apart: for smooth playback rerun with "
            "--set run.snapshot_every=1"
        )
    return line, warnings


def view_command(
    run_dir: str, out: str | None, open_page: bool, reach: float, max_frames: int
) -> None:
    """Run ``eventswarm view``: write the page, print what was written, optionally open it.

    Raises
    ------
    click.ClickException
        For a run that cannot be shown or an output path that cannot be written
        (one line, exit status 2).
    """
    target = Path(out) if out else Path(run_dir) / "view.html"
    if target.suffix.lower() not in (".html", ".htm"):
        raise click.ClickException(f"--out {target}: the page is an .html file")
    if not Path(run_dir).is_dir():
        raise click.ClickException(f"{run_dir} is not a run directory")
    if not target.parent.is_dir():
        raise click.ClickException(f"--out {target}: directory {target.parent} does not exist")
    try:
        report = write_view(run_dir, target, reach, max_frames)
    except ViewError as exc:
        raise click.ClickException(str(exc)) from None
    line, warnings = report_lines(report)
    for w in warnings:
        click.echo(f"eventswarm: warning: {w}", err=True)
    click.echo(line)
    if open_page and not webbrowser.open(target.resolve().as_uri()):
        click.echo(f"eventswarm: no web browser found: open {target} yourself", err=True)
