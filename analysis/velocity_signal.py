"""Which velocity should a forager report? The table of docs/model.md §4.5.

Usage::

    python analysis/velocity_signal.py [--seeds 3] [--docs]

Runs ``paper-obstacle`` (N = 100, T = 400 s) with ``algorithm.velocity_signal``
"displacement" (the default) and "heading", and the random-walk baseline, and
prints the forager navigation delay, the round trips and the share of foragers
within 0.1 m of a wall or the obstacle at T, into the ``velocity-signal`` block
of ``docs/model.md`` (and prints them).
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "analysis"))

from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402

from eventswarm.config.scenario import load_scenario  # noqa: E402
from eventswarm.model.states import F1, F2  # noqa: E402
from eventswarm.run import simulate  # noqa: E402
from eventswarm.space.arena import Arena  # noqa: E402

VARIANTS = {
    "displacement": ['algorithm.velocity_signal="displacement"'],
    "heading": ['algorithm.velocity_signal="heading"'],
    "random-walk": ['policy="random-walk"'],
}


def one(args: tuple[str, int]) -> tuple[str, int, float | None, float, float]:
    name, seed = args
    sc, _ = load_scenario(
        ROOT / "scenarios" / "paper-obstacle.toml", ["swarm.n=100", *VARIANTS[name]]
    )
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
    add_output_options(ap, "velocity-signal")
    args = ap.parse_args()
    out = output_root(args)
    jobs = [(name, seed) for name in VARIANTS for seed in range(args.seeds)]
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(one, jobs))
    lines = [
        f"Measured on `paper-obstacle.toml` (N = 100, T = 400 s, seeds 0 … {args.seeds - 1}) by "
        "`python analysis/velocity_signal.py`:",
        "",
        "| variant | seed | `navigation_delay.foragers` | round trips | foragers within 0.1 m of a wall at T |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, seed, delay, trips, near in rows:
        d = "none" if delay is None else f"{delay:.0f} s"
        lines.append(f"| {name} | {seed} | {d} | {trips:g} | {100 * near:.0f} % |")
    median: dict[str, float | None] = {}
    for name in VARIANTS:
        ds = [r[2] for r in rows if r[0] == name and r[2] is not None]
        median[name] = float(np.median(ds)) if ds else None
    lines += [
        "",
        "Median forager navigation delay over the seeds: "
        + ", ".join(
            f"`{name}` " + ("none" if m is None else f"{m:.0f} s") for name, m in median.items()
        )
        + ".",
    ]
    disp, head, walk = median["displacement"], median["heading"], median["random-walk"]
    if disp is not None and head is not None and walk is not None:
        lines.append(
            f'With `"heading"` the forager delay is {head / disp:.1f} times that of `"displacement"`, '
            + (
                "and worse than the random walk's."
                if head > walk
                else "though still below the random walk's."
            )
        )
    print("\n".join(lines))
    replace_block(doc(out, "docs/model.md"), "velocity-signal", "\n".join(lines))


if __name__ == "__main__":
    main()
