"""Profile of what a large run pays for besides its robot events and motion step.

Usage::

    python analysis/outside_costs.py [--n 10000] [--duration 100] [--markdown docs/performance.md]

Runs the benchmark's ``scaled-N`` world (seed 0) under cProfile, after an untimed warm-up
run, and prints the cumulative time of the recorder's samples (the foragers' social
entropy and the entropy normaliser), its snapshots, the release of the robots from the
nest and the writing of the result, next to the whole run, the robot events and the
motion step. cProfile adds a cost to every Python call, so the figures are larger than
in an unprofiled run: compare them with each other. Then it runs the world twice more
without the profiler, watching the cyclic garbage collector: with ``simulate``'s threshold
for its youngest generation, and with CPython's default.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import pstats
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

from benchmark import scaled_world  # noqa: E402
from docblock import replace_block  # noqa: E402

import eventswarm as es  # noqa: E402

#: (label, module file, function name) of the rows, in table order.
ROWS = (
    ("whole run (`simulate`)", "run.py", "simulate"),
    ("robot events (`run_clock`)", "swarm/robot.py", "run_clock"),
    ("motion steps (`Motion.step`)", "space/motion.py", "step"),
    ("time-series samples (`Recorder.sample`)", "swarm/recorder.py", "sample"),
    ("of which the foragers' entropy (`social_entropy`)", "metrics/entropy.py", "social_entropy"),
    ("of which the normaliser (`entropy_normaliser`)", "metrics/entropy.py", "entropy_normaliser"),
    ("snapshots (`Recorder.snapshot`)", "swarm/recorder.py", "snapshot"),
    ("release from the nest (`SwarmEnv._release`)", "swarm/env.py", "_release"),
    ("building the result (`run._result`)", "run.py", "_result"),
)


def _collector_time(sc: es.Scenario, young: int | None) -> tuple[int, float, float, int]:
    """Collections, their seconds, the wall time of one unprofiled run, and ``simulate``'s threshold.

    With ``young`` set, the run keeps that threshold instead of ``simulate``'s own: the
    threshold ``simulate`` sets as it starts is read, and replaced, the moment its
    ``gc.set_threshold`` returns (a profile hook on that one call, removed at once), so
    nothing of the package is patched.
    """
    state = {"n": 0, "s": 0.0, "t0": 0.0, "young": 0}

    def watch(phase: str, info: dict) -> None:
        if phase == "start":
            state["t0"] = time.perf_counter()
        else:
            state["n"] += 1
            state["s"] += time.perf_counter() - state["t0"]

    def on_set(frame: object, event: str, arg: object) -> None:
        if event == "c_return" and arg is gc.set_threshold:
            sys.setprofile(None)
            state["young"] = gc.get_threshold()[0]
            if young is not None:
                gc.set_threshold(young, *gc.get_threshold()[1:])

    gc.callbacks.append(watch)
    sys.setprofile(on_set)
    try:
        t = time.perf_counter()
        es.simulate(sc, 0)
        wall = time.perf_counter() - t
    finally:
        sys.setprofile(None)
        gc.callbacks.remove(watch)
    if not state["young"]:
        raise SystemExit("simulate no longer sets a collector threshold: update _collector_time")
    return int(state["n"]), state["s"], wall, int(state["young"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--markdown", type=Path)
    args = ap.parse_args()
    sc = scaled_world(args.n, args.duration)
    es.simulate(replace(sc, run=replace(sc.run, duration=1.0)), 0)
    prof = cProfile.Profile()
    t = time.perf_counter()
    prof.enable()
    es.simulate(sc, 0)
    prof.disable()
    wall = time.perf_counter() - t
    collector = [_collector_time(sc, None), _collector_time(sc, 700)]
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    lines = [
        f"`scaled-{args.n}`, {args.duration:g} s, seed 0, under cProfile "
        f"(wall {wall:.1f} s with the profiler).",
        "",
        "| what | calls | cumulative [s] |",
        "| --- | --- | --- |",
    ]
    for label, module, name in ROWS:
        if not any(fn == name and path.endswith(f"eventswarm/{module}") for path, _, fn in stats):
            # A row that matches nothing would print a silent zero: the code has moved.
            raise SystemExit(f"no function {name} in eventswarm/{module}: update ROWS")
        calls, cum = 0, 0.0
        for (path, _, fn), (_, ncalls, _, ct, _) in stats.items():
            if fn == name and path.endswith(f"eventswarm/{module}"):
                calls, cum = calls + ncalls, cum + ct
        lines.append(f"| {label} | {calls:,} | {cum:.2f} |")
    lines += [
        "",
        "Cyclic garbage collection in the same run without the profiler "
        "(`gc.callbacks`): collections and seconds.",
        "",
        "| youngest-generation threshold | collections | seconds | wall of the run [s] |",
        "| --- | --- | --- | --- |",
    ]
    for label, (count, seconds, run_wall, _) in zip(
        (f"{collector[0][3]:,} (`simulate`'s)", "700 (CPython's default)"),
        collector,
        strict=True,
    ):
        lines.append(f"| {label} | {count} | {seconds:.2f} | {run_wall:.1f} |")
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        replace_block(args.markdown, "outside-costs", text)


if __name__ == "__main__":
    main()
