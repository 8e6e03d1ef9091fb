"""The rough edges a new user meets: study plots, defaults and messages (issue 18, §2 and §3)."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT, SCENARIOS

from eventswarm.cli import main

OPEN = str(SCENARIOS / "paper-open.toml")

#: A tiny fault study: no fault, and half the beacons killed at 15 s.
FAULT_STUDY = f"""
[study]
scenario = "{OPEN}"
seeds = 2
set = {{ "swarm.n" = 10, "run.duration" = 40.0, "policy" = "random-walk" }}

[[study.grid]]
label = "kinds"
faults = [[], [{{ kind = "kill-beacons", at = 15.0, share = 0.5 }}]]

[study.plot]
x = "faults"
y = ["faults.0.recovery_s", "round_trips"]
"""


def _call(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, err


@pytest.fixture(scope="module")
def fault_sweep(tmp_path_factory) -> Path:
    """A sweep directory of :data:`FAULT_STUDY` (4 short runs)."""
    base = tmp_path_factory.mktemp("faults")
    study = base / "faults.toml"
    study.write_text(FAULT_STUDY, encoding="utf-8")
    out = base / "sweep"
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(study), "--out", str(out), "--workers", "2", "--no-progress"])
    assert exc.value.code == 0
    return out


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short run directory of paper-open."""
    out = tmp_path_factory.mktemp("run") / "r"
    argv = ["run", OPEN, "--seed", "4", "--set", "swarm.n=12", "--set", "run.duration=30"]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(out), "--no-progress"])
    assert exc.value.code == 0
    return out


# --------------------------------------------------------------------------- #
# §2 Study plots
# --------------------------------------------------------------------------- #


def test_fault_values_get_short_labels_in_run_ids(fault_sweep):
    runs = sorted(p.name for p in (fault_sweep / "runs").iterdir())
    assert len(runs) == 4
    assert [r for r in runs if r.startswith("faults=none-h")], runs
    killed = [r for r in runs if r.startswith("faults=kill-beacons-at15-share0.5-h")]
    assert len(killed) == 2, runs


def test_fault_study_plot_draws_categories_with_labels_and_units(capsys, fault_sweep, monkeypatch):
    import eventswarm.study_plots as sp

    figures = []
    monkeypatch.setattr(sp.plt, "close", figures.append)
    code, out, err = _call(capsys, "plot", str(fault_sweep), "--format", "svg")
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
    code, _, err = _call(capsys, "plot", str(fault_sweep), "--y", "faults.0.recovery_s")
    assert code == 0, err
    notes = [line for line in err.splitlines() if "note:" in line]
    assert len(notes) == 1, err
    # Runs without a fault have no recovery time: named, with how many of their runs.
    assert "faults.0.recovery_s: no value in" in notes[0]
    assert "faults=none (2 of 2)" in notes[0]


def test_a_second_plot_with_other_metrics_keeps_the_first(capsys, fault_sweep):
    assert _call(capsys, "plot", str(fault_sweep), "--y", "round_trips")[0] == 0
    first = fault_sweep / "round_trips-vs-faults.png"
    before = first.read_bytes()
    assert (
        _call(capsys, "plot", str(fault_sweep), "--y", "round_trips", "--y", "radio.sent")[0] == 0
    )
    assert (fault_sweep / "round_trips+radio.sent-vs-faults.png").exists()
    assert first.read_bytes() == before


def test_plot_of_a_run_directory_draws_its_time_series(capsys, run_dir):
    code, out, err = _call(capsys, "plot", str(run_dir), "--y", "entropy.normalised")
    assert code == 0, err
    figure = run_dir / "entropy_normalised-vs-t.png"
    assert figure.exists() and figure.stat().st_size > 5000 and str(figure) in out
    drawn = pd.read_csv(figure.with_suffix(".csv"))
    series = pd.read_parquet(run_dir / "timeseries.parquet")
    pd.testing.assert_series_equal(drawn["entropy_normalised"], series["entropy_normalised"])
    code, _, err = _call(capsys, "plot", str(run_dir), "--y", "no.such")
    assert code == 2 and err.count("\n") == 1 and "no.such" in err and "Traceback" not in err


def test_every_label_unit_agrees_with_docs_outputs():
    from eventswarm.labels import LABELS
    from eventswarm.run import METRIC_KEYS

    doc = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    metrics_part = doc.split("## `metrics.json`")[1].split("\n## ")[0]
    series_part = doc.split("## `timeseries.parquet`")[1].split("\n## ")[0]
    rows: dict[str, str] = {}
    for part in (metrics_part, series_part):
        for line in part.splitlines():
            m = re.match(r"\| (`[^|]+`) \| (.*) \|$", line)
            if m:
                for key in re.findall(r"`([^`]+)`", m[1]):
                    rows[key] = m[2]
    for key in METRIC_KEYS:
        if key in ("seed", "seed_entropy", "scenario", "policy", "n", "duration"):
            continue
        assert key in LABELS, f"{key}: no label"
    for key, (_name, unit) in LABELS.items():
        if key not in rows:
            continue  # a scenario key (docs/scenarios.md)
        units = re.findall(r"\[([^\]\s,][^\],]*)\]", rows[key])
        if unit:
            assert unit in units, f"{key}: unit {unit!r}, docs/outputs.md says {units}"
        elif key != "entropy_normalised":  # its row also gives the raw entropy's unit
            assert not units, f"{key}: no unit, docs/outputs.md says {units}"
