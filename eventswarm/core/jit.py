"""How eventswarm's kernels are compiled: numba, cached once per install.

Every compiled kernel of the package is declared with :func:`kernel`, which is
``numba.njit(cache=True)``: the first run after an install compiles the kernels
and stores the machine code; every later run loads it. Where the cache goes:

* next to the package (``eventswarm/__pycache__/numba``) when that directory
  is writable, as for an editable install;
* otherwise (a read-only site-packages) in a user cache directory,
  ``$XDG_CACHE_HOME/eventswarm/numba`` (``~/.cache/eventswarm/numba`` by
  default). ``NUMBA_CACHE_DIR`` set by the user wins over both.

Either directory has one subdirectory per version of the package's sources
(a digest of every module): numba checks only the file of the kernel it
loads, while kernels compile in functions of other modules (the equations of
:mod:`eventswarm.model.equations`), so a change to any module starts a new cache.

The cache directory must be chosen before any kernel is declared:
:func:`configure` decides it and sets it in numba's configuration (even if
numba was imported first, as numba reads its environment only then), once,
when the first kernel is declared. Importing this module changes nothing.

:func:`warm_up` runs every registered kernel once on tiny inputs, so that
compilation (or loading from the cache) happens before a run's clock starts;
when something has to be compiled it says so in one line on stderr, with how
long that takes (:data:`COMPILE_NOTE`), and on a terminal counts the kernels
as they compile, on import and in the warm-up (not in a sweep's worker
processes, whose lines would cross the sweep's progress bar).

With ``NUMBA_DISABLE_JIT=1`` numba leaves the functions as plain Python: the
same code then runs, slowly, under a Python debugger.
"""

from __future__ import annotations

import atexit
import hashlib
import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

__all__ = [
    "COMPILE_NOTE",
    "cache_dir",
    "configure",
    "direct",
    "end_progress_line",
    "jitable",
    "kernel",
    "source_digest",
    "warm_up",
]

#: The package directory (this module is in its ``core`` folder).
_PACKAGE = Path(__file__).resolve().parent.parent


def _writable(path: Path) -> bool:
    return os.access(path, os.W_OK)


def source_digest(package: Path = _PACKAGE) -> str:
    """Return a digest of the package's modules (the version of its sources the cache is for)."""
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        h.update(path.relative_to(package).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir(
    package: Path = _PACKAGE,
    env: dict[str, str] | None = None,
    writable: Callable[[Path], bool] = _writable,
    digest: str | None = None,
) -> str:
    """Return the directory compiled kernels are cached in, or None for numba's own choice.

    Parameters
    ----------
    package : Path
        The package directory (where numba caches by default, in ``__pycache__``).
    env : dict, optional
        The environment to read (``os.environ`` by default).
    writable : callable, optional
        Tells whether a directory is writable (``os.access`` by default).
    digest : str, optional
        The version of the sources (:func:`source_digest` by default).

    Returns
    -------
    str
        ``NUMBA_CACHE_DIR`` if set; otherwise ``numba/<digest>`` in the
        package's ``__pycache__`` when that is writable, or in the user cache
        directory.
    """
    env = dict(os.environ) if env is None else env
    if env.get("NUMBA_CACHE_DIR"):
        return env["NUMBA_CACHE_DIR"]
    digest = source_digest(package) if digest is None else digest
    pycache = package / "__pycache__"
    target = pycache if pycache.exists() else package
    if writable(target):
        return str(pycache / "numba" / digest)
    base = env.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "eventswarm" / "numba" / digest)


import numba  # noqa: E402

#: The cache directory in use, once :func:`configure` has run.
_cache: str | None = None
#: Whether this version of the sources had no cache yet when it was configured.
_FRESH = False


def configure() -> str:
    """Point numba's kernel cache at :func:`cache_dir`, once; return the directory.

    Called by :func:`kernel` and :func:`jitable` before the first kernel is
    declared (a kernel looks its cache directory up when it is declared).
    numba reads ``NUMBA_CACHE_DIR`` only when it is first imported, which may
    have happened before eventswarm was: its configuration is set here
    instead, so that the cache always knows the sources' version.
    """
    global _cache, _FRESH
    if _cache is None:
        _cache = cache_dir()
        _FRESH = not os.path.isdir(_cache)
        numba.config.CACHE_DIR = _cache  # type: ignore[attr-defined]
    return _cache


F = TypeVar("F", bound=Callable[..., Any])

#: Every kernel, with the arguments of its warm-up call (a function returning them).
_KERNELS: list[tuple[Any, Callable[[], tuple[Any, ...]]]] = []


def kernel(
    warm: Callable[[], tuple[Any, ...]] | None = None,
    inline: bool = False,
    signature: Any = None,
    internal: bool = False,
) -> Callable[[F], F]:
    """Declare a compiled kernel: ``numba.njit(cache=True)``, registered for :func:`warm_up`.

    Parameters
    ----------
    warm : callable, optional
        Returns the arguments of one cheap call of the kernel that exercises
        its types; kernels only called by other kernels need none.
    inline : bool
        Compile the kernel into each kernel that calls it (``inline="always"``):
        for the small helpers of a hot loop, whose call would cost more than
        their work.
    signature : numba signature, optional
        The one signature of the kernel, compiled (or loaded) when it is
        declared. Without it numba compiles one version per distinct call,
        constants included: a kernel called with a packet kind of 0 in one
        place and 1 in another would be compiled twice.
    internal : bool
        The kernel is only called by other kernels: no wrapper for calls from
        Python is compiled (it would unbox every array of the state).
    """

    def wrap(fn: F) -> F:
        configure()
        options: dict[str, Any] = {"cache": True, "inline": "always" if inline else "never"}
        if internal:
            options.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)
        if signature is not None:
            _announce()
            try:
                compiled = numba.njit(signature, **options)(fn)
            except Exception as exc:  # a damaged cache file: recompile (see _forget)
                if isinstance(exc, numba.core.errors.NumbaError) or not _forget(fn, exc):
                    raise
                compiled = numba.njit(signature, **options)(fn)
            if _announced:
                global _compiled
                _compiled += 1
                _progress(f"compiled {_compiled} kernel{'s' if _compiled > 1 else ''}")
        else:
            compiled = numba.njit(**options)(fn)
        if warm is not None:
            _KERNELS.append((compiled, warm))
        return cast(F, compiled)

    return wrap


def jitable(fn: F) -> F:
    """Let compiled kernels call the plain Python function ``fn`` (``numba.extending.register_jitable``).

    ``fn`` stays a Python function for Python callers; a kernel that calls it
    compiles the same source into itself.
    """
    configure()
    return cast(F, numba.extending.register_jitable(fn))


def _forget(fn: Callable[..., Any], exc: Exception) -> bool:
    """Remove the cache files of this version of the sources after one failed to load; say so.

    A cache file cut short or overwritten (a full disk, a killed compile) makes
    numba fail to unpickle it, whichever kernel it belongs to (a kernel loads
    those of the kernels it calls); the kernels are then compiled again, as on
    a first run. Returns whether there were cache files to remove.
    """
    root = Path(configure())
    damaged = [p for p in root.rglob("*") if p.suffix in (".nbi", ".nbc")]
    for path in damaged:
        path.unlink(missing_ok=True)
    if damaged:
        print(
            f"eventswarm: note: the compiled kernels' cache could not be read ({fn.__qualname__}: "
            f"{type(exc).__name__}); compiling them again",
            file=sys.stderr,
        )
    return bool(damaged)


def _cached(dispatcher: Any) -> bool:
    """Whether ``dispatcher`` has a cache index on disk (False if it cannot tell)."""
    try:
        return bool(os.path.exists(dispatcher._cache._cache_file._index_path))
    except AttributeError:
        return True


#: How many of the registered kernels have been warmed up.
_warmed = 0
_announced = False


def _announce(force: bool = False) -> None:
    """Say once, on stderr, that kernels are being compiled (when they are)."""
    global _announced
    if _announced or getattr(numba.config, "DISABLE_JIT", False) or not (force or _FRESH):
        return
    if multiprocessing.parent_process() is not None:
        # A worker of a local sweep: the sweep's own process has said it (once, not once
        # per worker, whose lines would run into each other).
        return
    _announced = True
    global _started
    _started = time.perf_counter()
    print(f"eventswarm: compiling the simulation kernels {COMPILE_NOTE}", file=sys.stderr)


#: Kernels compiled so far by this process (after the note), and when the note was printed.
_compiled = 0
_started = 0.0
#: Whether a progress line is on the terminal without its newline yet.
_pending = False


def _progress(text: str, final: bool = False) -> None:
    """Overwrite the progress line of the compile on a terminal (not in a sweep's workers)."""
    global _pending
    if not sys.stderr.isatty() or multiprocessing.parent_process() is not None:
        return
    end = "\n" if final else ""
    elapsed = time.perf_counter() - _started
    print(f"\reventswarm: {text} ({elapsed:.0f} s)", end=end, file=sys.stderr, flush=True)
    if not final and not _pending:
        # Registered with the first open line, not on import.
        atexit.register(end_progress_line)
    _pending = not final


def end_progress_line() -> None:
    """End the compile's progress line, if one is open, before other output on stderr.

    Also called at exit: a command that compiled kernels on import and never
    warmed up (one that only reads results) ends the line before the shell prompt.
    """
    global _pending
    if _pending:
        print(file=sys.stderr, flush=True)
        _pending = False


#: How long the first compile takes, as the note on stderr says: 16 s on an idle 2-core
#: machine (docs/performance.md), 34 s and 55 s measured from an empty cache with other jobs
#: keeping both cores busy (load 4 and 5).
COMPILE_NOTE = "(once per install: 15 s to a minute, by how busy the machine is)"


def warm_up() -> float:
    """Compile (or load from the cache) every kernel; return the seconds it took.

    Called before a run's clock starts. Says so on stderr when kernels must be
    compiled, which happens once per install.
    """
    global _warmed
    # Kernels of modules imported after an earlier warm-up are warmed now.
    todo = _KERNELS[_warmed:]
    if not todo:
        return 0.0
    t = time.perf_counter()
    compiling = not all(_cached(k) for k, _ in todo)
    if compiling:
        _announce(force=True)
    # Compiling takes long enough to show how far it got, on a terminal: the kernels
    # compiled on import, then those of the warm-up.
    show = compiling and not getattr(numba.config, "DISABLE_JIT", False)
    total = _compiled + len(todo)
    for done, (k, args) in enumerate(todo, 1):
        try:
            k(*args())
        except Exception as exc:  # a damaged cache file: recompile (see _forget)
            if isinstance(exc, numba.core.errors.NumbaError) or not _forget(k.py_func, exc):
                raise
            k(*args())
        if show:
            _progress(f"compiled {_compiled + done}/{total} kernels", final=done == len(todo))
    _warmed += len(todo)
    return time.perf_counter() - t


def direct(dispatcher: F) -> F:
    """Return the compiled function of a kernel that has one signature, to call it from Python without numba's dispatch.

    A call through the dispatcher types its arguments to choose among the
    compiled versions (about half a microsecond with the run's state); the one
    version's entry point only converts them. For a kernel called once per
    robot cycle. Call it after :func:`warm_up`; the arguments must then have
    the types of that signature (the kernel's own or those of its warm-up
    call). Returns ``dispatcher`` itself when there is no single compiled
    version (for instance with ``NUMBA_DISABLE_JIT=1``).
    """
    overloads = getattr(dispatcher, "overloads", None)
    if not overloads or len(overloads) != 1:
        return dispatcher
    (result,) = overloads.values()
    return cast(F, result.entry_point)
