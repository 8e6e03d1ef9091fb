"""Spurious beacons by cause against the step v₀τ/δ: the table of docs/model.md §4.2.

Usage::

    python analysis/spurious_causes.py [--seeds 3] [--out runs/spurious-study] [--docs]

Sweeps ``scenarios/spurious-study.toml`` into ``--out`` (resumable): ``paper-obstacle``
(N = 100, T = 400 s, ideal channel) with v₀ ∈ {0.05, 0.10, 0.15, 0.25} m/s (τ = 1 s,
δ = 0.4 m), with asynchronous and synchronous clocks (sync is the paper's lock-step rule),
plus one lossy channel, and writes the mean beacon count, the spurious beacons and their
split by cause into the ``spurious`` block of ``docs/model.md``, and the shares the README
quotes into its ``spurious-shares`` block (and prints them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from study_runs import ROOT, sweep_shipped

import eventswarm as es

STUDY = "spurious-study.toml"
CAUSES = ("channel", "motion", "other")
KEYS = ("beacons.final", "beacons.spurious", *(f"beacons.spurious_{c}" for c in CAUSES))


def label(row: pd.Series) -> str:
    """The table's name of the configuration a run of the study is."""
    text = f"{row['clock.mode']}, v0 = {row['motion.v0']:.2f}"
    return text + (f", loss {row['radio.loss']:g}" if row["grid"] == "loss" else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("runs/spurious-study"))
    ap.add_argument("--workers", type=int, default=2)
    add_output_options(ap, "spurious-causes")
    args = ap.parse_args()
    out = output_root(args)
    df = sweep_shipped(STUDY, args.out, args.workers, seeds=args.seeds)
    df["label"] = df.apply(label, axis=1)
    # τ and δ are the scenario's own: read them, not assumed.
    base, _ = es.load_scenario(ROOT / "scenarios" / "paper-obstacle.toml")
    df["step"] = df["motion.v0"] * base.clock.tau / base.radio.range
    lines = [
        f"Means over seeds 0 … {args.seeds - 1}; shares are of the spurious beacons.",
        "",
        "| clocks, v₀ [m/s] | v₀τ/δ | beacons | spurious | share of beacons | channel | motion | other |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    shares: dict[str, list[float]] = {}
    for name, got in df.groupby("label", sort=False):
        mean = {key: float(got[key].astype(float).mean()) for key in (*KEYS, "step")}
        total = mean["beacons.spurious"]
        shares[name] = [
            100 * mean[f"beacons.spurious_{c}"] / total if total else 0.0 for c in CAUSES
        ]
        lines.append(
            f"| {name} | {mean['step']:.3f} | {mean['beacons.final']:.1f} | {total:.1f} | "
            f"{100 * total / mean['beacons.final']:.0f} % | "
            + " | ".join(f"{s:.0f} %" for s in shares[name])
            + " |"
        )
    print("\n".join(lines))
    replace_block(doc(out, "docs/model.md"), "spurious", "\n".join(lines))
    # The README quotes the motion share at Table I's step on the ideal channel, per clock mode.
    motion = {
        mode: shares[f"{mode}, v0 = 0.25"][CAUSES.index("motion")] for mode in ("async", "sync")
    }
    replace_block(
        doc(out, "README.md"),
        "spurious-shares",
        "With Table I the step v₀τ = 0.25 m is 0.625 δ, and on the ideal channel "
        f"{motion['sync']:.0f} % of the spurious beacons are `motion` in sync mode (the paper's lock-step "
        f"rule) and {motion['async']:.0f} % in async mode (`paper-obstacle`, means over seeds "
        f"0 … {args.seeds - 1} of `analysis/spurious_causes.py`): the paper's own rule makes them too.",
    )


if __name__ == "__main__":
    main()
