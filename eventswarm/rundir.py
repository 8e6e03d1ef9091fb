"""Run directories that are whole, absent, or known to be damaged; and what may replace them.

Every run directory written by ``eventswarm run`` or by a sweep ends with
``manifest.json``, written after every other file has been written and synced.
It says that this package wrote the directory (``written_by``, ``kind``), which
run it holds (``identity``: the scenario's name and digest, the seed and, in a
sweep, the run id) and the name, size and SHA-256 of each file. A directory is
*complete* when its manifest is readable, every file it lists is there with
that size and digest, it holds no other file (but the pages and figures that
``view`` and ``plot`` write into it, :data:`DERIVED`) and, when the reader
knows which run it expects, the identity is that run's (:func:`problem` says
what is wrong otherwise). A directory is written whole under a temporary name
beside its final one (:func:`temp_path`) and renamed into place
(:func:`swap_in`), so a reader sees the old run or the new one, never a mix.
"""

from __future__ import annotations

import errno
import fnmatch
import hashlib
import json
import os
import re
import secrets
import shutil
import socket
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "DERIVED",
    "KIND",
    "MANIFEST",
    "TMP_PREFIX",
    "WRITTEN_BY",
    "discard",
    "manifest_bytes",
    "problem",
    "read_identity",
    "remove_leftovers",
    "run_identity",
    "scenario_digest",
    "swap_in",
    "temp_path",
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

#: Prefix of every temporary name given beside a run directory. Run directory names
#: and run ids never start with ``.`` (:func:`safe_name`), so never with this.
TMP_PREFIX = ".eventswarm-"

#: Longest file name most file systems take, in bytes.
NAME_MAX = 255

#: Longest run directory name [bytes]: room is left for the temporary name's prefix.
RUN_NAME_MAX = 200

#: Free space below which no run directory is started [bytes].
MIN_FREE = 1 << 20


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


def _host() -> str:
    return _digest(socket.gethostname().encode())[:8]


def temp_path(final: Path, role: str = "tmp") -> Path:
    """Return a new temporary name beside ``final``: ``tmp`` for a run being written, ``old`` for one replaced.

    The name is unique to this writer (host, process id, a random token) and says
    who owns it, so that :func:`remove_leftovers` can tell a leftover of a killed
    writer from the work of a live one.
    """
    token = secrets.token_hex(4)
    return final.with_name(f"{TMP_PREFIX}{role}-{_host()}-{os.getpid()}-{token}-{final.name}")


_LEFTOVER = re.compile(re.escape(TMP_PREFIX) + r"(?:tmp|old)-([0-9a-f]{8})-(\d+)-[0-9a-f]{8}-")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def remove_leftovers(directory: Path) -> list[Path]:
    """Remove the temporary directories in ``directory`` whose writer is provably dead.

    A leftover is a directory named by :func:`temp_path` on this host whose
    process no longer exists (a writer killed by SIGKILL, a power cut). Those of
    live processes, of other hosts, and anything else are left alone.

    Returns
    -------
    list of Path
        What was removed.
    """
    removed: list[Path] = []
    try:
        entries = list(directory.iterdir())
    except OSError:
        return removed
    for path in entries:
        found = _LEFTOVER.match(path.name)
        if found is None or found[1] != _host() or _alive(int(found[2])):
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def discard(path: Path) -> None:
    """Remove ``path``, whatever it is; a symbolic link is removed, never what it points to."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        path.unlink(missing_ok=True)
    elif path.exists():
        shutil.rmtree(path)


def swap_in(tmp: Path, final: Path, replaceable: Any = None) -> None:
    """Put the complete directory ``tmp`` at ``final``, replacing what was there, whole.

    What is there is first moved aside (to a :func:`temp_path` of its own) and
    removed only once ``tmp`` is in place, so an interruption leaves the old
    run or the new one (and at worst a leftover beside it, which
    :func:`remove_leftovers` removes later), never a mix. Concurrent writers
    to one ``final`` each move aside what they find, so that the last one wins
    and none fails. ``replaceable(final)``, when given, is asked before
    anything there is moved: if it says no, :class:`RunDirError` is raised and
    ``tmp`` is left as it is.
    """
    aside = []
    try:
        for _ in range(1000):
            try:
                os.rename(tmp, final)  # onto nothing, or an empty directory
                return
            except OSError as exc:
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
                    raise
            if replaceable is not None and not _settles(replaceable, final):
                raise RunDirError(
                    f"{final} appeared while the run was written and is not a run directory"
                )
            old = temp_path(final, "old")
            try:
                os.rename(final, old)
            except FileNotFoundError:  # another writer moved it first
                continue
            aside.append(old)
        raise RunDirError(f"{final}: could not be replaced (other writers keep replacing it)")
    finally:
        for old in aside:
            discard(old)


def _settles(replaceable: Any, final: Path) -> bool:
    """Ask ``replaceable(final)`` again for a moment: another writer's swap may be under way."""
    for _ in range(20):
        if replaceable(final):
            return True
        time.sleep(0.01)
    return False


class RunDirError(ValueError):
    """A run directory that cannot be written: a name or path that is not usable."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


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


def check_target(directory: str | Path) -> Path:
    """Check that a run can be written at ``directory``, before it is simulated.

    Nothing is created: the directory and its missing parents are made when
    the run is written.

    Returns
    -------
    Path
        The directory, absolute, with ``.`` and ``..`` resolved as written.

    Raises
    ------
    RunDirError
        If ``directory`` names ``.`` or ``..``, exists and is not a run
        directory this package wrote (it is never replaced), or its parent
        cannot be created or written.
    """
    text = os.fspath(directory)
    final = Path(os.path.abspath(text))
    if Path(os.path.normpath(text)).name in ("", ".", ".."):
        raise RunDirError(
            f"--out {text}: name the run directory itself, not . or .. (a run replaces "
            "its directory whole)"
        )
    name = final.name
    if len(name.encode()) > RUN_NAME_MAX:
        raise RunDirError(
            f"--out: the name {name[:40]}... is {len(name.encode())} bytes long; "
            f"run directory names take at most {RUN_NAME_MAX}"
        )
    if len(str(final).encode()) > 4000:
        raise RunDirError(f"--out: the path is too long ({len(str(final))} bytes)")
    if not is_replaceable(final):
        raise RunDirError(
            f"{text} exists and is not a run directory written by eventswarm (its "
            f"{MANIFEST} would say so and list every file in it); choose another --out"
        )
    parent = final.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent  # created when the run is written
    if not parent.is_dir():
        raise RunDirError(f"{parent}: not a directory, cannot hold the run directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RunDirError(f"{parent}: not writable")
    free = os.statvfs(parent)
    if free.f_bavail * free.f_frsize < MIN_FREE:
        raise RunDirError(f"{parent}: no space left on its file system (under 1 MiB free)")
    return final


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
