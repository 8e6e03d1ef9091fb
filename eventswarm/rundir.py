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

#: Longest file name most file systems take, in bytes.
NAME_MAX = 255

#: Free space below which no run directory is started [bytes].
MIN_FREE = 1 << 20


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


class RunDirError(ValueError):
    """A run directory that cannot be written: a name or path that is not usable."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


def is_replaceable(directory: Path) -> bool:
    """Whether ``directory`` may be replaced by a new run: absent, empty, or a run directory.

    A run directory holds files only, among them ``config.toml`` (and, since
    manifests exist, ``manifest.json``); anything else (a home directory, a
    sweep directory) is never replaced.
    """
    if not directory.exists() and not directory.is_symlink():
        return True
    if not directory.is_dir() or directory.is_symlink():
        return False
    entries = list(directory.iterdir())
    if not entries:
        return True
    names = {p.name for p in entries}
    return all(p.is_file() for p in entries) and ("config.toml" in names or MANIFEST in names)


def check_target(directory: str | Path) -> Path:
    """Check that a run can be written at ``directory``, before it is simulated.

    Raises
    ------
    RunDirError
        If ``directory`` exists and is not a run directory (it is never
        replaced), or its parent cannot be created or written.
    """
    directory = Path(directory)
    name = directory.absolute().name
    if len(name.encode()) > NAME_MAX:
        raise RunDirError(
            f"--out: the name {name[:40]}... is {len(name.encode())} bytes long; "
            f"file names take at most {NAME_MAX}"
        )
    if len(str(directory.absolute()).encode()) > 4000:
        raise RunDirError(f"--out: the path is too long ({len(str(directory.absolute()))} bytes)")
    if not is_replaceable(directory):
        raise RunDirError(
            f"{directory} exists and is not a run directory; choose another --out "
            "(a run replaces only an earlier run directory)"
        )
    parent = directory.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunDirError(f"{parent}: cannot create it: {exc.strerror or exc}") from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RunDirError(f"{parent}: not writable")
    free = os.statvfs(parent)
    if free.f_bavail * free.f_frsize < MIN_FREE:
        raise RunDirError(f"{parent}: no space left on its file system (under 1 MiB free)")
    return directory


def default_run_dir(scenario: Any, seed: int, overridden: bool) -> Path:
    """Return the default run directory of ``eventswarm run``: ``runs/<scenario>-seed<N>``.

    With ``--set`` overrides a short digest of the resolved scenario is
    appended (``runs/paper-open-seed0-1a2b3c4d``), so that runs with different
    overrides never replace each other, and the same overrides find the same
    directory. The scenario's name is made a safe file name
    (:func:`safe_name`).
    """
    name = f"{safe_name(scenario.name)}-seed{seed}"
    if overridden:
        import tomli_w

        from eventswarm.config.scenario import scenario_to_dict

        text = tomli_w.dumps(scenario_to_dict(scenario))
        name += "-" + hashlib.sha256(text.encode()).hexdigest()[:8]
    return Path("runs") / name


def safe_name(text: str, limit: int = 120) -> str:
    """Return ``text`` as one safe file name: no path separators, no control characters.

    Characters other than letters, digits, ``.``, ``_``, ``+``, ``=``, ``,``
    and ``-`` become ``_``, and so does a leading ``.``; a name that had to change, or is longer than ``limit`` bytes, ends with a
    short digest of the original, so that two different names stay apart.
    """
    import re

    clean = re.sub(r"[^A-Za-z0-9._+=,-]", "_", text)
    if clean.startswith("."):  # neither hidden nor ``..``
        clean = "_" + clean[1:]
    if clean == text and len(clean.encode()) <= limit:
        return clean
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{clean[: limit - 9]}-{digest}"
