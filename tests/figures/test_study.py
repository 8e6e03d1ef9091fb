"""Study plots (``eventswarm/figures/study.py``): categories with labels and units, points without a value, several plots of one study."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from helpers import OPEN, cli, saved_figures

from eventswarm.cli import main


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """A sweep of 4 short random-walk runs of paper-open: N = 8 and 12, seeds 0 and 2.

    In 30 s, seed 0 of N = 8 makes no round trip: its navigation delay is null,
    so the point N = 8 is the mean of 1 run and N = 12 of 2 (checked where used).
    """
    out = tmp_path_factory.mktemp("viewers") / "sweep"
    argv = ["sweep", OPEN, "--set", "run.duration=30", "--grid", "swarm.n=8,12"]
    argv += ["--grid", "policy=random-walk", "--seeds", "0,2", "--out", str(out)]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--workers", "1", "--no-progress"])
    assert exc.value.code == 0
    return out


def test_a_study_point_of_fewer_runs_is_marked_and_its_note_prints_integers(
    capsys, sweep_dir, monkeypatch
):
    table = pd.read_parquet(sweep_dir / "results.parquet")
    y = "navigation_delay.foragers"
    # The oracle, from the table: how many runs of each point have a value.
    counts = table.groupby("swarm.n")[y].apply(lambda v: int(v.notna().sum())).to_dict()
    assert counts == {8: 1, 12: 2}, counts
    few_value = float(table.loc[(table["swarm.n"] == 8) & table[y].notna(), y].iloc[0])
    figures = saved_figures(monkeypatch)
    code, _, err = cli(capsys, "plot", sweep_dir, "--x", "swarm.n", "--y", y)
    assert code == 0, err
    assert f"{y}: no value in 1 of 4 runs, not drawn: swarm.n=8 (1 of 2)" in err
    assert ".0" not in err.split("not drawn:")[1]
    (fig,) = figures
    (ax,) = [a for a in fig.axes if a.get_visible()]
    hollow = [
        line
        for line in ax.get_lines()
        if len(line.get_xdata()) and line.get_markerfacecolor() in ("white", (1, 1, 1, 1))
    ]
    assert len(hollow) == 1
    assert list(hollow[0].get_xdata()) == [8]
    assert list(hollow[0].get_ydata()) == pytest.approx([few_value])
    assert "1/2" in [t.get_text() for t in ax.texts]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "mean of fewer than 2 runs" in legend


def test_fault_study_plot_draws_categories_with_labels_and_units(capsys, fault_sweep, monkeypatch):

    figures = saved_figures(monkeypatch)
    code, out, err = cli(capsys, "plot", str(fault_sweep), "--format", "svg")
    assert code == 0, err
    figure = fault_sweep / "faults.0.recovery_s+round_trips-vs-faults.svg"
    assert figure.exists() and str(figure) in out
    svg = figure.read_text()
    assert "kill-beacons" in svg and '"kind"' not in svg and "&quot;kind" not in svg
    # The CSV of the plotted means shows the labels, not JSON text.
    table = pd.read_csv(figure.with_suffix(".csv"))
    assert list(table["faults"]) == ["none", "kill-beacons@15 share=0.5"] or set(
        table["faults"]
    ) == {"none", "kill-beacons@15 share=0.5"}
    (fig,) = figures
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in panels] == ["recovery time after fault 0 [s]", "round trips"]
    for ax in panels:
        ticks = [t.get_text().replace("\n", " ") for t in ax.get_xticklabels()]
        assert ticks == ["none", "kill-beacons @15 share=0.5"]
        # Categories are not joined by lines: every drawn line has at most one point.
        for line in ax.get_lines():
            if line.get_linestyle() not in ("None", "none", ""):
                assert len(line.get_xdata()) <= 2 and len(set(line.get_xdata())) <= 1


def test_points_without_a_value_are_reported(capsys, fault_sweep):
    code, _, err = cli(capsys, "plot", str(fault_sweep), "--y", "faults.0.recovery_s")
    assert code == 0, err
    notes = [line for line in err.splitlines() if "note:" in line]
    assert len(notes) == 1, err
    # Runs without a fault have no recovery time: named, with how many of their runs.
    assert "faults.0.recovery_s: no value in" in notes[0]
    assert "faults=none (2 of 2)" in notes[0]


def test_points_without_a_value_are_marked_on_a_numeric_axis(capsys, fault_sweep, monkeypatch):

    figures = saved_figures(monkeypatch)
    argv = ["plot", str(fault_sweep), "--x", "round_trips", "--y", "faults.0.recovery_s"]
    code, _, err = cli(capsys, *argv)
    assert code == 0, err
    table = pd.read_parquet(fault_sweep / "results.parquet")
    lost = int(table["faults.0.recovery_s"].isna().sum())
    assert lost >= 2
    (fig,) = figures
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert f"{lost} of 4 runs without a value, not drawn" in texts


def test_a_second_plot_with_other_metrics_keeps_the_first(capsys, fault_sweep):
    assert cli(capsys, "plot", str(fault_sweep), "--y", "round_trips")[0] == 0
    first = fault_sweep / "round_trips-vs-faults.png"
    before = first.read_bytes()
    assert cli(capsys, "plot", str(fault_sweep), "--y", "round_trips", "--y", "radio.sent")[0] == 0
    assert (fault_sweep / "round_trips+radio.sent-vs-faults.png").exists()
    assert first.read_bytes() == before
