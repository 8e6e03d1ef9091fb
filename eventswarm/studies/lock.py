"""The lock of a study directory: one writer at a time, a killed writer's lock taken over.

A sweep (and a ``plot`` that writes into the directory) holds
:func:`study_lock` on ``DIR`` for as long as it uses it. The lock is an
exclusive ``flock`` on ``DIR/.lock``, a file that also records the holder (its
command, process id, host and start time) so that a refused second user can be
told who holds it. The kernel releases an ``flock`` when its process ends, in
whatever way, so the lock of a sweep killed by SIGKILL, or by the OOM killer,
is free at once: the next sweep takes the file over and rewrites the holder.
The lock file is removed when the holder releases it, so a directory holds
``.lock`` only while it is in use (or after its user was killed). A ``.lock``
that is not such a file (a link, a file of another program) is left alone and
the directory refused.

The file descriptor is not inherited by child processes (Python opens files
close-on-exec, and the sweep's workers fork from a server that never saw it),
so an orphaned worker cannot keep a directory locked.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import secrets
import socket
import stat
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["LOCK_NAME", "LockError", "holder", "study_lock"]

#: Name of the lock file inside a study directory.
LOCK_NAME = ".lock"


class LockError(RuntimeError):
    """A study directory that another process is using."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


def holder(directory: str | Path) -> dict[str, Any] | None:
    """Return the holder recorded in ``directory``'s lock file, or ``None`` if none is readable."""
    try:
        data = json.loads((Path(directory) / LOCK_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _describe(directory: Path, info: dict[str, Any] | None) -> str:
    if info is None:
        return f"{directory} is in use by another eventswarm process"
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(info.get("since", 0))))
    return (
        f"{directory} is in use by {info.get('command', 'eventswarm')} "
        f"(pid {info.get('pid', '?')} on {info.get('host', '?')}, since {since})"
    )


def _is_record(data: bytes) -> bool:
    """Whether ``data`` is a holder record this module wrote (else the file is someone else's)."""
    try:
        record = json.loads(data)
    except ValueError:
        return False
    return isinstance(record, dict) and {"command", "pid", "host", "since"} <= set(record)


def _record(command: str) -> bytes:
    record = {
        "command": command,
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since": time.time(),
        "argv": sys.argv,
    }
    return (json.dumps(record) + "\n").encode()


def _busy(directory: Path) -> LockError:
    return LockError(
        _describe(directory, holder(directory))
        + "; wait for it to end, or stop it, and start again"
    )


def _foreign(path: Path, what: str) -> LockError:
    return LockError(
        f"{path} is {what}, not the lock of an eventswarm sweep; it is left alone: "
        "remove it, or choose another directory"
    )


def _flock(fd: int) -> bool:
    """Take the exclusive ``flock`` of ``fd`` without waiting; ``False`` if another holds it."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        raise
    return True


def _create(directory: Path, path: Path, command: str) -> int | None:
    """Publish a new lock file holding our record, already locked; ``None`` if one appeared.

    The file is written and locked under a name of its own, then linked to
    ``.lock`` (a link fails if anything, a symbolic link included, is there), so
    that nobody ever sees a ``.lock`` without its holder's record.
    """
    tmp = directory / f"{LOCK_NAME}.{os.getpid()}.{secrets.token_hex(4)}"
    fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # nobody else knows the file yet
        os.pwrite(fd, _record(command), 0)
        os.link(tmp, path, follow_symlinks=False)
    except FileExistsError:
        os.close(fd)
        return None
    except BaseException:
        os.close(fd)
        raise
    finally:
        tmp.unlink(missing_ok=True)
    return fd


def _take_over(directory: Path, path: Path, command: str) -> int | None:
    """Lock the existing ``.lock`` of a holder that is gone; ``None`` if it vanished meanwhile.

    Raises
    ------
    LockError
        If another process holds it, or it is not a lock file of this module
        (a link, a directory, a file with something else in it).
    """
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _foreign(path, "a symbolic link") from None
        if exc.errno == errno.EISDIR:
            raise _foreign(path, "a directory") from None
        raise
    try:
        if not _flock(fd):
            raise _busy(directory)
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise _foreign(path, "not a regular file")
        # Read only once it is ours: a live holder has written its record before linking.
        if not _is_record(os.pread(fd, 1 << 16, 0)):
            raise _foreign(path, "a file with something else in it")
        if not _same(fd, path):  # its holder removed it between our open and our flock
            os.close(fd)
            return None
        os.ftruncate(fd, 0)
        os.pwrite(fd, _record(command), 0)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _same(fd: int, path: Path) -> bool:
    try:
        return os.path.samestat(os.fstat(fd), os.stat(path, follow_symlinks=False))
    except FileNotFoundError:
        return False


@contextmanager
def study_lock(directory: str | Path, command: str = "eventswarm") -> Iterator[Path]:
    """Hold the lock of ``directory`` (which must exist) for the body of a ``with``.

    The lock file is created only by a caller that has decided to use the
    directory, is never a followed link, and is removed at the end only if it
    is still the file this call locked. A ``.lock`` that this module did not
    write (a link, a directory, a file of some other program) is never
    locked, rewritten or removed.

    Parameters
    ----------
    directory : str or Path
        The study directory.
    command : str
        What holds it, for the message a refused user reads (``eventswarm sweep``).

    Yields
    ------
    Path
        The lock file.

    Raises
    ------
    LockError
        At once, without waiting, if another process holds the lock, or
        ``DIR/.lock`` is not a lock file of this module.
    """
    directory = Path(directory)
    path = directory / LOCK_NAME
    while True:
        fd = _take_over(directory, path, command)
        if fd is None:
            fd = _create(directory, path, command)
        if fd is not None:
            break
    try:
        yield path
    finally:
        # Removed while still held, so that nobody locks a file about to vanish; and only
        # if it is still ours.
        if _same(fd, path):
            path.unlink(missing_ok=True)
        os.close(fd)
