"""What ``eventswarm run`` prints after a run (``eventswarm/cli/summary.py``): faults, extensions, trip rates, stalled foragers and the twin."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from helpers import OPEN, SCENARIOS, cli

from eventswarm.cli import main
from eventswarm.cli.summary import twin_note
from eventswarm.metrics.recovery import COLLAPSE_SHARE


def test_the_run_summary_prints_the_rates_and_the_stalled_foragers(capsys, tmp_path):
    args = ["run", str(SCENARIOS / "paper-open.toml"), "--no-progress", "--no-picture"]
    args += ["--set", "swarm.n=50", "--set", "run.duration=90.0", "--set", "run.rate_window=20.0"]
    with pytest.raises(SystemExit) as exc:
        main([*args, "--out", str(tmp_path / "r")])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert (
        f"trip rate {100 * m['trips.rate_final']:.1f} round trips per 100 s in the last 20 s "
        f"(peak {100 * m['trips.rate_peak']:.1f}) | {m['foragers.stalled']} of "
        f"{m['foragers.final']} foragers without an arrival in the last 100 s"
    ) in out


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


@pytest.mark.parametrize(
    ("flags", "warned"),
    [((False, False), False), ((False, True), True), ((None, None), False), ((True, True), True)],
)
def test_the_run_summary_warns_of_a_collapsed_twin(flags, warned):
    m = {f"faults.{i}.twin_collapsed": flag for i, flag in enumerate(flags)}
    lines = twin_note(m, len(flags))
    assert bool(lines) is warned
    if warned:
        assert f"below {100 * COLLAPSE_SHARE:.0f} % of its peak" in lines[0]


def test_the_fault_summary_says_more_or_fewer_round_trips_than_the_twin():
    from eventswarm.cli.summary import fault_effect

    base = {
        "faults.0.kind": "kill-beacons",
        "faults.0.at": 200.0,
        "faults.0.recovery_s": None,
        "faults.0.recovered": False,
        "faults.0.level_share": 0.25,
    }
    more = fault_effect({**base, "faults.0.deficit": -114.5, "faults.0.deficit_share": -1.3}, 0)
    assert "114.5 more round trips than its twin (+130 %)" in more, more
    assert "-114.5" not in more and "fewer" not in more
    fewer = fault_effect({**base, "faults.0.deficit": 335.0, "faults.0.deficit_share": 0.79}, 0)
    assert "335 fewer round trips than its twin (-79 %)" in fewer, fewer
    assert "not recovered by T, level 25 % of the time after the first window" in fewer
    same = fault_effect({**base, "faults.0.deficit": 0.0, "faults.0.deficit_share": 0.0}, 0)
    assert "as many round trips as its twin" in same
