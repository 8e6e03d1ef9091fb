"""The paper's figures from a sweep of scenarios/paper-study.toml.

Usage::

    eventswarm sweep scenarios/paper-study.toml --out runs/paper-study
    python analysis/paper_figures.py runs/paper-study [--docs docs]

Draws, from the sweep's results.parquet and its runs' timeseries.parquet:

- ``img/paper-navigation-delay.png``: navigation delay against N in both arenas, three series
  (random walk, self-guided with every agent counted, self-guided foragers only: mean and one
  standard deviation over seeds) and the lower bound 2L/v0;
- ``img/paper-entropy.png``: the normalised social entropy of the foragers against time, mean
  over seeds, for a few swarm sizes and the random-walk baseline;
- ``img/paper-state.png``: the swarm state at T of one run, simulated again from its
  config.toml and seed (its metrics are checked against the sweep's);

and ``data/paper-study.csv``, the means, spreads and counts per arena, policy and N. It prints
the comparisons that docs/studies.md quotes.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from eventswarm.plots import plot_state  # noqa: E402
from eventswarm.run import simulate  # noqa: E402
from eventswarm.scenario import load_scenario  # noqa: E402
from eventswarm.study_plots import summarise  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ARENAS = {"paper-open": "without obstacle", "paper-obstacle": "with the central obstacle"}
METRICS = ["navigation_delay.all", "navigation_delay.foragers", "t_conv", "beacons.final",
           "beacons.spurious", "entropy.final_normalised", "lower_bound.round_trip", "sim.wall_s"]
ENTROPY_N = (49, 97, 157)


def navigation_delay_figure(summary: pd.DataFrame, path: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (arena, title) in zip(axes, ARENAS.items(), strict=True):
        part = summary[summary["scenario"] == arena]
        series = [
            ("random-walk", "navigation_delay.all", "random walk", "tab:orange"),
            ("self-guided", "navigation_delay.all", "self-guided, all agents", "goldenrod"),
            ("self-guided", "navigation_delay.foragers", "self-guided, foragers only", "tab:blue"),
        ]
        for policy, metric, label, colour in series:
            s = part[part["policy"] == policy].sort_values("swarm.n")
            mean, std = s[f"{metric}.mean"], s[f"{metric}.std"].fillna(0.0)
            ax.plot(s["swarm.n"], mean, "o-", color=colour, label=label, ms=4)
            ax.fill_between(s["swarm.n"], mean - std, mean + std, color=colour, alpha=0.2, linewidth=0)
        bound = part["lower_bound.round_trip.mean"].iloc[0]
        ax.axhline(bound, color="black", ls="--", lw=1, label=f"lower bound 2L/v0 = {bound:.1f} s")
        ax.set_title(f"{arena}: {title}")
        ax.set_xlabel("swarm size N")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("navigation delay [s]")
    axes[0].legend(fontsize="small")
    fig.suptitle("Navigation delay, mean ± 1 SD over seeds (runs with a round trip), T = 400 s", fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def entropy_figure(table: pd.DataFrame, sweep: Path, path: Path) -> pd.DataFrame:
    ok = table[table["status"] == "ok"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.0), sharey=True)
    rows = []
    for ax, arena in zip(axes, ARENAS, strict=True):
        for k, n in enumerate(ENTROPY_N):
            for policy, ls in (("self-guided", "-"), ("random-walk", ":")):
                runs = ok[(ok["scenario"] == arena) & (ok["swarm.n"] == n) & (ok["policy"] == policy)]
                if runs.empty:
                    continue
                series = pd.concat(
                    [pd.read_parquet(sweep / d / "timeseries.parquet", columns=["t", "entropy_normalised"])
                     for d in runs["run_dir"]]
                ).groupby("t")["entropy_normalised"].mean()
                ax.plot(series.index, series.values, ls, color=f"C{k}", label=f"N = {n}, {policy}")
                peak_t = float(series.idxmax())
                rows.append({"scenario": arena, "swarm.n": n, "policy": policy, "peak": series.max(),
                             "peak_t": peak_t, "final": series.iloc[-1], "runs": len(runs)})
        ax.set_title(arena)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("social entropy of the foragers / random")
    axes[0].legend(fontsize="x-small", ncol=2)
    fig.suptitle("Normalised hierarchic social entropy, mean over seeds", fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return pd.DataFrame(rows)


def state_figure(table: pd.DataFrame, sweep: Path, path: Path) -> str:
    ok = table[(table["status"] == "ok") & (table["scenario"] == "paper-obstacle") & (table["policy"] == "self-guided")]
    # N = 97 (or the nearest N in the sweep), its smallest seed.
    n = ok["swarm.n"].iloc[(ok["swarm.n"] - 97).abs().argsort(kind="stable")].iloc[0]
    row = ok[ok["swarm.n"] == n].sort_values("seed").iloc[0]
    run_dir = sweep / row["run_dir"]
    scenario, _ = load_scenario(run_dir / "config.toml")
    result = simulate(scenario, int(row["seed"]))
    recorded = json.loads((run_dir / "metrics.json").read_text())
    again = dict(result.metrics)
    for m in (recorded, again):
        m.pop("sim.wall_s")
    if again != recorded:
        raise SystemExit(f"{run_dir}: simulating it again did not give its metrics")
    plot_state(scenario, result.snapshots, -1, path)
    return str(row["run_dir"])


def _fmt(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="directory of a sweep of scenarios/paper-study.toml")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs", help="where img/ and data/ go [docs]")
    args = ap.parse_args()
    table = pd.read_parquet(args.sweep / "results.parquet")
    (args.docs / "img").mkdir(parents=True, exist_ok=True)
    (args.docs / "data").mkdir(parents=True, exist_ok=True)

    summary = summarise(table, ["scenario", "policy", "swarm.n"], METRICS)
    summary.to_csv(args.docs / "data" / "paper-study.csv", index=False, float_format="%.4g")
    navigation_delay_figure(summary, args.docs / "img" / "paper-navigation-delay.png")
    entropy = entropy_figure(table, args.sweep, args.docs / "img" / "paper-entropy.png")
    state_run = state_figure(table, args.sweep, args.docs / "img" / "paper-state.png")

    ok = table["status"] == "ok"
    print(f"runs: {len(table)} ({int(ok.sum())} ok, {int((~ok).sum())} failed); seeds per point: {table['seed'].nunique()}")
    print(f"summed sim.wall_s: {table['sim.wall_s'].sum():.0f} s")
    print("\nnavigation delay [s], mean over the runs with a round trip (count):\n")
    print("| arena | N | random walk | self-guided, all | self-guided, foragers | lower bound |")
    print("| --- | --- | --- | --- | --- | --- |")
    for arena in ARENAS:
        part = summary[summary["scenario"] == arena]
        for n in sorted(part["swarm.n"].unique()):
            rw = part[(part["policy"] == "random-walk") & (part["swarm.n"] == n)].iloc[0]
            sg = part[(part["policy"] == "self-guided") & (part["swarm.n"] == n)].iloc[0]
            print(
                f"| {arena} | {n} | {_fmt(rw['navigation_delay.all.mean'])} ({rw['navigation_delay.all.count']}) "
                f"| {_fmt(sg['navigation_delay.all.mean'])} ({sg['navigation_delay.all.count']}) "
                f"| {_fmt(sg['navigation_delay.foragers.mean'])} ({sg['navigation_delay.foragers.count']}) "
                f"| {_fmt(sg['lower_bound.round_trip.mean'])} |"
            )
    print()
    for arena in ARENAS:
        part = summary[summary["scenario"] == arena]
        rw = part[part["policy"] == "random-walk"].set_index("swarm.n")
        sg = part[part["policy"] == "self-guided"].set_index("swarm.n")
        ratio = rw["navigation_delay.all.mean"] / sg["navigation_delay.foragers.mean"]
        spread = sg["navigation_delay.all.std"]
        print(
            f"{arena}: random walk / self-guided foragers {ratio.min():.1f}x to {ratio.max():.1f}x; "
            f"SD of the all-agents delay {spread.iloc[0]:.1f} s at N = {spread.index[0]}, "
            f"{spread.min():.1f} s at best (N = {spread.idxmin()}), {spread.iloc[-1]:.1f} s at N = {spread.index[-1]}; "
            f"beacons at T {sg['beacons.final.mean'].iloc[0]:.1f} (N = {sg.index[0]}) to "
            f"{sg['beacons.final.mean'].iloc[-1]:.1f} (N = {sg.index[-1]})"
        )
    print("\nnormalised social entropy (mean over seeds): peak, its time, value at T\n")
    print("| arena | N | policy | peak | at t [s] | at T |")
    print("| --- | --- | --- | --- | --- | --- |")
    for _, r in entropy.iterrows():
        print(f"| {r['scenario']} | {r['swarm.n']} | {r['policy']} | {r['peak']:.2f} | {r['peak_t']:.0f} | {r['final']:.2f} |")
    print(f"\nswarm state: {state_run} (simulated again: same metrics)")
    print(f"wrote {args.docs}/img/paper-navigation-delay.png, paper-entropy.png, paper-state.png, data/paper-study.csv")


if __name__ == "__main__":
    main()
