"""Which velocity should a forager report? The table of docs/model.md §4.5.

Usage::

    python analysis/velocity_signal.py [--seeds 3] [--out runs/velocity-signal-study] [--docs]

Sweeps ``scenarios/velocity-signal-study.toml`` into ``--out`` (resumable, with snapshots):
``paper-obstacle`` (N = 100, T = 400 s) with ``algorithm.velocity_signal`` "displacement"
(the default) and "heading", and the random-walk baseline, and prints the forager navigation
delay, the round trips and the share of foragers within 0.1 m of a wall or the obstacle at T,
into the ``velocity-signal`` block of ``docs/model.md`` (and prints them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from study_runs import sweep_shipped

import eventswarm as es

STUDY = "velocity-signal-study.toml"


def variant(row: pd.Series) -> str:
    """The table's name of the variant a run of the study is."""
    return "random-walk" if row["grid"] == "random-walk" else str(row["algorithm.velocity_signal"])


def near_wall(run_dir: Path) -> float:
    """The share of the foragers within 0.1 m of a wall or the obstacle at T, in a run directory."""
    result = es.read_run(run_dir)
    snaps = result.snapshots
    state, pos = snaps["state"][-1], snaps["pos"][-1]
    foragers = pos[(state == es.F1) | (state == es.F2)]
    return float((es.Arena.from_scenario(result.scenario).clearance(foragers) < 0.1).mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("runs/velocity-signal-study"))
    ap.add_argument("--workers", type=int, default=None)
    add_output_options(ap, "velocity-signal")
    args = ap.parse_args()
    out = output_root(args)
    df = sweep_shipped(STUDY, args.out, args.workers, snapshots=True, seeds=args.seeds)
    rows = [
        (
            variant(r),
            int(r["seed"]),
            None if pd.isna(r["navigation_delay.foragers"]) else r["navigation_delay.foragers"],
            r["round_trips"],
            near_wall(args.out / r["run_dir"]),
        )
        for _, r in df.iterrows()
    ]
    variants = list(dict.fromkeys(r[0] for r in rows))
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
    for name in variants:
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
