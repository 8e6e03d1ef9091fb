"""What the verbs of the ``eventswarm`` command share: options, loading a scenario, its warnings, failing.

Bad input ends with one line ``eventswarm: error: …`` on standard error
(:func:`fail`) and exit status 2, never a traceback.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from typing import Any

import click

from eventswarm.config.scenario import load_scenario

__all__ = [
    "SET_HELP",
    "deprecated",
    "fail",
    "fmt",
    "load",
    "progress_option",
    "reach_option",
    "warn",
]

SET_HELP = "Override a scenario key, e.g. --set radio.loss=0.1 (repeatable)."

# Options that several commands share, defined once.
progress_option = click.option(
    "--progress/--no-progress", default=None, help="Progress bar [on when stderr is a terminal]."
)
reach_option = click.option(
    "--reach",
    type=click.FloatRange(min=0.0, min_open=True),
    default=1.0,
    show_default=True,
    help="Edges join beacons within REACH times the range δ.",
)

#: Where the warnings about the paper's assumptions are explained.
_ASSUMPTIONS_DOC = "docs/model.md §4.17"


def deprecated(value: Any, old: str, new: str) -> Any:
    """Say in one line that ``old`` is an old spelling of ``new`` (when given); pass its value on."""
    if value is False:  # the flag's off form: --no-pictures is now --no-picture
        old, new = f"--no-{old[2:]}", f"--no-{new[2:]}"
    if value is not None:
        click.echo(f"eventswarm: note: {old} is now {new} (the old spelling still works)", err=True)
    return value


def load(path: str, overrides: Sequence[str], compact: bool = False) -> Any:
    """Load the scenario at ``path`` with ``overrides`` and print its warnings (see :func:`warn`)."""
    scenario, warnings = load_scenario(path, overrides)
    warn(warnings, path, compact)
    return scenario


def warn(warnings: Sequence[str], path: str, compact: bool) -> None:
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


def fmt(x: Any, unit: str = "", digits: int = 1) -> str:
    """Format a number with ``digits`` decimals and ``unit``, or ``n/a`` for None."""
    if x is None:
        return "n/a"
    return f"{x:.{digits}f}{unit}"


def fail(message: str, status: int = 2) -> None:
    """Print ``message`` as one line ``eventswarm: error: …`` and exit with ``status``."""
    click.echo(f"eventswarm: error: {' '.join(message.split())}", err=True)
    sys.exit(status)
