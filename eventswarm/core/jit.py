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

:func:`warm_up` runs every registered kernel once on tiny inputs (or
compiles it for its signature), so that compilation (or loading from the
cache) happens before a run's clock starts; importing a module compiles
nothing. When something has to be compiled it says so in one line on stderr,
with how long that takes (:data:`COMPILE_NOTE`), and on a terminal counts the
kernels as they compile (not in a sweep's worker processes, whose lines would
cross the sweep's progress bar). On a machine with two cores or more the
kernels outside the robot event then compile at the same time in a second
process, which writes them to the cache for the first to load.

With ``NUMBA_DISABLE_JIT=1`` numba leaves the functions as plain Python: the
same code then runs, slowly, under a Python debugger.
"""

from __future__ import annotations

import atexit
import hashlib
import multiprocessing
import os
import subprocess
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
    "must_compile",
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

#: Every kernel :func:`warm_up` compiles or loads, with the arguments of its warm-up call
#: (a function returning them), or None for a kernel with a signature (compiled for it).
_KERNELS: list[tuple[Any, Callable[[], tuple[Any, ...]] | None]] = []
#: The signature of each kernel declared with one, until it is compiled for it.
_SIGNATURES: dict[Any, Any] = {}


def kernel(
    warm: Callable[[], tuple[Any, ...]] | None = None,
    inline: bool = False,
    signature: Any = None,
    internal: bool = False,
) -> Callable[[F], F]:
    """Declare a compiled kernel: ``numba.njit(cache=True)``, registered for :func:`warm_up`.

    Each kernel compiles one version per types of its arguments: a kernel
    calling another with a constant (a packet kind of 0 in one place and 1 in
    another) passes its type, not its value, so that numba does not compile
    the callee once per constant.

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
        The one signature of the kernel, and the only one it is compiled for:
        when :func:`warm_up` runs, or before, when a kernel that calls it
        compiles or Python calls it (not when it is declared, so that
        importing a module compiles nothing).
    internal : bool
        The kernel is only called by other kernels: no wrapper for calls from
        Python is compiled (it would unbox every array of the state).
    """

    def wrap(fn: F) -> F:
        configure()
        options: dict[str, Any] = {"cache": True, "inline": "always" if inline else "never"}
        if internal:
            options.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)
        compiled = numba.njit(**options)(fn)
        if isinstance(compiled, numba.core.dispatcher.Dispatcher):
            _one_version(compiled, signature)
            if signature is not None:
                _KERNELS.append((compiled, None))
        if warm is not None:
            _KERNELS.append((compiled, warm))
        return cast(F, compiled)

    return wrap


def _one_version(dispatcher: Any, signature: Any) -> None:
    """Let ``dispatcher`` compile one version per argument types, or only ``signature``.

    Calls from other kernels reach the dispatcher's ``get_call_template``
    with the types of their arguments, constants as literal types (numba
    would compile one version per value); calls from Python that no
    compiled version takes reach its ``_compile_for_args``. Both are
    replaced on the dispatcher itself.
    """
    typed = dispatcher.get_call_template
    from_python = dispatcher._compile_for_args
    unliteral = numba.core.types.unliteral

    def get_call_template(args: tuple[Any, ...], kws: dict[str, Any]) -> Any:
        _compile_signature(dispatcher)
        return typed(tuple(unliteral(a) for a in args), {k: unliteral(v) for k, v in kws.items()})

    def compile_for_args(*args: Any, **kws: Any) -> Any:
        # numba calls what this returns with the arguments: a callable, not a result.
        if dispatcher in _SIGNATURES:
            _compile_signature(dispatcher)
            return dispatcher  # its one version, or numba's error for other types
        return from_python(*args, **kws)

    if signature is not None:
        _SIGNATURES[dispatcher] = signature
    dispatcher.get_call_template = get_call_template
    dispatcher._compile_for_args = compile_for_args


def _compile_signature(dispatcher: Any) -> None:
    """Compile (or load) a kernel declared with a signature for it, once; then no other."""
    signature = _SIGNATURES.pop(dispatcher, None)
    if signature is None:
        return
    _announce()
    try:
        dispatcher.compile(signature)
    except Exception as exc:  # a damaged cache file: recompile (see _forget)
        if isinstance(exc, numba.core.errors.NumbaError) or not _forget(dispatcher.py_func, exc):
            raise
        dispatcher.compile(signature)
    dispatcher.disable_compile()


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
    if multiprocessing.parent_process() is not None or os.environ.get(_HELPER_ENV):
        # A worker of a local sweep, or the helper of a first compile: the process
        # that started it has said it (once, not once per worker, whose lines
        # would run into each other).
        return
    _announced = True
    global _started
    _started = time.perf_counter()
    print(f"eventswarm: compiling the simulation kernels {COMPILE_NOTE}", file=sys.stderr)


#: When the note was printed.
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

    Also called at exit, should a warm-up have been interrupted with its line open.
    """
    global _pending
    if _pending:
        print(file=sys.stderr, flush=True)
        _pending = False


#: How long the first compile takes, as the note on stderr says: the process that runs
#: spent 22.7 s of CPU on it (its helper 16.6 s at the same time), which is its wall time on
#: an idle 2-core machine; 126 s and 174 s of wall time with other jobs keeping both cores
#: busy (load 8 and 10), where the code before took 40.8 s of CPU and 182 s (load 8.5)
#: (docs/performance.md, "Compile and start").
COMPILE_NOTE = "(once per install: 20 s to 3 minutes, by how busy the machine is)"


def must_compile() -> bool:
    """Whether :func:`warm_up` would compile kernels (some are not in the cache)."""
    return not all(_cached(k) for k, _ in _KERNELS[_warmed:])


def warm_up() -> float:
    """Compile (or load from the cache) every kernel; return the seconds it took.

    Called before a run's clock starts. Says so on stderr when kernels must be
    compiled, which happens once per install; with two cores or more, the
    kernels outside the robot event are then compiled in a second process
    at the same time (see :func:`_compile_elsewhere`).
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
    helper, theirs = _compile_elsewhere(todo) if compiling else (None, set())
    # The kernels of this process first, those with a signature before those whose warm-up
    # call needs the state (the helper compiles its constructor meanwhile), then, once the
    # helper is done, those of the helper, which load from the cache it wrote.
    mine = [e for e in todo if _name(e[0]) not in theirs]
    order = [e for e in mine if e[1] is None] + [e for e in mine if e[1] is not None]
    order += [e for e in todo if _name(e[0]) in theirs]
    # Compiling takes long enough to show how far it got, on a terminal.
    show = compiling and not getattr(numba.config, "DISABLE_JIT", False)
    try:
        for done, (k, args) in enumerate(order, 1):
            if helper is not None and _name(k) in theirs:
                helper.wait()
                helper = None
            _warm_one(k, args)
            if show:
                _progress(f"compiled {done}/{len(order)} kernels", final=done == len(order))
    finally:
        if helper is not None and helper.poll() is None:
            helper.kill()  # interrupted: the kernels it did not finish compile on a later run
    _warmed += len(todo)
    return time.perf_counter() - t


def _warm_one(k: Any, args: Callable[[], tuple[Any, ...]] | None) -> None:
    """Compile or load kernel ``k``: for its signature, or by its warm-up call."""
    if args is None:
        _compile_signature(k)
        return
    try:
        k(*args())
    except Exception as exc:  # a damaged cache file: recompile (see _forget)
        if isinstance(exc, numba.core.errors.NumbaError) or not _forget(k.py_func, exc):
            raise
        k(*args())


def _name(k: Any) -> str:
    """Where kernel ``k`` is declared: ``module:qualified name``."""
    fn = getattr(k, "py_func", k)
    return f"{fn.__module__}:{fn.__qualname__}"


#: The modules whose kernels the process that runs compiles itself, on a cold cache:
#: the robot event's (the longest chain, as each kernel calls those before it). The
#: package's other kernels (motion, range grid, entropy, state) compile in a helper.
_HERE = ("eventswarm.radio.", "eventswarm.swarm.")
#: Set in the environment of the helper process.
_HELPER_ENV = "EVENTSWARM_COMPILE_HELPER"
_HELPER_CODE = (
    "import importlib, sys\n"
    "for name in sys.argv[1:]:\n"
    "    importlib.import_module(name.split(':')[0])\n"
    "from eventswarm.core import jit\n"
    "jit._warm_named(set(sys.argv[1:]))\n"
)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _compile_elsewhere(todo: list[Any]) -> tuple[subprocess.Popen[bytes] | None, set[str]]:
    """Start a process compiling the package's kernels of ``todo`` outside the robot event; return it and their names.

    Each kernel's compile writes its cache files, which this process then
    loads. Only with two cores or more, in the process that runs (not in a
    sweep's worker process or in the helper itself). Should the helper fail,
    this process compiles what it left.
    """
    if _cores() < 2 or multiprocessing.parent_process() is not None or os.environ.get(_HELPER_ENV):
        return None, set()
    names = [
        _name(k)
        for k, _ in todo
        if _name(k).startswith("eventswarm.") and not _name(k).startswith(_HERE) and not _cached(k)
    ]
    if not names:
        return None, set()
    # The helper imports this very package (-P: not one in its working directory).
    path = os.pathsep.join(p for p in (str(_PACKAGE.parent), os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "NUMBA_CACHE_DIR": configure(), _HELPER_ENV: "1", "PYTHONPATH": path}
    proc = subprocess.Popen(
        [sys.executable, "-P", "-c", _HELPER_CODE, *names],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return proc, set(names)


def _warm_named(names: set[str]) -> None:
    """Compile (or load) the registered kernels named ``names`` (the helper's work)."""
    for k, args in _KERNELS:
        if _name(k) in names:
            _warm_one(k, args)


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
