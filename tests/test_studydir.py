"""A study directory whose first start was cut short is recognised and finished."""

from __future__ import annotations

from helpers import SCENARIOS, cli

OPEN = str(SCENARIOS / "paper-open.toml")
ARGS = ["sweep", OPEN, "--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


def test_a_half_created_study_directory_is_finished(capsys, tmp_path):
    out = tmp_path / "study"
    # What a full disk while writing study.toml used to leave: runs/ and an empty temporary file.
    (out / "runs").mkdir(parents=True)
    (out / ".tmp-study.toml").write_bytes(b"")
    code, text, err = cli(capsys, *ARGS, "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "1 runs (0 already done, 1 run now), 0 failed" in text
    assert (out / "study.toml").stat().st_size > 0 and not (out / ".tmp-study.toml").exists()


def test_a_directory_with_anything_else_is_still_refused(capsys, tmp_path):
    out = tmp_path / "study"
    (out / "runs" / "x").mkdir(parents=True)
    (out / ".tmp-study.toml").write_bytes(b"")
    code, _, err = cli(capsys, *ARGS, "--out", str(out), "--workers", "1")
    assert code == 2 and "not empty and holds no study.toml" in err
    assert sorted(p.name for p in out.rglob("*")) == [".tmp-study.toml", "runs", "x"]
