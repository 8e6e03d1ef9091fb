"""The paper's real-robot claim on ``real-robots``: are all non-beacon robots cycling after ~30 steps?

Usage::

    python analysis/real_robots_cycling.py [--seeds 8] [--docs]

Section V-B: "after 30 steps all non-beacon robots travel back and forth between the target
regions". Runs ``scenarios/real-robots.toml`` (35 disc robots, sync clocks, τ = 1 s, T = 200 s)
for seeds 0 … seeds − 1 and counts, at t = 30, 60 and 90 s, the robots that are foragers (F₁ or
F₂) at t and, of these, those that have reached 𝒮 or 𝒯 by t (at least one switch F₁ ↔ F₂ at or
before t, from the trip log). Writes the block ``real-robots`` of ``docs/studies.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block

import eventswarm as es

ROOT = Path(__file__).resolve().parent.parent
TIMES = (30.0, 60.0, 90.0)


def cycling(trips: pd.DataFrame, t: float) -> tuple[int, int]:
    """(foragers at ``t``, those of them with a switch F₁ ↔ F₂ at or before ``t``)."""
    upto = trips[trips.t <= t]
    state = upto.groupby("robot").to.last()
    foragers = state[(state == es.F1) | (state == es.F2)].index
    legs = upto[
        ((upto["from"] == es.F1) & (upto.to == es.F2))
        | ((upto["from"] == es.F2) & (upto.to == es.F1))
    ]
    return len(foragers), int(np.isin(foragers, legs.robot.unique()).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="seeds 0 … seeds − 1 [8]")
    add_output_options(parser, "real-robots-cycling")
    args = parser.parse_args()
    root = output_root(args)
    sc, _ = es.load_scenario(ROOT / "scenarios" / "real-robots.toml", [])
    rows = []
    for seed in range(args.seeds):
        trips = es.simulate(sc, seed).trips
        rows.append([cycling(trips, t) for t in TIMES])
    head = " | ".join(f"by {t:g} s" for t in TIMES)
    lines = [
        f"| seed | {head} |",
        "| --- | " + " | ".join("---" for _ in TIMES) + " |",
    ]
    for seed, row in enumerate(rows):
        lines.append(f"| {seed} | " + " | ".join(f"{k} of {n}" for n, k in row) + " |")
    totals = []
    for j in range(len(TIMES)):
        n = sum(r[j][0] for r in rows)
        k = sum(r[j][1] for r in rows)
        every = sum(r[j][1] == r[j][0] for r in rows)
        totals.append(f"{100 * k / n:.0f} % ({every}/{len(rows)} seeds all)")
    lines.append("| all seeds | " + " | ".join(totals) + " |")
    note = (
        f"`real-robots`, seeds 0–{args.seeds - 1}: foragers at t that have reached 𝒮 or 𝒯 by t "
        "(a switch F₁ ↔ F₂), of the foragers at t; the last row pools the seeds, and counts "
        "the seeds in which every forager had; `python analysis/real_robots_cycling.py --docs`."
    )
    text = f"{note}\n\n" + "\n".join(lines)
    replace_block(doc(root, "docs/studies.md"), "real-robots", text)
    print(text)


if __name__ == "__main__":
    main()
