"""How eventswarm's kernels are compiled: numba, cached once per install.

Every compiled kernel of the package is declared with :func:`kernel`, which is
``numba.njit(cache=True)``: the first run after an install compiles the kernels
and stores the machine code; every later run loads it. Where the cache goes:

* next to the package (``eventswarm/__pycache__``) when that directory is
  writable, as for an editable install;
* otherwise (a read-only site-packages) in a user cache directory,
  ``$XDG_CACHE_HOME/eventswarm/numba`` (``~/.cache/eventswarm/numba`` by
  default). ``NUMBA_CACHE_DIR`` set by the user wins over both.

The cache directory must be chosen before numba reads its configuration, so
this module decides it when it is imported, before it imports numba.

:func:`warm_up` runs every registered kernel once on tiny inputs, so that
compilation (or loading from the cache) happens before a run's clock starts;
when something has to be compiled it says so in one line on stderr.

With ``NUMBA_DISABLE_JIT=1`` numba leaves the functions as plain Python: the
same code then runs, slowly, under a Python debugger.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

__all__ = ["cache_dir", "jitable", "kernel", "warm_up"]

_PACKAGE = Path(__file__).resolve().parent


def _writable(path: Path) -> bool:
    return os.access(path, os.W_OK)


def cache_dir(
    package: Path = _PACKAGE,
    env: dict[str, str] | None = None,
    writable: Callable[[Path], bool] = _writable,
) -> str | None:
    """Return the directory compiled kernels are cached in, or None for numba's own choice.

    Parameters
    ----------
    package : Path
        The package directory (where numba caches by default, in ``__pycache__``).
    env : dict, optional
        The environment to read (``os.environ`` by default).
    writable : callable, optional
        Tells whether a directory is writable (``os.access`` by default).

    Returns
    -------
    str or None
        ``NUMBA_CACHE_DIR`` if set; None when the package's ``__pycache__`` is
        writable (numba caches there); otherwise the user cache directory.
    """
    env = dict(os.environ) if env is None else env
    if env.get("NUMBA_CACHE_DIR"):
        return env["NUMBA_CACHE_DIR"]
    pycache = package / "__pycache__"
    target = pycache if pycache.exists() else package
    if writable(target):
        return None
    base = env.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "eventswarm" / "numba")


_DIR = cache_dir()
if _DIR is not None:
    os.environ.setdefault("NUMBA_CACHE_DIR", _DIR)

import numba  # noqa: E402  (after the cache directory is decided)

F = TypeVar("F", bound=Callable[..., Any])

#: Every kernel, with the arguments of its warm-up call (a function returning them).
_KERNELS: list[tuple[Any, Callable[[], tuple[Any, ...]]]] = []


def kernel(warm: Callable[[], tuple[Any, ...]] | None = None) -> Callable[[F], F]:
    """Declare a compiled kernel: ``numba.njit(cache=True)``, registered for :func:`warm_up`.

    Parameters
    ----------
    warm : callable, optional
        Returns the arguments of one cheap call of the kernel that exercises
        its types; kernels only called by other kernels need none.
    """

    def wrap(fn: F) -> F:
        compiled = numba.njit(cache=True)(fn)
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


def _cached(dispatcher: Any) -> bool:
    """Whether ``dispatcher`` has a cache index on disk (False if it cannot tell)."""
    try:
        return bool(os.path.exists(dispatcher._cache._cache_file._index_path))
    except AttributeError:
        return True


_warm = False


def warm_up() -> float:
    """Compile (or load from the cache) every kernel; return the seconds it took.

    Called before a run's clock starts. Says so on stderr when kernels must be
    compiled, which happens once per install.
    """
    global _warm
    if _warm:
        return 0.0
    t = time.perf_counter()
    if not all(_cached(k) for k, _ in _KERNELS) and not getattr(numba.config, "DISABLE_JIT", False):
        print(
            "eventswarm: compiling the simulation kernels (once per install, a few seconds)",
            file=sys.stderr,
        )
    for k, args in _KERNELS:
        k(*args())
    _warm = True
    return time.perf_counter() - t
