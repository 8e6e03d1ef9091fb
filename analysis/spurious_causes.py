"""Spurious beacons by cause against the step v₀τ/δ: the table of docs/model.md §4.2.

Usage::

    python analysis/spurious_causes.py [--seeds 3] [--docs]

Runs ``paper-obstacle`` (N = 100, T = 400 s, ideal channel) with v₀ ∈ {0.05,
0.10, 0.15, 0.25} m/s (τ = 1 s, δ = 0.4 m), with asynchronous and synchronous
clocks (sync is the paper's lock-step rule), plus one lossy channel, and
writes the mean beacon count, the spurious beacons and their split by cause
into the ``spurious`` block of ``docs/model.md``, and the shares the README
quotes into its ``spurious-shares`` block (and prints them).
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

SPEEDS = (0.05, 0.10, 0.15, 0.25)
CAUSES = ("channel", "motion", "other")
#: (label, overrides) of every configuration, in table order.
CONFIGS = [
    *(
        (f"{mode}, v0 = {v0:.2f}", [f'clock.mode="{mode}"', f"motion.v0={v0}"])
        for mode in ("async", "sync")
        for v0 in SPEEDS
    ),
    ("async, v0 = 0.25, loss 0.2", ['clock.mode="async"', "motion.v0=0.25", "radio.loss=0.2"]),
]


def one(job: tuple[int, int]) -> tuple[int, int, dict[str, float]]:
    k, seed = job
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", CONFIGS[k][1])
    m = simulate(sc, seed).metrics
    keys = ["beacons.final", "beacons.spurious", *(f"beacons.spurious_{c}" for c in CAUSES)]
    return (
        k,
        seed,
        {key: float(m[key]) for key in keys}
        | {"step": sc.motion.v0 * sc.clock.tau / sc.radio.range},
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    add_output_options(ap, "spurious-causes")
    args = ap.parse_args()
    out = output_root(args)
    jobs = [(k, seed) for k in range(len(CONFIGS)) for seed in range(args.seeds)]
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(one, jobs))
    lines = [
        f"Means over seeds 0 … {args.seeds - 1}; shares are of the spurious beacons.",
        "",
        "| clocks, v₀ [m/s] | v₀τ/δ | beacons | spurious | share of beacons | channel | motion | other |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    shares: dict[str, list[float]] = {}
    for k, (label, _) in enumerate(CONFIGS):
        got = [r[2] for r in rows if r[0] == k]
        mean = {key: float(np.mean([g[key] for g in got])) for key in got[0]}
        total = mean["beacons.spurious"]
        shares[label] = [
            100 * mean[f"beacons.spurious_{c}"] / total if total else 0.0 for c in CAUSES
        ]
        lines.append(
            f"| {label} | {mean['step']:.3f} | {mean['beacons.final']:.1f} | {total:.1f} | "
            f"{100 * total / mean['beacons.final']:.0f} % | "
            + " | ".join(f"{s:.0f} %" for s in shares[label])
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
