"""Which velocity should a forager report? The table of docs/model.md §4.5.

Usage::

    python analysis/velocity_signal.py [--seeds 3]

Runs ``paper-obstacle`` (N = 100, T = 400 s) with ``algorithm.velocity_signal``
"displacement" (the default) and "heading", and the random-walk baseline, and
prints the forager navigation delay, the round trips and the share of foragers
within 0.1 m of a wall or the obstacle at T.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from eventswarm.arena import Arena
from eventswarm.run import simulate
from eventswarm.scenario import load_scenario
from eventswarm.states import F1, F2

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = {
    "displacement": ['algorithm.velocity_signal="displacement"'],
    "heading": ['algorithm.velocity_signal="heading"'],
    "random-walk": ['policy="random-walk"'],
}


def one(args: tuple[str, int]) -> tuple[str, int, float | None, float, float]:
    name, seed = args
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", ["swarm.n=100", *VARIANTS[name]])
    result = simulate(sc, seed)
    snaps = result.snapshots
    state, pos = snaps["state"][-1], snaps["pos"][-1]
    foragers = pos[(state == F1) | (state == F2)]
    near = Arena.from_scenario(sc).clearance(foragers) < 0.1
    m = result.metrics
    return name, seed, m["navigation_delay.foragers"], m["round_trips"], float(near.mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    jobs = [(name, seed) for name in VARIANTS for seed in range(args.seeds)]
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(one, jobs))
    print("| variant | seed | navigation_delay.foragers | round trips | foragers within 0.1 m of a wall |")
    print("| --- | --- | --- | --- | --- |")
    for name, seed, delay, trips, near in rows:
        d = "none" if delay is None else f"{delay:.0f} s"
        print(f"| {name} | {seed} | {d} | {trips:g} | {100 * near:.0f} % |")
    for name in VARIANTS:
        ds = [r[2] for r in rows if r[0] == name and r[2] is not None]
        print(f"{name}: median forager delay {np.median(ds):.0f} s over {len(ds)} seeds")


if __name__ == "__main__":
    main()
