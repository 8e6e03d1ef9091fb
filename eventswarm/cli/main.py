"""The ``eventswarm`` command: its group of verbs and its entry point.

Thin by design: each verb parses its arguments, calls the package
(:mod:`eventswarm.config.scenario`, :mod:`eventswarm.run`, …) and prints. Bad input ends
with one line ``eventswarm: error: …`` on standard error and exit status 2,
never a traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import click

from eventswarm.cli.common import fail
from eventswarm.cli.run import run, scenarios, validate
from eventswarm.cli.studies import plot, sweep
from eventswarm.cli.viewers import animate, graph, view
from eventswarm.config.scenario import ScenarioError
from eventswarm.controllers import ControllerError
from eventswarm.space.placement import PlacementError
from eventswarm.studies.lock import LockError
from eventswarm.studies.study import StudyError
from eventswarm.studies.sweep import SweepError

__all__ = ["cli", "main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="eventswarm")
def cli() -> None:
    """Discrete-event simulator of a minimalistic self-guided foraging swarm."""


for _verb in (run, validate, graph, animate, view, scenarios, sweep, plot):
    cli.add_command(_verb)


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the ``eventswarm`` console script."""
    try:
        cli.main(
            args=list(argv) if argv is not None else None,
            prog_name="eventswarm",
            standalone_mode=False,
        )
    except (ScenarioError, PlacementError, StudyError, SweepError, LockError) as exc:
        fail(str(exc))
    except ControllerError as exc:  # a user's controller failed in the run (its own code)
        fail(" ".join(str(exc).split()))
    except click.exceptions.Abort:
        fail("interrupted", status=130)
    except click.ClickException as exc:
        fail(exc.format_message())
    except OSError as exc:
        fail(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": "), status=1)
    sys.exit(0)
