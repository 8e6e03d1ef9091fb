"""The shipped rule for reconfiguring beacons against static ones on 24 seeds, with intervals.

Usage::

    python analysis/reconfiguring_seeds.py [--workers W] [--out DIR] [--docs]

Runs ``scenarios/reconfiguring-seeds.toml`` through the sweep into ``DIR/reconfiguring-seeds``
(a run already there is not run again) and writes the block ``reconfiguring-seeds`` of
``docs/extensions.md`` (with ``--docs``; otherwise under ``--out-dir``): per arena and body,
the median beacons at T and forager navigation delay of static beacons and of the rule, the
ratios of the rule's medians to static's with 95 % percentile-bootstrap intervals (the seeds of
each group resampled independently, :data:`RESAMPLES` times, a fixed generator seed), and
whether the setting meets the aim of ``analysis/reconfiguring_study.py`` (at most 0.8× the
beacons with at most 1.1× the delay): *yes* if both intervals lie within it, *no* if one lies
wholly outside, *undecided* otherwise. It also counts the seeds whose forager delay is more than
1.5 times static's median (the rule retired beacons the foragers needed).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from reconfiguring_study import BEACONS_AIM, DELAY_AIM
from study_runs import sweep_shipped

ROOT = Path(__file__).resolve().parent.parent
STUDY = "reconfiguring-seeds.toml"
RULE = "retire idle 20 s, hold 100 s"
#: Bootstrap resamples of each interval.
RESAMPLES = 4000
#: A seed whose forager delay exceeds this many times static's median counts as over-retired.
SLOW = 1.5


def ratio_interval(
    rule: np.ndarray, static: np.ndarray, rng: np.random.Generator
) -> tuple[float, float, float]:
    """median(rule)/median(static) and its 95 % percentile-bootstrap interval."""
    point = float(np.median(rule) / np.median(static))
    a = rng.choice(rule, size=(RESAMPLES, rule.size))
    b = rng.choice(static, size=(RESAMPLES, static.size))
    boot = np.median(a, axis=1) / np.median(b, axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return point, float(lo), float(hi)


def verdict(beacons: tuple[float, float, float], delay: tuple[float, float, float]) -> str:
    if beacons[2] <= BEACONS_AIM and delay[2] <= DELAY_AIM:
        return "yes"
    if beacons[1] > BEACONS_AIM or delay[1] > DELAY_AIM:
        return "no"
    return "undecided"


def table(df: pd.DataFrame) -> str:
    rng = np.random.default_rng(0)
    lines = [
        "| arena | body | seeds | beacons at T, static / rule | × static [95 % interval] "
        "| forager delay [s], static / rule | × static [95 % interval] | seeds slower than "
        f"{SLOW:g}× | aim |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (scenario, body), g in df.groupby(["scenario", "motion.body"], sort=True):
        st, ru = g[g.grid == "static"], g[g.grid == RULE]
        b_s, b_r = st["beacons.final"].to_numpy(float), ru["beacons.final"].to_numpy(float)
        d_s = st["navigation_delay.foragers"].dropna().to_numpy(float)
        d_r = ru["navigation_delay.foragers"].dropna().to_numpy(float)
        b = ratio_interval(b_r, b_s, rng)
        d = ratio_interval(d_r, d_s, rng)
        slow = int((d_r > SLOW * np.median(d_s)).sum())
        missing = len(ru) - d_r.size
        lines.append(
            f"| {scenario} | {body} | {len(st)} / {len(ru)} | {np.median(b_s):.0f} / "
            f"{np.median(b_r):.0f} | {b[0]:.2f} [{b[1]:.2f}, {b[2]:.2f}] | {np.median(d_s):.1f} / "
            f"{np.median(d_r):.1f} | {d[0]:.2f} [{d[1]:.2f}, {d[2]:.2f}] | {slow}"
            + (f" (+{missing} without a round trip)" if missing else "")
            + f" | {verdict(b, d)} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "runs", help="directory of the sweep directory"
    )
    add_output_options(parser, "reconfiguring-seeds")
    args = parser.parse_args()
    root = output_root(args)
    df = sweep_shipped(STUDY, args.out / "reconfiguring-seeds", args.workers)
    seeds = sorted(df.seed.unique())
    note = (
        f"Seeds {seeds[0]}–{seeds[-1]}, N = 101, T = 400 s; medians over seeds; × static: the "
        "ratio of the rule's median to static's, with a 95 % percentile-bootstrap interval "
        f"({RESAMPLES} resamples, the seeds of each group resampled independently); aim: at most "
        f"{BEACONS_AIM:g}× the beacons with at most {DELAY_AIM:g}× the forager delay, *yes* if "
        "both intervals lie within it, *no* if one lies wholly outside, *undecided* otherwise; "
        "`python analysis/reconfiguring_seeds.py --docs`."
    )
    md = table(df)
    replace_block(doc(root, "docs/extensions.md"), "reconfiguring-seeds", f"{note}\n\n{md}")
    print(md)


if __name__ == "__main__":
    main()
