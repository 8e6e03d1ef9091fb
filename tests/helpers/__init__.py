"""What the tests share that is not a fixture: paths, shipped scenarios, the CLI in-process.

The fixtures are in ``tests/conftest.py``; the set-ups of whole test subjects are modules here
(:mod:`helpers.procs` for real processes, :mod:`helpers.channel_traffic` for the channel,
:mod:`helpers.cycle_harness` for one robot's compiled cycle). ``tests/`` is on the test run's
``sys.path`` (``pythonpath`` in ``pyproject.toml``), so a test file imports ``from helpers import ...``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from eventswarm.config.params import Scenario
from eventswarm.config.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
#: The shipped open-arena scenario, as a command-line argument.
OPEN = str(SCENARIOS / "paper-open.toml")


def scenario(name: str, *overrides: str) -> Scenario:
    """Load a shipped scenario with overrides."""
    sc, _ = load_scenario(SCENARIOS / f"{name}.toml", overrides)
    return sc


def cli(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    """Run ``eventswarm *argv`` in this process: its exit status, standard output and error."""
    from eventswarm.cli import main

    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return int(exc.value.code), out, err


def read_results(out: Path) -> pd.DataFrame:
    """The results table of the sweep directory ``out``, without its one varying column."""
    return pd.read_parquet(out / "results.parquet").drop(columns=["sim.wall_s"])


def trip_log(rows: Sequence[tuple[float, int, int, int]]) -> dict[str, np.ndarray]:
    """A trip log in the run's columns (``t``, ``robot``, ``from``, ``to``) from its rows."""
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    ints = arr[:, 1:].astype(np.int64)
    return {"t": arr[:, 0], "robot": ints[:, 0], "from": ints[:, 1], "to": ints[:, 2]}


def saved_figures(monkeypatch: pytest.MonkeyPatch) -> list:
    """Record every matplotlib Figure that is saved (the figures draw without pyplot)."""
    from matplotlib.figure import Figure

    figures: list = []
    real = Figure.savefig

    def spy(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    return figures


def graph_picture_colours(
    capsys: Any, run_dir: Any, tmp_path: Path, monkeypatch: Any
) -> dict[str, Any]:
    """Draw ``eventswarm graph RUN_DIR --picture``: its encoded paths' colours, legend and JSON."""
    from matplotlib.colors import to_hex

    figures = saved_figures(monkeypatch)
    png = tmp_path / "g.png"
    code, out, err = cli(capsys, "graph", run_dir, "--reach", "4", "--json", "--picture", png)
    assert code == 0, err
    (fig,) = figures
    ax = fig.axes[0]
    return (
        {
            str(line.get_label()).split(" (")[0]: to_hex(line.get_color())
            for line in ax.get_lines()
            if str(line.get_label()).startswith("encoded path")
        }
        | {"legend": "\n".join(t.get_text() for t in ax.get_legend().get_texts())}
        | json.loads(out)
    )
