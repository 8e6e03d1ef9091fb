"""The scripts of analysis/ are clients of the package: no path hacks, no tests, no patching.

They run as ``python analysis/<script>.py`` (their own folder is then first on the path), sweep
the study files of ``scenarios/`` through ``eventswarm.sweep`` rather than a process pool of
their own, and import nothing from ``tests/``. The studies use only the public API
(``import eventswarm as es``); the tools that measure or document the package's own
internals (:data:`TOOLS`) may import its modules, but no private name.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from helpers import ROOT, SCENARIOS

SCRIPTS = sorted((ROOT / "analysis").glob("*.py"))
TESTS_MODULES = {p.stem for p in (ROOT / "tests").rglob("*.py")} | {"tests", "helpers"}
#: Scripts that still swap a function of the package to time its alternatives: the
#: normaliser's merges (``metrics._merges``), which the package has no parameter for.
PATCHES_KNOWN = {"normaliser_grid.py"}


#: Scripts that measure or document the package's internals (speed, compile time, the
#: channel against theory, range queries, bit identity, the tables of keys and metrics):
#: they import the modules they measure. Every other script is a study of the swarm.
TOOLS = {
    "benchmark.py",
    "bit_identity.py",
    "channel_aloha.py",
    "compile_profile.py",
    "controller_cost.py",
    "docblock.py",
    "floor.py",
    "lockstep.py",
    "metric_keys.py",
    "normaliser_grid.py",
    "range_queries.py",
    "scenario_keys.py",
    "time_shares.py",
    "view_screenshots.py",
}


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _imported(tree: ast.Module) -> list[str]:
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


def test_the_scripts_are_found() -> None:
    assert len(SCRIPTS) >= 20


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_a_script_neither_edits_the_path_nor_imports_tests_nor_runs_a_pool(path: Path) -> None:
    tree = _tree(path)
    paths = [
        n.lineno
        for n in ast.walk(tree)
        if isinstance(n, ast.Attribute)
        and n.attr == "path"
        and isinstance(n.value, ast.Name)
        and n.value.id == "sys"
    ]
    assert not paths, f"{path.name}: sys.path at line(s) {paths}"
    imported = _imported(tree)
    assert not [m for m in imported if m.split(".")[0] in TESTS_MODULES], imported
    pools = [m for m in imported if m.split(".")[0] in {"multiprocessing", "concurrent"}]
    assert not pools, f"{path.name}: a process pool of its own ({pools}); sweep a study file"


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_a_script_patches_no_name_of_the_package(path: Path) -> None:
    tree = _tree(path)
    # The names a script binds to modules of eventswarm (`from eventswarm import run as r`,
    # `from eventswarm.metrics import entropy as metrics`, `import eventswarm as es`).
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules |= {a.asname or a.name for a in node.names if a.name.startswith("eventswarm")}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("eventswarm"):
            modules |= {a.asname or a.name for a in node.names if a.name.islower()}
    patched = [
        f"{t.value.id}.{t.attr} (line {t.lineno})"
        for node in ast.walk(tree)
        if isinstance(node, (ast.Assign, ast.AugAssign))
        for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
        if isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name) and t.value.id in modules
    ]
    if path.name in PATCHES_KNOWN:
        assert patched, f"{path.name} patches nothing any more: drop it from PATCHES_KNOWN"
    else:
        assert not patched, f"{path.name} assigns to the package's {patched}"


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_a_study_uses_only_the_public_api(path: Path) -> None:
    tree = _tree(path)
    inner = [
        f"{node.module} (line {node.lineno})"
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("eventswarm")
    ] + [
        f"{a.name} (line {node.lineno})"
        for node in ast.walk(tree)
        if isinstance(node, ast.Import)
        for a in node.names
        if a.name.startswith("eventswarm.")
    ]
    private = [
        f"{node.value.id}.{node.attr} (line {node.lineno})"
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "es"
        and node.attr.startswith("_")
    ]
    assert not private, f"{path.name} uses private names of the API: {private}"
    if path.name in TOOLS:
        return
    assert not inner, f"{path.name} imports the package's modules, not `eventswarm as es`: {inner}"


def test_every_tool_is_a_script() -> None:
    assert TOOLS <= {p.name for p in SCRIPTS}, sorted(TOOLS - {p.name for p in SCRIPTS})


def test_every_study_file_a_script_names_ships() -> None:
    named = {
        name
        for path in SCRIPTS
        for name in re.findall(r'"([\w-]+\.toml)"', path.read_text(encoding="utf-8"))
    }
    studies = {n for n in named if n.endswith("-study.toml") or n.endswith("-seeds.toml")}
    assert len(studies) >= 10, studies
    missing = sorted(n for n in studies if not (SCENARIOS / n).is_file())
    assert not missing, missing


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
