"""Run directories that are whole or absent: a manifest written last, and a swap into place.

Every run directory written by ``eventswarm run`` or by a sweep ends with
``manifest.json``, written after every other file has been written and synced:
the name, size and SHA-256 of each file. A directory is *complete* when its
manifest is readable and every file it lists is there with that size and
digest (:func:`problem` says what is wrong otherwise). A directory is written
whole under a temporary name beside its final one and renamed into place
(:func:`swap_in`), so a reader sees the old run or the new one, never a mix.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["MANIFEST", "manifest_bytes", "problem", "swap_in", "write_files", "write_manifest"]

#: Name of the manifest of a run directory.
MANIFEST = "manifest.json"


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def manifest_bytes(files: Mapping[str, bytes]) -> bytes:
    """Return the text of the manifest of a run directory holding ``files`` (name to content)."""
    entries = {
        name: {"size": len(data), "sha256": _digest(data)}
        for name, data in sorted(files.items())
        if name != MANIFEST
    }
    return (json.dumps({"files": entries}, indent=2) + "\n").encode()


def _write(path: Path, data: bytes) -> None:
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def write_files(directory: Path, files: Mapping[str, bytes]) -> None:
    """Write ``files`` into ``directory`` (synced), then their manifest, last."""
    for name, data in files.items():
        if name != MANIFEST:
            _write(directory / name, data)
    _write(directory / MANIFEST, manifest_bytes(files))


def write_manifest(directory: Path) -> None:
    """Write the manifest of the files now in ``directory`` (after syncing them)."""
    files = {}
    for path in sorted(directory.iterdir()):
        if path.is_file() and path.name != MANIFEST:
            with open(path, "rb") as fh:
                files[path.name] = fh.read()
                os.fsync(fh.fileno())
    _write(directory / MANIFEST, manifest_bytes(files))


def problem(directory: Path) -> str | None:
    """Say what makes ``directory`` an incomplete run directory, or return ``None`` if complete.

    Complete: its manifest is readable and every file it lists is present with
    the size and SHA-256 it records.
    """
    try:
        manifest: Any = json.loads((directory / MANIFEST).read_bytes())
        files = manifest["files"]
        if not isinstance(files, dict):
            raise TypeError
    except FileNotFoundError:
        return f"no {MANIFEST} (it is written last)"
    except (OSError, ValueError, KeyError, TypeError):
        return f"unreadable {MANIFEST}"
    for name, entry in files.items():
        path = directory / name
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return f"{name} is missing"
        except OSError as exc:
            return f"{name} cannot be read ({exc.strerror})"
        if not isinstance(entry, dict) or len(data) != entry.get("size"):
            return f"{name} has {len(data)} bytes, not {entry.get('size')}"
        if _digest(data) != entry.get("sha256"):
            return f"{name} differs from what was written"
    return None


def swap_in(tmp: Path, final: Path) -> None:
    """Put the complete directory ``tmp`` at ``final``, replacing whatever was there, whole.

    The old directory is moved aside first and removed only once ``tmp`` is in
    place, so an interruption leaves the old run or the new one (and at worst
    a leftover ``.old-`` directory beside it), never a mix of both.
    """
    if final.is_symlink() or final.is_file():
        final.unlink()
    if final.exists():
        old = final.with_name(f".old-{final.name}")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(final, old)
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)
