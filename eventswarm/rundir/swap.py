"""Where a run directory goes: written whole beside its place and swapped in, never a mix.

A run directory is written whole under a temporary name beside its final one
(:func:`temp_path`), ends with its manifest (:mod:`eventswarm.rundir.manifest`),
and is renamed into place (:func:`swap_in`), so a reader sees the old run or the
new one, never a mix. What a writer killed before it was done left behind is
removed by the next writer (:func:`remove_leftovers`). :func:`check_target` says,
before a run is simulated, whether it can be written where it is asked to go,
and :func:`default_run_dir` and :func:`safe_name` name run directories.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import secrets
import shutil
import socket
import time
from pathlib import Path
from typing import Any

from eventswarm.rundir.manifest import MANIFEST, is_replaceable

__all__ = [
    "MIN_FREE",
    "RUN_NAME_MAX",
    "TMP_PREFIX",
    "RunDirError",
    "check_target",
    "default_run_dir",
    "discard",
    "remove_leftovers",
    "safe_name",
    "swap_in",
    "temp_path",
]

#: Prefix of every temporary name given beside a run directory. Run directory names
#: and run ids never start with ``.`` (:func:`safe_name`), so never with this.
TMP_PREFIX = ".eventswarm-"

#: Longest file name most file systems take, in bytes.
NAME_MAX = 255

#: Longest run directory name [bytes]: room is left for the temporary name's prefix.
RUN_NAME_MAX = 200

#: Free space below which no run directory is started [bytes].
MIN_FREE = 1 << 20


def _host() -> str:
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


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
