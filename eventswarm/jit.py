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
:mod:`eventswarm.algorithm`), so a change to any module starts a new cache.

The cache directory must be chosen before any kernel is declared: this module
decides it when it is imported, and sets it in numba's configuration, even
if numba was imported first.

:func:`warm_up` runs every registered kernel once on tiny inputs, so that
compilation (or loading from the cache) happens before a run's clock starts;
when something has to be compiled it says so in one line on stderr.

With ``NUMBA_DISABLE_JIT=1`` numba leaves the functions as plain Python: the
same code then runs, slowly, under a Python debugger.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

__all__ = ["cache_dir", "direct", "hypot", "jitable", "kernel", "source_digest", "warm_up"]

_PACKAGE = Path(__file__).resolve().parent


def _writable(path: Path) -> bool:
    return os.access(path, os.W_OK)


def source_digest(package: Path = _PACKAGE) -> str:
    """Return a digest of the package's modules (the version of its sources the cache is for)."""
    h = hashlib.sha256()
    for path in sorted(package.glob("*.py")):
        h.update(path.name.encode())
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


os.environ.setdefault("NUMBA_CACHE_DIR", cache_dir())

import numba  # noqa: E402  (after the cache directory is decided)

# numba reads its configuration once, when it is first imported: if that
# happened before this module (another module or package imported numba
# first), it would cache where the sources' version is not known. Kernels
# look the directory up when they are declared, after this.
numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]  # type: ignore[attr-defined]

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
        Python is compiled (it would unbox every array of the store).
    """

    def wrap(fn: F) -> F:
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
    return cast(F, numba.extending.register_jitable(fn))


@jitable
def hypot(x: float, y: float) -> float:
    """Return √(x² + y²), rounded the same in Python and in compiled code.

    ``math.hypot`` is CPython's own algorithm in Python and the C library's in
    numba; the two differ in the last bit now and then, and one bit of a
    heading is enough for two runs to part. ``sqrt`` is correctly rounded in
    both. The kernels work on lengths far from overflow and underflow.
    """
    return math.sqrt(x * x + y * y)


def _forget(fn: Callable[..., Any], exc: Exception) -> bool:
    """Remove the cache files of this version of the sources after one failed to load; say so.

    A cache file cut short or overwritten (a full disk, a killed compile) makes
    numba fail to unpickle it, whichever kernel it belongs to (a kernel loads
    those of the kernels it calls); the kernels are then compiled again, as on
    a first run. Returns whether there were cache files to remove.
    """
    root = Path(os.environ["NUMBA_CACHE_DIR"])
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
#: Whether this version of the sources had no cache yet when the package was imported.
_FRESH = not os.path.isdir(os.environ["NUMBA_CACHE_DIR"])


def _announce(force: bool = False) -> None:
    """Say once, on stderr, that kernels are being compiled (when they are)."""
    global _announced
    if _announced or getattr(numba.config, "DISABLE_JIT", False) or not (force or _FRESH):
        return
    _announced = True
    print(
        "eventswarm: compiling the simulation kernels (once per install, a few seconds)",
        file=sys.stderr,
    )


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
    if not all(_cached(k) for k, _ in todo):
        _announce(force=True)
    for k, args in todo:
        try:
            k(*args())
        except Exception as exc:  # a damaged cache file: recompile (see _forget)
            if isinstance(exc, numba.core.errors.NumbaError) or not _forget(k.py_func, exc):
                raise
            k(*args())
    _warmed += len(todo)
    return time.perf_counter() - t


def direct(dispatcher: F) -> F:
    """Return the compiled function of a kernel that has one signature, to call it from Python without numba's dispatch.

    A call through the dispatcher types its arguments to choose among the
    compiled versions (about half a microsecond with a store); the one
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
