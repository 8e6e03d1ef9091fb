"""How strong is the random-walk baseline? Its turn against the delay: the table of the README.

Usage::

    python analysis/random_walk_turn.py [--seeds 3] [--out runs/random-walk-study] [--docs]

Sweeps ``scenarios/random-walk-study.toml`` into ``--out`` (resumable): ``paper-obstacle``
(N = 100, T = 400 s) with ``policy = "random-walk"`` and the exploration turn
α_u ~ N(0, ``algorithm.turn_std``²) per cycle for ``turn_std`` = 0.25 rad (the default, the
authors' choice), 1 rad and 100 rad (after wrapping, a uniform turn), and the self-guided
swarm for comparison, and writes the navigation delays and how many robots the per-agent
mean covers into the ``random-walk`` block of ``README.md`` (and prints them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from study_runs import sweep_shipped

STUDY = "random-walk-study.toml"
KEYS = (
    "navigation_delay.all",
    "navigation_delay.foragers",
    "navigation_delay.per_agent",
    "navigation_delay.per_agent_count",
)


def variant(row: pd.Series) -> str:
    """The table's name of the variant a run of the study is."""
    if row["grid"] == "self-guided":
        return "self-guided"
    turn = row["algorithm.turn_std"]
    return f"random walk, turn_std = {turn:g} rad" + (" (uniform)" if turn == 100.0 else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("runs/random-walk-study"))
    ap.add_argument("--workers", type=int, default=2)
    add_output_options(ap, "random-walk-turn")
    args = ap.parse_args()
    out = output_root(args)
    df = sweep_shipped(STUDY, args.out, args.workers, seeds=args.seeds)
    df["variant"] = df.apply(variant, axis=1)
    lines = [
        f"`paper-obstacle`, N = 100, T = 400 s; means over seeds 0 … {args.seeds - 1}.",
        "",
        "| policy | navigation_delay.all | navigation_delay.foragers | navigation_delay.per_agent "
        "| robots with a round trip |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, got in df.groupby("variant", sort=False):
        cells = []
        for key in KEYS:
            vals = got[key]
            unit = "" if key.endswith("_count") else " s"
            cells.append(f"{np.mean(vals):.0f}{unit}" if vals.notna().all() else "n/a")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    print("\n".join(lines))
    replace_block(doc(out, "README.md"), "random-walk", "\n".join(lines))


if __name__ == "__main__":
    main()
