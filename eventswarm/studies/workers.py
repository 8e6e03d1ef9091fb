"""Local worker processes of a sweep that die with it, and whose deaths are results.

:func:`run_pool` runs tasks on ``k`` worker processes, one task at a time
each, and yields what each task returned, or a :class:`Death` when the worker
running it died (killed by a signal such as the OOM killer's SIGKILL, a
segfault, a CPU-time limit's SIGXCPU, or an exit without a result). The dead
worker is replaced and the other tasks go on; the caller decides what a death
means (a sweep makes it a ``failed`` row).

Workers never outlive the process that started them:

- they are its direct children (``spawn``: a forked child would inherit the
  parent's threads' locks -- numba's, Dask's, a notebook's -- held or not),
  started without re-running the caller's ``__main__`` (:func:`_main_hidden`), and ask the kernel for SIGKILL
  when it dies (``prctl(PR_SET_PDEATHSIG)``, Linux);
- a thread in each watches the parent (a ``pidfd`` where the system has
  one, else polling), for systems without ``PR_SET_PDEATHSIG``;
- an idle worker also ends when its pipe to the parent closes.

Workers ignore SIGINT (a Ctrl-C reaches the whole process group): the parent
stops them when it is interrupted, so that an interrupted run is discarded,
never mistaken for a dead worker. :func:`sigterm_as_interrupt` makes SIGTERM
interrupt the parent as SIGINT does.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import select
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

__all__ = ["Death", "describe_exit", "run_pool", "sigterm_as_interrupt"]

_PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class Death:
    """A worker died while running a task.

    Attributes
    ----------
    index : int
        The task's index in the sequence given to :func:`run_pool`.
    reason : str
        How it died, e.g. ``killed by signal 9 (SIGKILL)`` or ``exited with code 3``.
    """

    index: int
    reason: str


def describe_exit(exitcode: int | None) -> str:
    """Say how a process with this :attr:`multiprocessing.Process.exitcode` ended."""
    if exitcode is None:
        return "ended for an unknown reason"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown signal"
        return f"killed by signal {-exitcode} ({name})"
    return f"exited with code {exitcode} without a result"


def _die_with_parent(parent: int) -> None:
    """Have the kernel kill this process when its parent dies, and watch the parent too."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the watcher below does it
        pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)

    def watch() -> None:
        try:
            fd = os.pidfd_open(parent)
        except (AttributeError, OSError):
            fd = None
        if fd is not None:
            select.select([fd], [], [])
        else:
            while os.getppid() == parent:
                time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _serve(conn: Connection, parent: int, function: Callable[..., Any]) -> None:
    """Worker loop: receive ``(index, args)``, send ``(index, function(*args))``, until EOF."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    while True:
        try:
            index, args = conn.recv()
        except (EOFError, OSError):
            return
        result = function(*args)
        try:
            conn.send((index, result))
        except OSError:  # the parent is gone
            return


@contextmanager
def _main_hidden() -> Iterator[None]:
    """Start worker processes that never run the caller's ``__main__`` again.

    A process started by ``multiprocessing`` with ``spawn`` (or ``forkserver``)
    first re-imports the parent's ``__main__`` -- from its file, or by module
    name under ``python -m`` -- so that objects defined there can be unpickled.
    A script without ``if __name__ == "__main__":`` would then run again in
    every worker (its own sweep, refused by the lock: every run failed), and
    a script read from stdin (``<stdin>``) cannot be re-read at all. The
    workers need nothing from ``__main__``: they run a function of the
    package on runs of the package. So while they start, ``__main__`` shows
    neither its file nor its module spec, and the child leaves it alone.
    """
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    hidden: dict[str, Any] = {
        name: main.__dict__[name] for name in ("__file__", "__spec__") if name in main.__dict__
    }
    for name in hidden:
        if name == "__spec__":
            main.__spec__ = None
        else:
            del main.__file__
    try:
        yield
    finally:
        main.__dict__.update(hidden)


class _Worker:
    def __init__(self, ctx: Any, function: Callable[..., Any]) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(
            target=_serve, args=(child, os.getpid(), function), name="eventswarm-worker"
        )
        with _main_hidden():
            self.process.start()
        child.close()
        self.task: int | None = None

    def give(self, index: int, args: tuple[Any, ...]) -> None:
        self.task = index
        try:
            self.conn.send((index, args))
        except OSError:  # it died already: its sentinel tells, with the task it held
            pass

    def stop(self) -> None:
        self.conn.close()
        if self.process.is_alive():
            self.process.kill()
        self.process.join()


def run_pool(
    function: Callable[..., Any], tasks: Sequence[tuple[Any, ...]], workers: int
) -> Iterator[tuple[int, Any] | Death]:
    """Run ``function(*task)`` for every task on ``workers`` processes.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled by reference).
    tasks : sequence of tuple
        The arguments of each call.
    workers : int
        Worker processes (at most one per task).

    Yields
    ------
    (int, object) or Death
        As tasks end, in any order: the task's index and what ``function``
        returned, or the :class:`Death` of the worker that ran it. An exception
        raised by ``function`` kills its worker (exit code 1) and is a death too;
        let ``function`` catch what it can.
    """
    if not tasks:
        return
    ctx = multiprocessing.get_context("spawn")
    todo = list(range(len(tasks)))[::-1]
    pool: list[_Worker] = []
    try:
        for _ in range(min(workers, len(tasks))):
            worker = _Worker(ctx, function)
            pool.append(worker)
            index = todo.pop()
            worker.give(index, tasks[index])
        while pool:
            ready = wait([w.conn for w in pool] + [w.process.sentinel for w in pool])
            for worker in list(pool):
                if worker.conn not in ready and worker.process.sentinel not in ready:
                    continue
                message = None
                try:
                    if worker.conn.poll():
                        message = worker.conn.recv()
                except (EOFError, OSError):
                    message = None
                if message is not None:
                    yield message
                    worker.task = None
                    if todo:
                        index = todo.pop()
                        worker.give(index, tasks[index])
                    else:
                        pool.remove(worker)
                        worker.stop()
                    continue
                # No result: the worker is dead, or about to be (its pipe closed).
                worker.process.join()
                pool.remove(worker)
                lost = worker.task
                worker.stop()
                if lost is not None:
                    yield Death(lost, describe_exit(worker.process.exitcode))
                if todo:
                    fresh = _Worker(ctx, function)
                    pool.append(fresh)
                    index = todo.pop()
                    fresh.give(index, tasks[index])
    finally:
        for worker in pool:
            worker.stop()


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Make SIGTERM raise :class:`KeyboardInterrupt`, as SIGINT does, for the body of a ``with``.

    Only in the main thread (elsewhere signals cannot be handled); the
    previous handler is restored after.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
