"""``eventswarm run``, ``validate`` and ``scenarios``: one run of a scenario, its check, the catalogue."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from eventswarm.api import write_run
from eventswarm.cli.common import SET_HELP, load, progress_option
from eventswarm.cli.studies import load_study_runs
from eventswarm.cli.summary import summary
from eventswarm.config.catalog import builtin_scenarios, describe
from eventswarm.run import simulate

__all__ = ["run", "scenarios", "validate"]


@click.command()
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Seed of every random stream [the seed of a run's config.toml, else 0].",
)
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option(
    "--out", type=click.Path(file_okay=False), default=None, help="Run directory [runs/NAME-seedN]."
)
@click.option("--picture/--no-picture", default=True, show_default=True, help="Draw final.png.")
@progress_option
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
    sc = load(scenario, overrides, compact=True)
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
    click.echo(summary(result.metrics, out_dir, result))


@click.command()
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
def validate(scenario: str, overrides: tuple[str, ...]) -> None:
    """Check SCENARIO (or a study file and every run of it) without running it."""
    from eventswarm.studies.study import is_study_file

    if is_study_file(scenario):
        _, runs = load_study_runs(scenario, (), None, overrides)
        click.echo(f"{scenario}: ok (study of {len(runs)} runs)")
        return
    sc = load(scenario, overrides)
    click.echo(
        f"{scenario}: ok ({sc.name}, policy {sc.policy}, {sc.swarm.n} robots, {sc.run.duration:g} s)"
    )


@click.command()
def scenarios() -> None:
    """List the built-in scenarios, one a line: name and description."""
    found = builtin_scenarios()
    width = max((len(name) for name in found), default=0)
    for name, res in found.items():
        click.echo(f"{name:<{width}}  {describe(res)}".rstrip())
