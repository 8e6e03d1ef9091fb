"""The package's architecture, read from its imports (``TYPE_CHECKING`` imports included).

Each subsystem folder may import only the folders below it in
``docs/architecture.md``'s table; no module imports another that imports
it back, directly or through others.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "eventswarm"

#: What each subsystem may import (besides itself), as docs/architecture.md states.
ALLOWED = {
    "core": set(),
    "model": {"core"},
    "config": {"core"},
    # The public controller API: what a user's controller imports.
    "controllers": {"core", "model", "config"},
    "space": {"core", "model", "config"},
    "radio": {"core", "model", "config", "space"},
    "metrics": {"core", "model", "config"},
    "swarm": {"core", "model", "config", "space", "radio", "metrics", "controllers"},
    # The run directory: a run's files written whole and read back, its manifest, the swap.
    "rundir": {"core", "config"},
    "run": {
        "core",
        "model",
        "config",
        "space",
        "radio",
        "metrics",
        "controllers",
        "swarm",
        "rundir",
    },
    "graph": {"core", "model", "config", "space", "metrics", "rundir"},
    "figures": {"core", "model", "config", "space", "metrics", "graph", "rundir", "studies"},
    "studies": {"core", "model", "config", "metrics", "run", "rundir"},
    "cli": {
        "core",
        "controllers",
        "model",
        "config",
        "space",
        "metrics",
        "graph",
        "run",
        "rundir",
        "studies",
        "figures",
        "view",
        "api",
    },
    "view": {"core", "model", "config", "space", "metrics", "graph", "rundir"},
    # eventswarm.write_run draws final.png with figures.state (imported when it draws);
    # the names for the analysis of runs come from graph, metrics, space and figures.
    "api": {
        "config",
        "model",
        "controllers",
        "run",
        "rundir",
        "studies",
        "figures",
        "graph",
        "metrics",
        "space",
    },
    "scenarios": set(),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every eventswarm module ``path`` imports, anywhere in it (functions and TYPE_CHECKING blocks too)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("eventswarm"):
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    out.add(
                        full
                        if (PACKAGE.parent / (full.replace(".", "/") + ".py")).exists()
                        else node.module
                    )
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("eventswarm")}
    return out


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for path in PACKAGE.rglob("*.py"):
        if "__pycache__" in path.parts:
            continue
        name = _module_name(path)
        g.add_node(name)
        for target in _imports(path):
            if target != name:
                g.add_edge(name, target)
    return g


def _room(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "api"
    return parts[1]


def test_no_module_imports_itself_back() -> None:
    cycles = list(nx.simple_cycles(_graph()))
    assert cycles == []


def test_the_package_uses_absolute_imports_only() -> None:
    relative = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if any(
            isinstance(n, ast.ImportFrom) and n.level > 0
            for n in ast.walk(ast.parse(p.read_text()))
        )
    ]
    assert relative == []


@pytest.mark.parametrize("room", sorted(ALLOWED))
def test_each_subsystem_imports_only_what_lies_below_it(room: str) -> None:
    g = _graph()
    wrong = sorted(
        (a, b)
        for a, b in g.edges
        if _room(a) == room
        and _room(b) != room
        and _room(b) not in ALLOWED[room]
        and b != "eventswarm"
    )
    assert wrong == []


def test_each_folder_says_what_it_holds() -> None:
    """Each folder's ``__init__`` has a docstring, and every module it names exists."""
    import re

    silent, missing = [], []
    for init in sorted(PACKAGE.rglob("__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        if not doc.strip():
            silent.append(str(init.relative_to(PACKAGE)))
        for name in re.findall(r":mod:`~?(eventswarm[\w.]*)`", doc):
            path = PACKAGE.parent / name.replace(".", "/")
            if not (path.with_suffix(".py").exists() or (path / "__init__.py").exists()):
                missing.append(f"{init.relative_to(PACKAGE)}: {name}")
    assert silent == [] and missing == []


#: What one person reads in a sitting (docs/architecture.md, "Size").
MODULE_LINES = 600
FUNCTION_LINES = 100


def test_no_module_or_function_outgrows_a_sitting() -> None:
    too_long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        name = path.relative_to(PACKAGE.parent)
        if (lines := len(text.splitlines())) > MODULE_LINES:
            too_long.append(f"{name}: {lines} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno is not None
                if (lines := node.end_lineno - node.lineno + 1) > FUNCTION_LINES:
                    too_long.append(f"{name}: {node.name} is {lines} lines")
    assert too_long == []


def test_every_folder_of_the_package_is_installed() -> None:
    # pyproject.toml lists the packages a wheel holds: a folder left out installs without it.
    import tomllib

    listed = set(
        tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["tool"]["setuptools"][
            "packages"
        ]
    )
    folders = {
        ".".join(p.parent.relative_to(PACKAGE.parent).parts) for p in PACKAGE.rglob("__init__.py")
    }
    assert folders - listed == set()
