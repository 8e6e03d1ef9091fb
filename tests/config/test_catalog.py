"""The built-in scenarios and studies found by name (``eventswarm/config/catalog.py``): from any directory, a file of the same name first, did-you-mean, one line on each."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import ROOT, SCENARIOS, cli


def test_scenarios_lists_every_shipped_file_with_a_line(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, out, _ = cli(capsys, "scenarios")
    assert code == 0
    lines = out.splitlines()
    shipped = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    assert [line.split()[0] for line in lines] == shipped
    assert any("Section V-A" in line for line in lines if line.startswith("paper-obstacle "))


def test_a_built_in_scenario_runs_by_name_from_any_directory(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(
        capsys,
        "run",
        "paper-open",
        "--set",
        "swarm.n=10",
        "--set",
        "run.duration=5",
        "--no-picture",
        "--no-progress",
    )
    assert code == 0, err
    # With overrides the default directory carries a digest of the resolved scenario.
    (run_dir,) = (tmp_path / "runs").glob("paper-open-seed0-*")
    assert (run_dir / "metrics.json").exists() and f"wrote runs/{run_dir.name}/" in out
    assert out.startswith("paper-open (seed 0")


def test_a_file_of_the_same_name_wins_over_the_built_in_one(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-open").write_text('name = "mine"\n[swarm]\nn = 7\n')
    code, out, _ = cli(capsys, "validate", "paper-open")
    assert code == 0 and "mine" in out and "7 robots" in out


def test_an_unknown_name_is_a_one_line_error(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, "validate", "paper-obstacles")
    assert code == 2
    assert err.count("\n") == 1 and "paper-obstacles" in err and "eventswarm scenarios" in err


def test_a_checkout_that_is_not_installed_finds_its_scenarios_too(monkeypatch):
    # Imported from a source tree, eventswarm.scenarios is not a package.
    from eventswarm.config import catalog

    if Path(catalog.__file__).resolve().parent != ROOT / "eventswarm":
        pytest.skip("eventswarm is imported from an installed copy, not from this checkout")

    def missing(name):
        raise ModuleNotFoundError(name)

    installed = list(catalog.builtin_scenarios())
    monkeypatch.setattr(catalog, "files", missing)
    assert (
        list(catalog.builtin_scenarios())
        == installed
        == sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    )


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("name", "meant"),
    [("paper-obstacel", "paper-obstacle"), ("real-robot", "real-robots"), ("zzz", None)],
)
@pytest.mark.parametrize("command", ["run", "sweep", "validate"])
def test_a_misspelt_built_in_scenario_gets_a_did_you_mean(capsys, tmp_path, name, meant, command):
    extra = ["--out", tmp_path / "out"] if command == "sweep" else []
    err = _one_line_error(*cli(capsys, command, name, *extra)[::2])
    assert not (tmp_path / "out").exists()
    assert "no such scenario file or built-in scenario" in err
    if meant:
        assert f"(did you mean '{meant}'?)" in err
    else:
        assert "did you mean" not in err


def test_scenarios_describes_every_builtin(capsys):
    code, out, _ = cli(capsys, "scenarios")
    assert code == 0
    rows = dict(line.split(None, 1) for line in out.splitlines())
    assert {"extensions-study", "faults-study", "paper-obstacle"} <= set(rows)
    for name, text in rows.items():
        assert text.strip() and text.strip() != "study (eventswarm sweep)", name
