"""How strong is the random-walk baseline? Its turn against the delay: the table of the README.

Usage::

    python analysis/random_walk_turn.py [--seeds 3] [--docs]

Runs ``paper-obstacle`` (N = 100, T = 400 s) with ``policy = "random-walk"``
and the exploration turn α_u ~ N(0, ``algorithm.turn_std``²) per cycle for
``turn_std`` = 0.25 rad (the default, the authors' choice), 1 rad and 100 rad
(after wrapping, a uniform turn), and the self-guided swarm for comparison,
and writes the navigation delays and how many robots the per-agent mean covers
into the ``random-walk`` block of ``README.md`` (and prints them).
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
from eventswarm.run import simulate  # noqa: E402

VARIANTS = {
    "random walk, turn_std = 0.25 rad": ['policy="random-walk"', "algorithm.turn_std=0.25"],
    "random walk, turn_std = 1 rad": ['policy="random-walk"', "algorithm.turn_std=1.0"],
    "random walk, turn_std = 100 rad (uniform)": [
        'policy="random-walk"',
        "algorithm.turn_std=100.0",
    ],
    "self-guided": [],
}
KEYS = (
    "navigation_delay.all",
    "navigation_delay.foragers",
    "navigation_delay.per_agent",
    "navigation_delay.per_agent_count",
)


def one(job: tuple[str, int]) -> tuple[str, int, dict[str, float | None]]:
    name, seed = job
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", VARIANTS[name])
    m = simulate(sc, seed).metrics
    return name, seed, {key: m[key] for key in KEYS}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    add_output_options(ap, "random-walk-turn")
    args = ap.parse_args()
    out = output_root(args)
    jobs = [(name, seed) for name in VARIANTS for seed in range(args.seeds)]
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(one, jobs))
    lines = [
        f"`paper-obstacle`, N = 100, T = 400 s; means over seeds 0 … {args.seeds - 1}.",
        "",
        "| policy | navigation_delay.all | navigation_delay.foragers | navigation_delay.per_agent "
        "| robots with a round trip |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name in VARIANTS:
        got = [r[2] for r in rows if r[0] == name]
        cells = []
        for key in KEYS:
            vals = [v for g in got if (v := g[key]) is not None]
            unit = "" if key.endswith("_count") else " s"
            cells.append(f"{np.mean(vals):.0f}{unit}" if len(vals) == len(got) else "n/a")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    print("\n".join(lines))
    replace_block(doc(out, "README.md"), "random-walk", "\n".join(lines))


if __name__ == "__main__":
    main()
