"""The lock of a study directory: one writer at a time, a killed writer's lock taken over.

A sweep (and a ``plot`` that writes into the directory) holds
:func:`study_lock` on ``DIR`` for as long as it uses it. The lock is an
exclusive ``flock`` on ``DIR/.lock``, a file that also records the holder (its
command, process id, host and start time) so that a refused second user can be
told who holds it. The kernel releases an ``flock`` when its process ends, in
whatever way, so the lock of a sweep killed by SIGKILL, or by the OOM killer,
is free at once: the next sweep takes the file over and rewrites the holder.
The lock file is removed when the holder releases it, so a directory holds
``.lock`` only while it is in use (or after its user was killed).

The file descriptor is not inherited by child processes (Python opens files
close-on-exec, and the sweep's workers fork from a server that never saw it),
so an orphaned worker cannot keep a directory locked.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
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


@contextmanager
def study_lock(directory: str | Path, command: str = "eventswarm") -> Iterator[Path]:
    """Hold the lock of ``directory`` (which must exist) for the body of a ``with``.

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
        At once, without waiting, if another process holds the lock.
    """
    directory = Path(directory)
    path = directory / LOCK_NAME
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise LockError(
                    _describe(directory, holder(directory))
                    + "; wait for it to end, or stop it, and start again"
                ) from None
            raise
        # The holder before us may have removed the file between our open and
        # our flock: then we hold a lock on a file nobody else will see. Retry.
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        record = {
            "command": command,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "since": time.time(),
            "argv": sys.argv,
        }
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
        yield path
    finally:
        # Removed while still held, so that nobody locks a file about to vanish.
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass
        os.close(fd)
