"""Where the first run's compile time and a later run's start time go, kernel by kernel.

Usage::

    python analysis/compile_profile.py [--top 12] [--runs 1] [--docs | --out-dir DIR]
    python analysis/compile_profile.py --before DIR [--runs 2]

writes ``docs/data/compile-profile.json`` and the block ``compile-profile`` of
``docs/performance.md`` (with ``--docs``; otherwise the same files under
``--out-dir``).

Each measurement is a fresh process that imports the simulator and warms its
kernels up (``from eventswarm import simulate; jit.warm_up()``), as a run does
before its clock starts: first with an empty kernel cache (``NUMBA_CACHE_DIR``
a new temporary directory: the first run after an install), then again with
the cache it filled (every later run). In the process every
``Dispatcher.compile`` call (one per kernel and signature, whether it compiles
or loads from the cache) is timed; a kernel's compile includes the compiles
of the kernels it calls, so each is given its own (exclusive) time, the
inclusive one minus those of the compiles it started. The table lists the
kernels by exclusive time, with how many signatures each one compiled.

Also printed: the wall time of the whole process (interpreter start
included), of the import, and of ``jit.warm_up()``. With ``--before DIR`` (a
copy of older sources, as ``git archive COMMIT | tar -x -C DIR`` makes), the
first and later run of those and of these take turns instead, with their wall
and CPU times (of the process, and of it and its helper): on a busy machine
the CPU times say more.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict

from docblock import add_output_options, doc, output_root, replace_block

CHILD = r"""
import json, sys, time
t_start = time.perf_counter()
from numba.core import dispatcher, event

llvm = event.TimingListener()
event.register("numba:llvm_lock", llvm)

records = []
stack = []
names = []
original = dispatcher.Dispatcher.compile


def timed(self, sig):
    key = (self.py_func.__module__ + "." + self.py_func.__qualname__, str(sig)[:160])
    before = self._cache_hits.get(sig, 0)
    known = len(self.overloads)
    stack.append(0.0)
    names.append(key[0])
    t = time.perf_counter()
    try:
        return original(self, sig)
    finally:
        inclusive = time.perf_counter() - t
        children = stack.pop()
        names.pop()
        # A call that found the signature among the kernel's own versions did nothing.
        if len(self.overloads) > known:
            if stack:
                stack[-1] += inclusive
            hit = self._cache_hits.get(sig, 0) > before
            parent = names[-1] if names else ""
            records.append([key[0], key[1], inclusive, inclusive - children, hit, parent])


dispatcher.Dispatcher.compile = timed
t = time.perf_counter()
from eventswarm import simulate  # noqa: F401
from eventswarm.core import jit
import eventswarm.api  # noqa: F401
t_import = time.perf_counter() - t
t = time.perf_counter()
jit.warm_up()
t_warm = time.perf_counter() - t
print(json.dumps({"import": t_import, "warm_up": t_warm, "cpu": time.process_time(),
                  "llvm": llvm.duration if llvm.done else 0.0, "total": time.perf_counter() - t_start,
                  "compiles": records, "heavy": sorted(m for m in sys.modules if m.split(".")[0]
                  in ("matplotlib", "pyarrow", "pandas", "networkx", "shapely", "scipy", "tqdm"))}))
"""


def measure(cache: str, tree: str | None = None) -> dict:
    """One fresh process importing eventswarm (from ``tree`` if given) and warming its kernels up with ``cache``.

    Adds its wall time (``wall``) and the CPU time of it and the processes it
    waited for (``cpu_all``: a compile helper's included).
    """
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    if tree:
        env["PYTHONPATH"] = tree
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", CHILD],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=tempfile.gettempdir(),  # not the repository, whose package would shadow ``tree``
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = time.perf_counter() - t
    out["cpu_all"] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    out["compile_note"] = "compiling" in proc.stderr
    return out


def compare(tree: str, rounds: int) -> None:
    """First and later run of the sources in ``tree`` and of these, in turns; one line each."""
    for _ in range(rounds):
        for label, where in (("before", tree), ("after", None)):
            load = os.getloadavg()[0]
            with tempfile.TemporaryDirectory() as cache:
                runs = [measure(cache, where) for _ in range(2)]
            row = {"version": label, "load": round(load, 1)}
            for name, r in zip(("first", "later"), runs, strict=True):
                row[name] = {k: round(r[k], 2) for k in ("wall", "cpu", "cpu_all")}
            print(json.dumps(row), flush=True)


def per_kernel(compiles: list[list]) -> list[dict]:
    """Sum the timed compiles by kernel: exclusive seconds, signatures, compiled or loaded."""
    acc: dict[str, dict] = defaultdict(lambda: {"s": 0.0, "signatures": 0, "compiled": 0})
    for name, _sig, _incl, excl, hit, _parent in compiles:
        row = acc[name]
        row["s"] += excl
        row["signatures"] += 1
        row["compiled"] += 0 if hit else 1
    return sorted(({"kernel": k, **v} for k, v in acc.items()), key=lambda r: -r["s"])


def report(label: str, out: dict, top: int) -> None:
    rows = per_kernel(out["compiles"])
    print(summary(label, out))
    print("  kernel | seconds | signatures | compiled")
    for r in rows[:top]:
        name = r["kernel"].removeprefix("eventswarm.")
        print(f"  {name} | {r['s']:.2f} | {r['signatures']} | {r['compiled']}")
    if out["heavy"]:
        roots = sorted({m.split(".")[0] for m in out["heavy"]})
        print(f"  heavy libraries imported: {', '.join(roots)}")


def summary(label: str, out: dict) -> str:
    """One line: where the process's time went."""
    rows = per_kernel(out["compiles"])
    total = sum(r["s"] for r in rows)
    return (
        f"{label}: process {out['total']:.2f} s, import {out['import']:.2f} s, "
        f"warm-up {out['warm_up']:.2f} s, in Dispatcher.compile {total:.2f} s "
        f"(holding LLVM's lock {out['llvm']:.2f} s), {len(rows)} functions, "
        f"{sum(r['compiled'] for r in rows)} compiled; note on stderr: {out['compile_note']}"
    )


def markdown(cold: dict, warm: dict, top: int, load: tuple[float, float]) -> str:
    """The block of docs/performance.md: the two processes and the costliest kernels of the cold one."""
    lines = [
        f"- {summary('first run (empty cache)', cold)}",
        f"- {summary('later run (cache filled)', warm)}",
        f"- load average before and after: {load[0]:.1f}, {load[1]:.1f}; "
        f"{os.cpu_count()} cores; Python {platform.python_version()}",
        "",
        "| kernel (first run, this process) | own compile [s] | versions compiled |",
        "| --- | --- | --- |",
    ]
    for r in per_kernel(cold["compiles"])[:top]:
        lines.append(
            f"| `{r['kernel'].removeprefix('eventswarm.')}` | {r['s']:.2f} | {r['compiled']} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=12, help="kernels listed (by time)")
    ap.add_argument(
        "--runs", type=int, default=1, help="cold/warm pairs measured (the last is written)"
    )
    ap.add_argument(
        "--before",
        metavar="DIR",
        help="a copy of other sources of the package (DIR/eventswarm): measure the first and "
        "later run of both in turns, --runs times, and write nothing",
    )
    add_output_options(ap, "compile-profile")
    args = ap.parse_args(argv)
    if args.before:
        compare(args.before, args.runs)
        return 0
    root = output_root(args)
    results = []
    for _ in range(args.runs):
        before = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as cache:
            cold = measure(cache)
            warm = measure(cache)
        load = (before, os.getloadavg()[0])
        report("cold (empty cache)", cold, args.top)
        report("warm (cache filled)", warm, args.top)
        results.append({"cold": cold, "warm": warm, "load": load})
    (root / "docs" / "data" / "compile-profile.json").write_text(json.dumps(results, indent=1))
    replace_block(
        doc(root, "docs/performance.md"), "compile-profile", markdown(cold, warm, args.top, load)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
