"""Wall time of paper-size runs, for the figures quoted in docs/performance.md.

Usage::

    python analysis/benchmark.py [--repeats 3] [--n 157] [--duration 400]

Prints, for one ``paper-obstacle`` run with N robots over T simulated seconds,
the wall time of each repeat (best and median), for the ideal channel and for
a channel with airtime, collisions and half-duplex on, and their ratio.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

from eventswarm.run import simulate
from eventswarm.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent

CHANNELS = {
    "ideal channel": [],
    "collisions + half-duplex, airtime 5 ms": [
        "radio.airtime=0.005", "radio.collisions=true", "radio.half_duplex=true",
    ],
}


def time_runs(overrides: list[str], repeats: int, seed: int = 0) -> list[float]:
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", overrides)
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(sc, seed)
        walls.append(time.perf_counter() - t0)
    return walls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--n", type=int, default=157)
    ap.add_argument("--duration", type=float, default=400.0)
    ap.add_argument("--dt", type=float, default=None, help="override motion.dt")
    args = ap.parse_args()
    base = [f"swarm.n={args.n}", f"run.duration={args.duration}"]
    if args.dt is not None:
        base.append(f"motion.dt={args.dt}")
    print(f"paper-obstacle, N={args.n}, T={args.duration:g} s, {args.repeats} repeats, "
          f"Python {platform.python_version()} on {platform.machine()}")
    best = {}
    for name, extra in CHANNELS.items():
        walls = time_runs(base + extra, args.repeats)
        best[name] = min(walls)
        print(f"  {name:40s} best {min(walls):6.2f} s   median {statistics.median(walls):6.2f} s   "
              f"({', '.join(f'{w:.2f}' for w in walls)})")
    ideal, coll = best.values()
    print(f"  collisions / ideal (best): {coll / ideal:.2f}x")


if __name__ == "__main__":
    main()
