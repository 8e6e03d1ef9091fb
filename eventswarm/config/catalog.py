"""The built-in scenarios: the TOML files shipped inside the package.

They live in the repository's top-level ``scenarios/`` directory, installed
as the package ``eventswarm.scenarios``, so that ``eventswarm run
paper-obstacle`` works from any directory after ``pip install``.
"""

from __future__ import annotations

import tomllib
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

__all__ = ["builtin_scenarios", "describe", "find_builtin"]

_SUFFIX = ".toml"


def _checkout_directory() -> Path:
    """Return the top-level ``scenarios/`` directory of the source checkout this module is in."""
    # eventswarm/config/catalog.py -> the checkout's root.
    return Path(__file__).resolve().parents[2] / "scenarios"


def _directory() -> Traversable:
    try:
        return files("eventswarm.scenarios")
    except ModuleNotFoundError:
        # Imported from a source checkout that is not installed: the files
        # are in its top-level scenarios/ directory.
        return _checkout_directory()


def builtin_scenarios() -> dict[str, Traversable]:
    """Return the built-in scenario files by name (the file stem), sorted by name."""
    found = {
        res.name[: -len(_SUFFIX)]: res
        for res in _directory().iterdir()
        if res.is_file() and res.name.endswith(_SUFFIX)
    }
    return dict(sorted(found.items()))


def find_builtin(name: str) -> Traversable | None:
    """Return the built-in scenario ``name`` (with or without ``.toml``), or None.

    A name with a directory part is a path, never a built-in scenario.
    """
    if "/" in name or "\\" in name:
        return None
    stem = name[: -len(_SUFFIX)] if name.endswith(_SUFFIX) else name
    return builtin_scenarios().get(stem)


def describe(res: Traversable) -> str:
    """Return the ``description`` of a scenario or study file ("" if it has none or does not parse)."""
    try:
        data = tomllib.loads(res.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return ""
    text = data.get("description", "")
    text = " ".join(text.split()) if isinstance(text, str) else ""
    if isinstance(data.get("study"), dict):
        # A study file: run with `eventswarm sweep NAME --out DIR`.
        return f"study (eventswarm sweep): {text}".rstrip(": ")
    return text
