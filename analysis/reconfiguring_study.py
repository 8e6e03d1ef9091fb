"""Run the study of reconfiguring beacons through the sweep and write its table into docs/extensions.md.

Usage::

    python analysis/reconfiguring_study.py [--workers W] [--out DIR] [--docs]

Runs ``scenarios/reconfiguring-study.toml`` through :func:`eventswarm.studies.sweep.sweep` into
``DIR/reconfiguring-study`` (default ``DIR`` = ``runs/``; a run already there is not run again,
so a second call only rewrites the table), reads its ``results.parquet`` and writes (with
``--docs``; otherwise the same files under ``--out-dir``, ``docblock.output_root``)

* ``docs/data/reconfiguring.csv``: one row per run;
* the block ``reconfiguring`` of ``docs/extensions.md``: per arena, body and rule, the median
  and interquartile range over seeds of ``beacons.final``, ``navigation_delay.foragers``,
  ``beacons.path_distance`` and ``beacons.idle_share`` (and of the retirements), the ratios of
  the first two medians to those of static beacons, and whether the rule meets the aim of the
  study: at most 0.8 times the beacons of static beacons with a forager delay at most 1.1 times
  theirs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from study_runs import spread, sweep_shipped

ROOT = Path(__file__).resolve().parent.parent
STUDY = "reconfiguring-study.toml"
#: The aim: at most this share of the beacons of static beacons at T ...
BEACONS_AIM = 0.8
#: ... with a forager navigation delay at most this many times theirs.
DELAY_AIM = 1.1
#: Where the rules were tuned (the other arena and body are held out).
TUNED = ("paper-obstacle", "particle")
COLUMNS = {
    "beacons.final": "beacons",
    "navigation_delay.foragers": "delay",
    "beacons.path_distance": "path_distance",
    "beacons.idle_share": "idle_share",
    "beacons.retired": "retired",
    "beacons.rebeaconed": "rebeaconed",
    "round_trips": "round_trips",
}


def run_study(out: Path, workers: int) -> pd.DataFrame:
    """Sweep the study into ``out`` and return one row per run that succeeded."""
    df = sweep_shipped(STUDY, out, workers)
    rows = pd.DataFrame(
        {
            "scenario": df["scenario"],
            "body": df["motion.body"],
            "rule": df["grid"],
            "seed": df["seed"],
            **{short: pd.to_numeric(df[key], errors="coerce") for key, short in COLUMNS.items()},
        }
    )
    return rows


def table(rows: pd.DataFrame) -> tuple[str, pd.DataFrame]:
    """The markdown table of the study and, per arena, body and rule, the ratios to static."""
    order = list(dict.fromkeys(rows.rule))
    lines = [
        "| arena | body | rule | beacons at T | × static | forager delay [s] | × static "
        "| path distance [m] | idle share | retired | became beacons again | aim |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    ratios = []
    for (scenario, body), g in rows.groupby(["scenario", "body"], sort=True):
        static = g[g.rule == "static"]
        b0, d0 = static.beacons.median(), static.delay.median()
        for rule in order:
            h = g[g.rule == rule]
            if h.empty:
                continue
            rb, rd = h.beacons.median() / b0, h.delay.median() / d0
            meets = rb <= BEACONS_AIM and rd <= DELAY_AIM and h.delay.notna().all()
            tuned = (scenario, body) == TUNED
            ratios.append(
                {
                    "scenario": scenario,
                    "body": body,
                    "rule": rule,
                    "beacons_ratio": rb,
                    "delay_ratio": rd,
                    "meets": meets,
                    "tuned": tuned,
                }
            )
            aim = "–" if rule == "static" else ("yes" if meets else "no")
            lines.append(
                f"| {scenario} | {body} | {rule} | {spread(h.beacons, 0)} | {rb:.2f} | "
                f"{spread(h.delay, 1)} | {rd:.2f} | {spread(h.path_distance, 2)} | "
                f"{spread(h.idle_share, 2)} | {spread(h.retired, 0)} | "
                f"{spread(h.rebeaconed, 0)} | {aim} |"
            )
    return "\n".join(lines), pd.DataFrame(ratios)


def summary(ratios: pd.DataFrame) -> str:
    """Which rules meet the aim, on the tuned setting and on the held-out ones."""
    out = []
    rules = [r for r in dict.fromkeys(ratios.rule) if r != "static"]
    for rule in rules:
        g = ratios[ratios.rule == rule]
        tuned = g[g.tuned]
        held = g[~g.tuned]
        places = ", ".join(
            f"{r.scenario} {r.body} ({r.beacons_ratio:.2f}×, {r.delay_ratio:.2f}×)"
            for r in held.itertuples()
            if r.meets
        )
        out.append(
            f"- **{rule}**: meets the aim on the tuned setting: "
            f"{'yes' if bool(tuned.meets.all()) and len(tuned) else 'no'}; on "
            f"{int(held.meets.sum())} of the {len(held)} held-out arena and body settings"
            + (f" ({places})" if places else "")
            + "."
        )
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "runs", help="directory of the sweep directory"
    )
    add_output_options(parser, "reconfiguring-study")
    args = parser.parse_args()
    root = output_root(args)
    rows = run_study(args.out / "reconfiguring-study", args.workers)
    rows.to_csv(root / "docs" / "data" / "reconfiguring.csv", index=False)
    md, ratios = table(rows)
    seeds = sorted(rows.seed.unique())
    note = (
        f"Seeds {seeds[0]}–{seeds[-1]} ({len(seeds)} per row); median [25th, 75th percentile] "
        "over seeds; × static: the ratio of the medians to those of static beacons in the same "
        f"arena and body; aim: at most {BEACONS_AIM:g}× the beacons with a forager delay at most "
        f"{DELAY_AIM:g}× static's. The rules were tuned on {TUNED[0]} with {TUNED[1]} bodies, "
        "seeds 0–5."
    )
    replace_block(
        doc(root, "docs/extensions.md"), "reconfiguring", f"{note}\n\n{md}\n\n{summary(ratios)}"
    )
    print(md)
    print(summary(ratios))


if __name__ == "__main__":
    main()
