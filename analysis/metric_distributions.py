"""Distribution of the key metrics of the paper scenarios over many seeds.

Usage::

    python analysis/metric_distributions.py --out docs/data/metrics-before.csv [--seeds 48] [--first 0]
        [--jobs 2] [--runs runs/seeds-study]
    python analysis/metric_distributions.py --compare docs/data/metrics-before.csv docs/data/metrics-after.csv \
        --markdown docs/performance.md

The first form sweeps ``scenarios/seeds-study.toml`` into ``--runs`` (resumable):
``paper-obstacle`` and ``paper-open`` (their own N, 400 s) with seeds first …
first+seeds−1, and writes one row per run with the key metrics into ``--out``. The
second form compares two such tables: for each scenario and metric it prints
both means, the standard error of the first, and whether the second mean lies
within 2 standard errors of the first (the check of a change of
implementation that may only reorder random draws); with ``--markdown`` it
writes the table into the ``metrics`` block of that Markdown file.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd
from docblock import replace_block
from study_runs import sweep_shipped

STUDY = "seeds-study.toml"
SCENARIOS = ("paper-obstacle", "paper-open")
KEYS = (
    "t_conv",
    "round_trips",
    "navigation_delay.all",
    "navigation_delay.foragers",
    "navigation_delay.paper",
    "beacons.final",
    "beacons.spurious",
    "foragers.final",
    "entropy.final",
    "entropy.final_normalised",
    "radio.sent",
    "radio.in_range",
    "radio.delivered",
    "radio.capped",
    "sim.cycles",
)


def run(out: Path, seeds: int, jobs: int, first: int = 0, runs: Path | None = None) -> None:
    """Sweep the study for seeds ``first`` … ``first + seeds − 1``; write its key metrics to ``out``."""
    runs = runs or Path("runs") / f"seeds-study-{first}-{first + seeds - 1}"
    df = sweep_shipped(STUDY, runs, jobs, seeds=list(range(first, first + seeds)))
    df = df[["scenario", "seed", *KEYS, "sim.wall_s"]]
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out, index=False)
    print(df.groupby("scenario", sort=False)[list(KEYS)].mean().T.to_string())
    print(f"wrote {out}")


def compare(before: Path, after: Path, markdown: Path | None) -> bool:
    a, b = pd.read_csv(before), pd.read_csv(after)
    lines = [
        "| scenario | metric | mean before | s.e. before | mean after | s.e. after | |Δ| / s.e. before "
        "| |Δ| / s.e. of Δ |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    ok = True
    for name in SCENARIOS:
        for key in KEYS:
            x, y = a.loc[a.scenario == name, key].dropna(), b.loc[b.scenario == name, key].dropna()
            if len(x) < 2 or len(y) < 2:
                # navigation_delay.paper is undefined while some robot never completes a trip.
                lines.append(f"| {name} | `{key}` | {len(x)} values | | {len(y)} values | | | |")
                continue
            se_x = x.std(ddof=1) / math.sqrt(len(x))
            se_y = y.std(ddof=1) / math.sqrt(len(y))
            diff = abs(y.mean() - x.mean())
            z = diff / se_x if se_x > 0 else (0.0 if diff == 0 else math.inf)
            within = z <= 2.0
            ok &= within
            se_d = math.hypot(se_x, se_y)
            z_d = diff / se_d if se_d > 0 else 0.0
            lines.append(
                f"| {name} | `{key}` | {x.mean():.4g} | {se_x:.3g} | {y.mean():.4g} | {se_y:.3g} | "
                f"{z:.2f}{'' if within else ' (outside)'} | {z_d:.2f} |"
            )
    text = "\n".join(lines)
    print(text)
    if markdown is not None:
        replace_block(markdown, "metrics", text)
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path)
    ap.add_argument("--seeds", type=int, default=48)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--first", type=int, default=0, help="first seed")
    ap.add_argument(
        "--runs", type=Path, default=None, help="the study directory [runs/seeds-study-FIRST-LAST]"
    )
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args()
    if args.compare:
        ok = compare(*args.compare, args.markdown)
        raise SystemExit(0 if ok else 1)
    if args.out is None:
        ap.error("--out or --compare is required")
    run(args.out, args.seeds, args.jobs, args.first, args.runs)


if __name__ == "__main__":
    main()
