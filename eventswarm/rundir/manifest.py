"""What makes a run directory whole: its manifest, the run it names, and what may replace it.

Every run directory written by ``eventswarm run`` or by a sweep ends with
``manifest.json``, written after every other file has been written and synced.
It says that this package wrote the directory (``written_by``, ``kind``), which
run it holds (``identity``: the scenario's name and digest, the seed and, in a
sweep, the run id) and the name, size and SHA-256 of each file. A directory is
*complete* when its manifest is readable, every file it lists is there with
that size and digest, it holds no other file (but the pages and figures that
``view`` and ``plot`` write into it, :data:`DERIVED`) and, when the reader
knows which run it expects, the identity is that run's (:func:`problem` says
what is wrong otherwise). Only a complete run directory, an empty one or
nothing may be replaced by a new run (:func:`is_replaceable`).
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "DERIVED",
    "KIND",
    "MANIFEST",
    "WRITTEN_BY",
    "is_replaceable",
    "manifest_bytes",
    "problem",
    "read_identity",
    "run_identity",
    "scenario_digest",
    "write_files",
    "write_manifest",
]

#: Name of the manifest of a run directory.
MANIFEST = "manifest.json"

#: What the manifest of every run directory this package wrote says of it.
WRITTEN_BY = "eventswarm"
KIND = "run"

#: Files that ``eventswarm view`` and ``eventswarm plot`` write into a run directory by
#: default: derived from the run, not in its manifest, and replaced with it.
DERIVED = ("view.html", "*-vs-t.png", "*-vs-t.svg", "*-vs-t.csv")


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def scenario_digest(config: Mapping[str, Any]) -> str:
    """Return the SHA-256 of a resolved scenario (:func:`~eventswarm.config.scenario.scenario_to_dict`)."""
    import tomli_w

    return _digest(tomli_w.dumps(dict(config)).encode())


def run_identity(config: Mapping[str, Any], seed: int, run_id: str | None = None) -> dict[str, Any]:
    """Return the identity a manifest records: scenario name and digest, seed, run id."""
    identity: dict[str, Any] = {
        "scenario": config.get("name"),
        "scenario_digest": scenario_digest(config),
        "seed": int(seed),
    }
    if run_id is not None:
        identity["run_id"] = run_id
    return identity


def manifest_bytes(files: Mapping[str, bytes], identity: Mapping[str, Any]) -> bytes:
    """Return the text of the manifest of run ``identity`` holding ``files`` (name to content)."""
    entries = {
        name: {"size": len(data), "sha256": _digest(data)}
        for name, data in sorted(files.items())
        if name != MANIFEST
    }
    manifest = {"written_by": WRITTEN_BY, "kind": KIND, "identity": dict(identity)}
    return (json.dumps({**manifest, "files": entries}, indent=2) + "\n").encode()


def _write(path: Path, data: bytes) -> None:
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def write_files(directory: Path, files: Mapping[str, bytes], identity: Mapping[str, Any]) -> None:
    """Write ``files`` into ``directory`` (synced), then the manifest of run ``identity``, last."""
    for name, data in files.items():
        if name != MANIFEST:
            _write(directory / name, data)
    _write(directory / MANIFEST, manifest_bytes(files, identity))


def write_manifest(directory: Path, identity: Mapping[str, Any]) -> None:
    """Write the manifest of run ``identity`` for the files now in ``directory`` (synced first)."""
    files = {}
    for path in sorted(directory.iterdir()):
        if path.is_file() and path.name != MANIFEST:
            with open(path, "rb") as fh:
                files[path.name] = fh.read()
                os.fsync(fh.fileno())
    _write(directory / MANIFEST, manifest_bytes(files, identity))


def _manifest(directory: Path) -> tuple[dict[str, Any] | None, str]:
    """Return the manifest of ``directory`` if this package wrote it, else ``None`` and why not."""
    try:
        data = (directory / MANIFEST).read_bytes()
    except FileNotFoundError:
        return None, f"no {MANIFEST} (it is written last)"
    except OSError:
        return None, f"unreadable {MANIFEST}"
    return _parse_manifest(data)


def _parse_manifest(data: bytes) -> tuple[dict[str, Any] | None, str]:
    try:
        manifest: Any = json.loads(data)
    except ValueError:
        return None, f"unreadable {MANIFEST}"
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), dict):
        return None, f"unreadable {MANIFEST}"
    if manifest.get("written_by") != WRITTEN_BY or manifest.get("kind") != KIND:
        return None, f"{MANIFEST} does not say eventswarm wrote the run (an older or foreign one)"
    if not isinstance(manifest.get("identity"), dict):
        return None, f"{MANIFEST} does not say which run it holds"
    return manifest, ""


def read_identity(directory: str | Path) -> dict[str, Any] | None:
    """Return the identity recorded in the manifest of ``directory``, or ``None``."""
    manifest, _ = _manifest(Path(directory))
    return None if manifest is None else dict(manifest["identity"])


def _derived(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for pattern in DERIVED)


def _entries(directory: Path, listed: Mapping[str, Any]) -> str | None:
    """Say which entry of ``directory`` is not one of its manifest's files, or ``None``."""
    for path in sorted(directory.iterdir()):
        if path.name == MANIFEST or (path.name not in listed and _derived(path.name)):
            continue
        if path.name not in listed:
            return f"{path.name} is not in its {MANIFEST}"
        if path.is_symlink() or not path.is_file():
            return f"{path.name} is not a regular file"
    return None


def problem(directory: str | Path, expect: Mapping[str, Any] | None = None) -> str | None:
    """Say what makes ``directory`` an incomplete run directory, or return ``None`` if complete.

    Complete: a real directory (not a link) whose manifest this package wrote,
    every file it lists present with the size and SHA-256 it records, no other
    file but :data:`DERIVED` ones, and an identity that has every key and value
    of ``expect`` (the run the caller expects there).
    """
    directory = Path(directory)
    if directory.is_symlink():
        return "a symbolic link, not a run directory"
    if not directory.is_dir():
        return "not a directory" if directory.exists() else "missing"
    manifest, why = _manifest(directory)
    if manifest is None:
        return why
    identity = manifest["identity"]
    for key, value in (expect or {}).items():
        if identity.get(key) != value:
            return (
                f"its {MANIFEST} says it holds {key} {identity.get(key)!r}, not {value!r} "
                "(a directory of another run)"
            )
    files = manifest["files"]
    if (stray := _entries(directory, files)) is not None:
        return stray
    for name, entry in files.items():
        if not isinstance(entry, dict) or not isinstance(entry.get("size"), int):
            return f"unreadable {MANIFEST} (its entry of {name} is {entry!r})"
        try:
            data = (directory / name).read_bytes()
        except FileNotFoundError:
            return f"{name} is missing"
        except OSError as exc:
            return f"{name} cannot be read ({exc.strerror})"
        if len(data) != entry["size"]:
            return f"{name} has {len(data)} bytes, not {entry['size']}"
        if _digest(data) != entry.get("sha256"):
            return f"{name} differs from what was written"
    return None


def is_replaceable(directory: Path) -> bool:
    """Whether ``directory`` may be replaced by a new run.

    Only if it is absent, an empty directory, or a run directory this package
    wrote: a real directory whose manifest says so and lists every file in it
    (but :data:`DERIVED` ones), subdirectories and links excluded. Anything else
    (a project with a ``config.toml``, a web folder with a ``manifest.json``, a
    sweep directory, a link) is never replaced.
    """
    # The directory is opened once and read through its descriptor, so that the
    # answer is about one directory even while other writers swap theirs in and
    # move this one aside (a renamed directory keeps its entries).
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    except FileNotFoundError:
        return True
    except OSError:
        return False  # a link, a file, or unreadable
    try:
        with os.scandir(fd) as listing:
            entries = {entry.name: entry.is_file(follow_symlinks=False) for entry in listing}
        if not entries:
            return True
        if not entries.get(MANIFEST):
            return False
        manifest_fd = os.open(MANIFEST, os.O_RDONLY | os.O_NOFOLLOW, dir_fd=fd)
        with os.fdopen(manifest_fd, "rb") as fh:
            manifest, _ = _parse_manifest(fh.read())
    except OSError:
        return False
    finally:
        os.close(fd)
    if manifest is None:
        return False
    listed = manifest["files"]
    for name, regular in entries.items():
        if name == MANIFEST or (name not in listed and _derived(name)):
            continue
        if name not in listed or not regular:
            return False
    return True
