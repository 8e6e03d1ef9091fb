"""Where a run's time goes: eventswarm's work split by part, beside its bare-SimPy floor.

Usage::

    python analysis/time_shares.py [--cases point scaled-10000] [--markdown docs/performance.md]

For each benchmark case (``analysis/benchmark.py``; seed 0) it runs, in one process after an
untimed warm-up: eventswarm, its floor (``analysis/floor.py``: the same SimPy processes and
timeouts, no work) and eventswarm again under cProfile. The profile's time is split into
parts by the call graph: each function's own time goes to the part of the nearest caller
that anchors a part (the compiled robot event; the robots' processes in Python; SimPy's
event loop, heap and timeouts; the motion step; the recorder; the release; the upkeep of the
state the kernels take, ``StateView.ready``; building the result), in proportion to what it
spent under each caller. cProfile adds a cost to every Python call, so the parts written in
Python weigh more in the profile than in a plain run: the floor, timed without the
profiler, gives SimPy's own cost in a plain run.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

from benchmark import case_scenario  # noqa: E402
from docblock import replace_block  # noqa: E402
from floor import release_times, simulate_floor  # noqa: E402

from eventswarm.run import simulate  # noqa: E402

#: (part, path fragment of the file, function name or None for any): the first match wins.
ANCHORS = (
    ("compiled robot event", "~", "eventswarm.swarm.cycle.self_guided_cycle"),
    ("motion step", "space/motion.py", None),
    ("motion step", "space/motion_step.py", None),
    ("recorder (samples, entropy, snapshots)", "swarm/recorder.py", None),
    ("release from the nest", "swarm/env.py", "_release"),
    ("building the result", "eventswarm/run.py", "_result"),
    ("state upkeep (StateView.ready)", "core/view.py", "ready"),
    ("robots' processes in Python", "swarm/robot.py", None),
    ("robots' processes in Python", "swarm/env.py", "compiled_cycle"),
    ("robots' processes in Python", "swarm/env.py", "_after"),
    ("SimPy (event loop, heap, timeouts)", "simpy/", None),
)
PARTS = list(dict.fromkeys(p for p, _, _ in ANCHORS)) + ["other"]


def _anchor(func: tuple[str, int, str]) -> str | None:
    path, _, name = func
    for part, where, fn in ANCHORS:
        if where == "~":
            if path == "~" and fn in name:
                return part
        elif where in path.replace("\\", "/") and (fn is None or name == fn):
            return part
    return None


def split(stats: pstats.Stats) -> dict[str, float]:
    """Seconds of the profile per part (each function's own time, by its anchoring callers)."""
    table = stats.stats  # type: ignore[attr-defined]
    memo: dict[tuple[str, int, str], dict[str, float]] = {}

    def shares(func: tuple[str, int, str], depth: int) -> dict[str, float]:
        if func in memo:
            return memo[func]
        part = _anchor(func)
        if part is not None:
            out = {part: 1.0}
        else:
            callers = table[func][4] if func in table else {}
            # Through which callers this function spent its own time.
            weights = {c: v[2] for c, v in callers.items() if v[2] > 0.0}
            total = sum(weights.values())
            if depth > 40 or total <= 0.0:
                out = {"other": 1.0}
            else:
                acc: dict[str, float] = defaultdict(float)
                for c, w in weights.items():
                    for p, s in shares(c, depth + 1).items():
                        acc[p] += s * w / total
                out = dict(acc)
        memo[func] = out
        return out

    seconds: dict[str, float] = defaultdict(float)
    for func, (_, _, tt, _, _) in table.items():
        for p, s in shares(func, 0).items():
            seconds[p] += s * tt
    return dict(seconds)


def measure(case: str) -> dict[str, object]:
    sc = case_scenario(case)
    t = time.perf_counter()
    res = simulate(sc, 0)
    wall = time.perf_counter() - t
    released = release_times(res.trips, sc.swarm.n)
    t = time.perf_counter()
    fl = simulate_floor(sc, 0, released)
    floor_wall = time.perf_counter() - t
    prof = cProfile.Profile()
    t = time.perf_counter()
    prof.enable()
    simulate(sc, 0)
    prof.disable()
    profiled = time.perf_counter() - t
    parts = split(pstats.Stats(prof))
    return {
        "case": case,
        "n": sc.swarm.n,
        "duration": sc.run.duration,
        "wall": wall,
        "floor": floor_wall,
        "events": fl.cycles + fl.motion_steps,
        "profiled": profiled,
        "parts": parts,
    }


def markdown(rows: list[dict]) -> str:
    head = " | ".join(f"{r['case']} (N = {r['n']:,}, {r['duration']:g} s)" for r in rows)
    lines = [f"| part | {head} |", "| --- |" + " --- |" * len(rows)]
    for part in PARTS:
        cells = []
        for r in rows:
            total = sum(r["parts"].values())
            cells.append(f"{100.0 * r['parts'].get(part, 0.0) / total:.0f} %")
        lines.append(f"| {part} | {' | '.join(cells)} |")
    lines.append("")
    for r in rows:
        lines.append(
            f"- {r['case']}: {r['wall']:.2f} s without the profiler, {r['profiled']:.2f} s with it;"
            f" its floor (the same {r['events']:,} SimPy wake-ups, no work) {r['floor']:.2f} s,"
            f" {100.0 * r['floor'] / r['wall']:.0f} % of the plain run"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["point", "scaled-10000"])
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args()
    warm = case_scenario("point")
    simulate(warm, 0)  # kernels loaded, caches warm
    rows = [measure(c) for c in args.cases]
    text = markdown(rows)
    print(text)
    if args.markdown:
        replace_block(args.markdown, "time-shares", text)


if __name__ == "__main__":
    main()
