"""The analysis scripts (``analysis/``): they write into ``docs/`` only when asked to."""

from __future__ import annotations

from helpers import ROOT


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
