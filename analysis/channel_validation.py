"""The medium against theory: the figures and table of docs/communication.md.

Usage::

    python analysis/channel_validation.py [--out runs/channel-study] [--workers 2] [--docs]

1. Periodic senders with random phases, all in mutual range (the ``static``
   policy, async clocks with 5 % drift, collisions and half-duplex on):
   delivered / in_range against (1 − 2a/τ)^(n−1); ``scenarios/channel-study.toml``,
   swept into ``--out`` (resumable).
2. Poisson senders around a receive-only radio: throughput S against pure
   ALOHA, S = G·e^(−2G) (:mod:`channel_aloha`, a radio medium without robots).

Writes docs/img/channel-periodic.png and docs/img/channel-aloha.png, and the
tables into the ``channel-periodic`` and ``channel-aloha`` blocks of
docs/communication.md.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from channel_aloha import poisson_throughput  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402
from study_runs import ROOT, sweep_shipped  # noqa: E402

STUDY = "channel-study.toml"
IMG = ROOT / "docs" / "img"
DOC = ROOT / "docs" / "communication.md"
# The rows of the periodic table in docs/communication.md; the figure has every n.
TABLE_NS = (2, 5, 12, 30)


def aloha(args: tuple[float, int]) -> float:
    load, seed = args
    return poisson_throughput(load, airtime=0.01, senders=20, horizon=40.0, seed=seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/channel-study"))
    ap.add_argument("--workers", type=int, default=None)
    add_output_options(ap, "channel-validation")
    args = ap.parse_args()
    out = output_root(args)
    global IMG, DOC
    IMG, DOC = out / "docs" / "img", doc(out, "docs/communication.md")
    df = sweep_shipped(STUDY, args.out, args.workers)
    df["ratio"] = df["radio.delivered"] / df["radio.in_range"]
    periodic = {
        (int(n), float(a)): g["ratio"].tolist()
        for (a, n), g in df.groupby(["radio.airtime", "swarm.n"], sort=False)
    }
    ns = list(dict.fromkeys(int(n) for n in df["swarm.n"]))
    ratios = list(dict.fromkeys(float(a) for a in df["radio.airtime"]))
    seeds = df["seed"].nunique()
    loads = [0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0]
    thr = {g: [aloha((g, s)) for s in range(3)] for g in loads}

    print(
        f"periodic senders, all in range: delivered / in_range (mean ± s.e. over {seeds} seeds "
        "of 600 s)"
    )
    print(f"{'n':>4} {'a/tau':>6} {'theory':>8} {'simulated':>18}")
    rows = ["| n | a/τ | theory | simulated |", "| --- | --- | --- | --- |"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for a, colour in zip(ratios, ("tab:blue", "tab:orange", "tab:green"), strict=True):
        means, errs = [], []
        for n in ns:
            r = periodic[(n, a)]
            mean, se = float(np.mean(r)), float(np.std(r, ddof=1) / math.sqrt(len(r)))
            means.append(mean)
            errs.append(se)
            print(f"{n:>4} {a:>6.2f} {(1 - 2 * a) ** (n - 1):>8.4f} {mean:>10.4f} ± {se:.4f}")
            if n in TABLE_NS:
                rows.append(
                    f"| {n} | {a:.2f} | {(1 - 2 * a) ** (n - 1):.4f} | {mean:.4f} ± {se:.4f} |"
                )
        grid = np.linspace(2, 30, 200)
        ax.plot(grid, (1 - 2 * a) ** (grid - 1), color=colour, lw=1)
        ax.errorbar(ns, means, yerr=errs, fmt="o", color=colour, ms=4, label=f"a/τ = {a:g}")
    ax.set_xlabel("robots in mutual range n")
    ax.set_ylabel("delivered / in range")
    ax.set_title("Periodic senders, random phases: simulated (dots) vs $(1-2a/\\tau)^{n-1}$")
    ax.legend()
    fig.tight_layout()
    fig.savefig(IMG / "channel-periodic.png", dpi=110)
    plt.close(fig)
    replace_block(DOC, "channel-periodic", "\n".join(rows))

    print(
        "\nPoisson senders (pure ALOHA): throughput S per airtime (mean of 3 seeds of 4000 airtimes)"
    )
    print(f"{'G':>6} {'theory':>8} {'simulated':>10}")
    fig, ax = plt.subplots(figsize=(6, 4))
    grid = np.linspace(0, 2.2, 200)
    ax.plot(grid, grid * np.exp(-2 * grid), color="k", lw=1, label="$G e^{-2G}$")
    sim = [float(np.mean(thr[g])) for g in loads]
    for g, s in zip(loads, sim, strict=True):
        print(f"{g:>6.2f} {g * math.exp(-2 * g):>8.4f} {s:>10.4f}")
    ax.plot(loads, sim, "o", color="tab:red", label="simulated")
    ax.set_xlabel("offered load G [packets per airtime]")
    ax.set_ylabel("throughput S")
    ax.set_title("Poisson senders around one listener")
    ax.legend()
    fig.tight_layout()
    fig.savefig(IMG / "channel-aloha.png", dpi=110)
    plt.close(fig)
    replace_block(
        DOC,
        "channel-aloha",
        "\n".join(
            [
                "| G | " + " | ".join(f"{g:.2f}" for g in loads) + " |",
                "| --- | " + " | ".join("---" for _ in loads) + " |",
                "| theory | " + " | ".join(f"{g * math.exp(-2 * g):.4f}" for g in loads) + " |",
                "| simulated | " + " | ".join(f"{v:.4f}" for v in sim) + " |",
            ]
        ),
    )
    print(
        f"\nwrote {IMG}/channel-periodic.png, channel-aloha.png and the channel-* blocks of {DOC}"
    )


if __name__ == "__main__":
    main()
