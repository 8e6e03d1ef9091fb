"""The tolerances of ``convergence.time``, from long runs, and how it behaves as T grows.

Usage::

    python analysis/convergence_tolerance.py [--seeds 4] [--duration 2000] [--workers 2]
        [--out runs/convergence-study] [--docs]

Sweeps ``scenarios/convergence-study.toml`` into ``--out`` (resumable, with
snapshots): ``paper-obstacle`` and ``paper-open`` (N = 100) with disc and point
bodies for seeds 0 … seeds − 1 over ``duration`` seconds, and from their
snapshots:

- the largest trailing mean (window :data:`eventswarm.graph.measures.SMOOTH`)
  of the relative rates of change of ω and u after half the duration, by
  arena and body: the level a swarm whose weights only fluctuate sits at.
  The tolerances :data:`~eventswarm.graph.measures.TOL_W` and
  :data:`~eventswarm.graph.measures.TOL_U` are 1.2 times the largest of
  them (the script says whether the code's values still follow that rule);
- ``convergence.time`` and ``convergence.settled`` of the same runs seen
  up to T = 200, 400, … s (the snapshots up to T), by arena and body;
- ``docs/img/convergence-rates.png``: the smoothed rates against time;
- ``docs/data/convergence-tolerance.csv``: every run's values,

and rewrites the block ``convergence`` of ``docs/beacon-graph.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from matplotlib.figure import Figure
from study_runs import sweep_shipped

import eventswarm as es

STUDY = "convergence-study.toml"
HORIZONS = (200.0, 400.0, 600.0, 800.0, 1200.0, 1600.0, 2000.0)
MARGIN = 1.2


def read_one(run_dir: Path) -> dict[str, object]:
    """Read one run of the sweep; return its snapshot times, beacon masks, weights and guides."""
    result = es.read_run(run_dir)
    s = result.snapshots
    return {
        "arena": result.scenario.name,
        "body": result.scenario.motion.body,
        "seed": result.seed,
        "t": s["t"],
        "present": s["state"] == es.BEACON,
        "weights": s["weights"],
        "guides": s["guides"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--duration", type=float, default=2000.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("runs/convergence-study"))
    add_output_options(ap, "convergence-tolerance")
    args = ap.parse_args()
    out = output_root(args)
    df = sweep_shipped(
        STUDY,
        args.out,
        args.workers,
        snapshots=True,
        seeds=args.seeds,
        overrides=[f"run.duration={args.duration!r}"],
    )
    runs = [read_one(args.out / d) for d in df["run_dir"]]

    rows, fig = [], Figure(figsize=(11.0, 4.0))
    axes = fig.subplots(1, 2, sharex=True)
    late_from = args.duration / 2
    for r in runs:
        t = r["t"]
        conv = es.measures.convergence(t, r["present"], r["weights"], r["guides"])
        late = conv.t > late_from
        row = {
            "arena": r["arena"],
            "body": r["body"],
            "seed": r["seed"],
            "late_max_w": float(np.nanmax(conv.smooth_w[late])),
            "late_max_u": float(np.nanmax(conv.smooth_u[late])),
            "max_w_at_end": float(np.abs(r["weights"][-1]).max()),
        }
        for horizon in HORIZONS:
            if horizon > args.duration:
                continue
            upto = t <= horizon + 1e-9
            c = es.measures.convergence(
                t[upto], r["present"][upto], r["weights"][upto], r["guides"][upto]
            )
            row[f"time_{horizon:g}"] = c.time
            row[f"settled_{horizon:g}"] = c.settled
        rows.append(row)
        colour = "tab:blue" if r["arena"] == "paper-obstacle" else "tab:orange"
        style = "-" if r["body"] == "disc" else ":"
        axes[0].plot(conv.t, conv.smooth_w, color=colour, ls=style, lw=0.8)
        axes[1].plot(conv.t, conv.smooth_u, color=colour, ls=style, lw=0.8)
    for ax, tol, what in ((axes[0], es.measures.TOL_W, "ω"), (axes[1], es.measures.TOL_U, "u")):
        ax.axhline(tol, color="black", ls="--", lw=1.0, label=f"tolerance {tol:g}/s")
        ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.set_title(
            f"relative rate of change of {what}, {es.measures.SMOOTH:g}-s trailing mean [1/s]",
            fontsize=10,
        )
    axes[0].plot([], [], color="tab:blue", label="paper-obstacle")
    axes[0].plot([], [], color="tab:orange", label="paper-open")
    axes[0].plot([], [], color="0.3", ls=":", label="point bodies (solid: discs)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "docs" / "img" / "convergence-rates.png", dpi=90)
    df = pd.DataFrame(rows)
    df.to_csv(out / "docs" / "data" / "convergence-tolerance.csv", index=False)

    text = block(df, args)
    replace_block(doc(out, "docs/beacon-graph.md"), "convergence", text)
    print(text)


def block(df: pd.DataFrame, args: argparse.Namespace) -> str:
    """The Markdown of the block: the noise level by arena and body, the rule, and time against T."""
    level = df.groupby(["arena", "body"], sort=False)[["late_max_w", "late_max_u", "max_w_at_end"]]
    lines = [
        f"{len(df)} runs of {args.duration:g} s (N = 100; seeds 0–{args.seeds - 1}), "
        f"largest {es.measures.SMOOTH:g}-s trailing mean of the relative rates after "
        f"t = {args.duration / 2:g} s:",
        "",
        "| arena | body | ω: largest late rate [1/s] | u: largest late rate [1/s] | largest ω at T |",
        "| --- | --- | --- | --- | --- |",
    ]
    for (arena, body), g in level:
        lines.append(
            f"| {arena} | {body} | {g['late_max_w'].max():.4f} | {g['late_max_u'].max():.4f} "
            f"| {g['max_w_at_end'].median():.2f} (median) |"
        )
    rule_w, rule_u = MARGIN * df["late_max_w"].max(), MARGIN * df["late_max_u"].max()
    follows = (
        abs(rule_w - es.measures.TOL_W) <= 0.1 * es.measures.TOL_W
        and abs(rule_u - es.measures.TOL_U) <= 0.1 * es.measures.TOL_U
    )
    lines += [
        "",
        f"{MARGIN:g} × the largest: {rule_w:.4f}/s for ω and {rule_u:.4f}/s for u; the code's "
        f"tolerances are `TOL_W` = {es.measures.TOL_W:g}/s and `TOL_U` = {es.measures.TOL_U:g}/s"
        + (" (within 10 % of the rule)." if follows else " (**more than 10 % off the rule**)."),
        "",
        f"`convergence.time` of the same runs seen up to T (settled / runs, and the median "
        f"time of those settled; hold {es.measures.HOLD:g} s):",
        "",
        "| arena | body | "
        + " | ".join(f"T = {h:g} s" for h in HORIZONS if h <= args.duration)
        + " |",
        "| --- | --- | " + " | ".join("---" for h in HORIZONS if h <= args.duration) + " |",
    ]
    for (arena, body), g in df.groupby(["arena", "body"], sort=False):
        cells = []
        for h in HORIZONS:
            if h > args.duration:
                continue
            settled = g[f"settled_{h:g}"].astype(bool)
            times = g.loc[settled, f"time_{h:g}"].astype(float)
            cell = f"{int(settled.sum())}/{len(g)}"
            if len(times):
                cell += f", {times.median():g} s"
            cells.append(cell)
        lines.append(f"| {arena} | {body} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
