"""The rough edges a new user meets: study plots, defaults and messages (issue 18, §2 and §3)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest
from helpers import ROOT, SCENARIOS, cli, saved_figures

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


def test_plot_of_a_run_directory_draws_its_time_series(capsys, run_dir):
    code, out, err = cli(capsys, "plot", str(run_dir), "--y", "entropy.normalised")
    assert code == 0, err
    figure = run_dir / "entropy_normalised-vs-t.png"
    assert figure.exists() and figure.stat().st_size > 5000 and str(figure) in out
    drawn = pd.read_csv(figure.with_suffix(".csv"))
    series = pd.read_parquet(run_dir / "timeseries.parquet")
    pd.testing.assert_series_equal(drawn["entropy_normalised"], series["entropy_normalised"])
    code, _, err = cli(capsys, "plot", str(run_dir), "--y", "no.such")
    assert code == 2 and err.count("\n") == 1 and "no.such" in err and "Traceback" not in err
    code, _, err = cli(capsys, "plot", str(run_dir), "--x", "swarm.n")
    assert code == 2 and err.count("\n") == 1 and "drawn against time only" in err


def test_every_label_unit_agrees_with_docs_outputs():
    from eventswarm.config.labels import LABELS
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


# --------------------------------------------------------------------------- #
# §3 Defaults and messages
# --------------------------------------------------------------------------- #


def test_grid_suggests_the_key_as_set_does(capsys, tmp_path):
    code, _, set_err = cli(capsys, "validate", OPEN, "--set", "n_robots=10")
    assert code == 2 and "did you mean 'swarm.n'?" in set_err
    code, _, err = cli(
        capsys, "sweep", OPEN, "--grid", "n_robots=10,20", "--out", str(tmp_path / "s")
    )
    assert code == 2 and "unknown key 'n_robots' (did you mean 'swarm.n'?)" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    code, _, err = cli(capsys, "sweep", OPEN, "--grid", "radio.los=0,0.1", "--out", "x")
    assert code == 2 and "did you mean 'radio.loss'?" in err


def test_run_on_a_study_file_says_to_use_sweep(capsys):
    code, _, err = cli(capsys, "run", "faults-study", "--no-progress")
    assert code == 2 and err.count("\n") == 1
    assert "study file" in err and "eventswarm sweep faults-study --out DIR" in err


def test_config_toml_records_the_seed_and_reproduces_the_run(capsys, run_dir, tmp_path):
    config = run_dir / "config.toml"
    assert config.read_text().startswith("seed = 4\n")
    again = tmp_path / "again"
    code, out, err = cli(capsys, "run", str(config), "--out", str(again), "--no-progress")
    assert code == 0, err
    assert "(seed 4," in out
    first = json.loads((run_dir / "metrics.json").read_text())
    second = json.loads((again / "metrics.json").read_text())
    first.pop("sim.wall_s"), second.pop("sim.wall_s")
    assert first == second
    # --seed still wins over the recorded seed.
    code, out, _ = cli(
        capsys, "run", str(config), "--seed", "1", "--out", str(tmp_path / "s1"), "--no-progress"
    )
    assert code == 0 and "(seed 1," in out


def test_run_summary_says_what_faults_and_extensions_did(capsys, tmp_path):
    code, out, err = cli(
        capsys,
        "run",
        OPEN,
        "--set",
        "swarm.n=30",
        "--set",
        "run.duration=120",
        "--set",
        "extensions.retire_after=20",
        "--set",
        "extensions.move_gain=0.05",
        "--set",
        'faults=[{kind="kill-beacons", at=60.0, share=0.5}]',
        "--out",
        str(tmp_path / "f"),
        "--no-progress",
    )
    assert code == 0, err
    m = json.loads((tmp_path / "f" / "metrics.json").read_text())
    killed = int((pd.read_parquet(tmp_path / "f" / "beacons.parquet")["kind"] == "killed").sum())
    assert killed > 0
    lines = out.splitlines()
    (ext,) = [line for line in lines if line.startswith("  extensions:")]
    assert f"{m['beacons.retired']} beacons retired" in ext
    assert f"moved {m['beacons.moved_distance']:.2f} m" in ext
    (faults,) = [line for line in lines if line.startswith("  faults:")]
    assert "kill-beacons at 60 s" in faults and f"{killed} beacons killed" in faults
    lost = m["faults.0.deficit"]
    more = "fewer" if lost > 0 else "more"
    assert f"{abs(lost):g} {more} round trips than its twin" in faults or lost == 0
    back = m["faults.0.recovery_s"]
    if m["faults.0.recovered"]:
        assert f"recovered in {back:.1f} s" in faults
    else:
        assert back is None and "not recovered by T" in faults


def test_table_one_warnings_are_one_line_on_run_and_in_full_in_validate(capsys, run_dir):
    code, _, err = cli(
        capsys,
        "run",
        "paper-obstacle",
        "--set",
        "run.duration=2",
        "--out",
        str(run_dir.parent / "w"),
    )
    assert code == 0
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1, err
    assert "eventswarm validate paper-obstacle" in warnings[0] and "docs/model.md" in warnings[0]
    assert "Assumption" not in warnings[0] and "(2.2)" in warnings[0]
    code, _, err = cli(capsys, "validate", "paper-obstacle")
    full = [line for line in err.splitlines() if "warning" in line]
    assert code == 0 and len(full) == 3 and all("outside paper Assumption" in w for w in full)


def test_final_png_and_frames_have_a_legend_and_a_title(capsys, run_dir, monkeypatch, tmp_path):

    figures = saved_figures(monkeypatch)
    code, _, err = cli(
        capsys,
        "run",
        "paper-obstacle",
        "--seed",
        "7",
        "--set",
        "swarm.n=15",
        "--set",
        "run.duration=20",
        "--out",
        str(tmp_path / "p"),
        "--no-progress",
    )
    assert code == 0, err
    assert (tmp_path / "p" / "final.png").exists()
    (fig,) = figures
    (ax,) = fig.axes
    title = ax.get_title()
    assert "paper-obstacle: N = 15, seed 7, t = 20 s" in title
    assert "swarm.n=15" in title and "run.duration=20" in title
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    for wanted in ("guide $u^{F_1}$", "guide $u^{F_2}$", r"nest $\mathcal{S}$", "target", "beacon"):
        assert any(wanted in text for text in legend), (wanted, legend)

    from eventswarm.figures.animation import _Frames
    from eventswarm.graph.build import load_run

    frames = _Frames(load_run(tmp_path / "p"), False, 1.0, 60.0)
    legend = [t.get_text() for t in frames.ax.get_legend().get_texts()]
    assert any("guide $u^{F_1}$" in text for text in legend)
    assert frames.ax.get_title(loc="left").startswith("paper-obstacle: N = 15, seed 7")


def test_omega_colour_bar_is_typeset(capsys, run_dir, monkeypatch, tmp_path):

    figures = saved_figures(monkeypatch)
    picture = tmp_path / "g.png"
    code, _, err = cli(capsys, "graph", str(run_dir), "--picture", str(picture))
    assert code == 0 and picture.exists(), err
    (fig,) = figures
    labels = [a.get_ylabel() for a in fig.axes]
    assert r"$\omega^{F_1}$ (rewarded in $\mathcal{S}$)" in labels
    assert not any("^F1" in text for text in labels)


def test_scenarios_describes_every_builtin(capsys):
    code, out, _ = cli(capsys, "scenarios")
    assert code == 0
    rows = dict(line.split(None, 1) for line in out.splitlines())
    assert {"extensions-study", "faults-study", "paper-obstacle"} <= set(rows)
    for name, text in rows.items():
        assert text.strip() and text.strip() != "study (eventswarm sweep)", name


@pytest.fixture
def dask_scheduler_file(dask_cluster, tmp_path):
    """The scheduler file of a real Dask scheduler with one worker, on 127.0.0.1."""
    return tmp_path / "scheduler.json"


def test_scheduler_file_reaches_the_cluster(capsys, tmp_path, dask_scheduler_file):
    out = tmp_path / "dask"
    argv = ["sweep", OPEN, "--set", "run.duration=5", "--grid", "swarm.n=5,6", "--no-progress"]
    code, text, err = cli(
        capsys, *argv, "--out", str(out), "--scheduler-file", str(dask_scheduler_file)
    )
    assert code == 0, err
    assert "2 runs" in text and "0 failed" in text
    # The file given where an address goes: a one-line pointer, nothing written.
    code, _, err = cli(
        capsys, *argv, "--out", str(tmp_path / "x"), "--scheduler", str(dask_scheduler_file)
    )
    errors = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2 and len(errors) == 1 and "--scheduler-file" in errors[0]
    assert not (tmp_path / "x").exists()
    code, _, err = cli(
        capsys, *argv, "--out", str(tmp_path / "y"), "--scheduler-file", str(tmp_path / "none")
    )
    errors = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2 and len(errors) == 1 and "no such file" in errors[0]
    both = ["--scheduler", "tcp://127.0.0.1:9", "--scheduler-file", str(dask_scheduler_file)]
    code, _, err = cli(capsys, *argv, "--out", str(tmp_path / "z"), *both)
    assert code == 2 and err.count("\n") == 1 and "not both" in err


@pytest.mark.slow
def test_first_compile_says_how_long_and_counts_kernels_on_a_terminal(tmp_path):
    """A cold compile (an empty kernel cache), with standard error on a terminal as a user has."""
    import os
    import pty
    import subprocess
    import sys

    from eventswarm.core.jit import COMPILE_NOTE

    master, slave = pty.openpty()
    argv = ["run", OPEN, "--set", "swarm.n=5", "--set", "run.duration=2", "--no-picture"]
    proc = subprocess.Popen(
        [sys.executable, "-c", "from eventswarm.cli import main; main()", *argv],
        stdout=subprocess.DEVNULL,
        stderr=slave,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")},
        cwd=tmp_path,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal closed: the process ended
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=600) == 0
    err = b"".join(chunks).decode()
    assert "15 s to a minute" in COMPILE_NOTE
    assert f"eventswarm: compiling the simulation kernels {COMPILE_NOTE}" in err
    # Kernels compiled on import are counted as they come, then those of the warm-up out of all.
    on_import = re.findall(r"compiled (\d+) kernels? \(\d+ s\)", err)
    counts = re.findall(r"compiled (\d+)/(\d+) kernels \(\d+ s\)", err)
    assert on_import and counts, err
    assert counts[-1][0] == counts[-1][1] == str(int(on_import[-1]) + len(counts)), err
    # Other lines (the warning) start on a line of their own, not after an open progress line.
    assert not re.search(r"s\)eventswarm:", err), err


def test_analysis_scripts_write_into_docs_only_with_docs(tmp_path):
    import subprocess
    import sys

    page = ROOT / "docs" / "scenarios.md"
    before = page.read_bytes(), page.stat().st_mtime_ns
    proc = subprocess.run(
        [sys.executable, str(ROOT / "analysis" / "scenario_keys.py")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out_dir = tmp_path / "analysis-out" / "scenario-keys"
    assert f"writing into {out_dir}/ (--docs writes into docs/)" in proc.stdout
    written = out_dir / "docs" / "scenarios.md"
    assert "| `swarm.n` |" in written.read_text(encoding="utf-8")
    assert (page.read_bytes(), page.stat().st_mtime_ns) == before
    # Every script that writes figures, tables or blocks takes --docs, and none defaults to docs/.
    for script in sorted((ROOT / "analysis").glob("*.py")):
        text = script.read_text(encoding="utf-8")
        assert 'default=ROOT / "docs"' not in text, script.name
        if 'ROOT / "docs"' in text or 'ROOT / "README.md"' in text or "doc(" in text:
            assert "add_output_options(" in text, script.name


@pytest.mark.slow
def test_a_cold_sweep_says_once_that_it_compiles(tmp_path):
    """The sweep's process says it; its worker processes, which compile too, do not repeat it."""
    import os
    import subprocess
    import sys

    argv = ["sweep", OPEN, "--grid", "swarm.n=5,6", "--set", "run.duration=3", "--workers", "2"]
    proc = subprocess.run(
        [sys.executable, "-c", "from eventswarm.cli import main; main()", *argv, "--out", "s"],
        capture_output=True,
        text=True,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")},
        cwd=tmp_path,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("eventswarm: compiling the simulation kernels") == 1, proc.stderr


def test_a_picture_of_overflowed_weights_and_lost_robots_is_drawn(tmp_path):
    # A run whose beacon weights overflowed (inf), whose guides are not finite, or whose robot
    # left the plane (nan position): one nan marker size or arrow failed the whole final.png
    # ("need at least one array to concatenate"). The finite robots are drawn.
    import numpy as np

    import eventswarm as es
    from eventswarm.figures.state import plot_state
    from eventswarm.model.states import BEACON

    scenario, _ = es.load_scenario("paper-open", ["swarm.n=12", "run.duration=20"])
    result = es.simulate(scenario, seed=0)
    beacons = np.flatnonzero(result.snapshots["state"][-1] == BEACON)
    assert len(beacons) >= 2
    for key, value in (("weights", np.inf), ("guides", np.nan), ("pos", np.nan)):
        snaps = {k: v.copy() for k, v in result.snapshots.items()}
        snaps[key][-1, beacons[0]] = value
        out = plot_state(scenario, snaps, -1, tmp_path / f"{key}.png", seed=0)
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", key
