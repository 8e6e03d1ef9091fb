"""The paper's figures from a sweep of scenarios/paper-study.toml.

Usage::

    eventswarm sweep scenarios/paper-study.toml --out runs/paper-study
    python analysis/paper_figures.py runs/paper-study --docs   # into the repository's docs/
    python analysis/paper_figures.py runs/paper-study          # into analysis-out/paper-figures/

Draws, from the sweep's results.parquet and its runs' timeseries.parquet:

- ``img/paper-navigation-delay.png``: navigation delay against N in both arenas, three series
  (random walk, self-guided with every agent counted, self-guided foragers only: mean and one
  standard deviation over seeds) and the lower bound 2L/v0;
- ``img/paper-entropy.png``: the normalised social entropy of the foragers against time, mean
  over seeds, for a few swarm sizes and the random-walk baseline;
- ``img/paper-state.png``: the swarm state at T of one run, simulated again from its
  config.toml and seed (its metrics are checked against the sweep's);

and ``data/paper-study.csv``, the means, spreads and counts per arena, policy and N. It writes
its tables and the comparisons with the paper into the ``paper-*`` blocks of docs/studies.md.
Without ``--docs``, all of it goes under ``--out-dir`` instead (``docblock.output_root``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402

import eventswarm as es  # noqa: E402

ARENAS = {"paper-open": "without obstacle", "paper-obstacle": "with the central obstacle"}
METRICS = [
    "navigation_delay.all",
    "navigation_delay.foragers",
    "t_conv",
    "beacons.final",
    "beacons.spurious",
    "entropy.final_normalised",
    "lower_bound.round_trip",
    "sim.wall_s",
]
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
            ax.fill_between(
                s["swarm.n"], mean - std, mean + std, color=colour, alpha=0.2, linewidth=0
            )
        bound = part["lower_bound.round_trip.mean"].iloc[0]
        ax.axhline(bound, color="black", ls="--", lw=1, label=f"lower bound 2L/v0 = {bound:.1f} s")
        ax.set_title(f"{arena}: {title}")
        ax.set_xlabel("swarm size N")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("navigation delay [s]")
    axes[0].legend(fontsize="small")
    fig.suptitle(
        "Navigation delay, mean ± 1 SD over seeds (runs with a round trip), T = 400 s",
        fontsize="medium",
    )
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
                runs = ok[
                    (ok["scenario"] == arena) & (ok["swarm.n"] == n) & (ok["policy"] == policy)
                ]
                if runs.empty:
                    continue
                series = (
                    pd.concat(
                        [
                            pd.read_parquet(
                                sweep / d / "timeseries.parquet",
                                columns=["t", "entropy_normalised"],
                            )
                            for d in runs["run_dir"]
                        ]
                    )
                    .groupby("t")["entropy_normalised"]
                    .mean()
                )
                ax.plot(series.index, series.values, ls, color=f"C{k}", label=f"N = {n}, {policy}")
                peak_t = float(series.idxmax())
                rows.append(
                    {
                        "scenario": arena,
                        "swarm.n": n,
                        "policy": policy,
                        "peak": series.max(),
                        "peak_t": peak_t,
                        "final": series.iloc[-1],
                        "runs": len(runs),
                    }
                )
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
    ok = table[
        (table["status"] == "ok")
        & (table["scenario"] == "paper-obstacle")
        & (table["policy"] == "self-guided")
    ]
    # N = 97 (or the nearest N in the sweep), its smallest seed.
    n = ok["swarm.n"].iloc[(ok["swarm.n"] - 97).abs().argsort(kind="stable")].iloc[0]
    row = ok[ok["swarm.n"] == n].sort_values("seed").iloc[0]
    run_dir = sweep / row["run_dir"]
    scenario, _ = es.load_scenario(run_dir / "config.toml")
    result = es.simulate(scenario, int(row["seed"]))
    recorded = json.loads((run_dir / "metrics.json").read_text())
    again = dict(result.metrics)
    for m in (recorded, again):
        m.pop("sim.wall_s")
    if again != recorded:
        raise SystemExit(f"{run_dir}: simulating it again did not give its metrics")
    es.plot_state(scenario, result.snapshots, -1, path)
    return str(row["run_dir"])


def _fmt(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1f}"


def _range(values: pd.Series, digits: int = 1) -> str:
    lo, hi = float(values.min()), float(values.max())
    return (
        f"{lo:.{digits}f}"
        if round(lo, digits) == round(hi, digits)
        else f"{lo:.{digits}f}–{hi:.{digits}f}"
    )


def runs_text(table: pd.DataFrame, sweep: Path) -> str:
    ok = table["status"] == "ok"
    with_trip = int(table.loc[ok, "t_conv"].notna().sum())
    size = sum(f.stat().st_size for f in (sweep / "runs").rglob("*") if f.is_file())
    trips = (
        "each with a round trip"
        if with_trip == len(table)
        else f"{with_trip} of them with a round trip"
    )
    done = f"All {len(table)} runs" if ok.all() else f"{int(ok.sum())} of the {len(table)} runs"
    return (
        f"{done} completed, {trips}; the runs' `sim.wall_s` add up to {table['sim.wall_s'].sum():.0f} s, "
        f"and the files of the run directories take {size / 1e6:.0f} MB."
    )


def delay_table(summary: pd.DataFrame) -> str:
    lines = [
        "| arena | N | random walk | self-guided, all | self-guided, foragers | lower bound |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for arena in ARENAS:
        part = summary[summary["scenario"] == arena]
        for n in sorted(part["swarm.n"].unique()):
            rw = part[(part["policy"] == "random-walk") & (part["swarm.n"] == n)].iloc[0]
            sg = part[(part["policy"] == "self-guided") & (part["swarm.n"] == n)].iloc[0]
            lines.append(
                f"| {arena} | {n} | {_fmt(rw['navigation_delay.all.mean'])} ({rw['navigation_delay.all.count']}) "
                f"| {_fmt(sg['navigation_delay.all.mean'])} ({sg['navigation_delay.all.count']}) "
                f"| {_fmt(sg['navigation_delay.foragers.mean'])} ({sg['navigation_delay.foragers.count']}) "
                f"| {_fmt(sg['lower_bound.round_trip.mean'])} |"
            )
    return "\n".join(lines)


def delay_claims(summary: pd.DataFrame) -> str:
    """The comparisons with the paper's Section V, worded from the numbers."""
    by = {}
    for arena in ARENAS:
        part = summary[summary["scenario"] == arena]
        by[arena] = (
            part[part["policy"] == "random-walk"].set_index("swarm.n").sort_index(),
            part[part["policy"] == "self-guided"].set_index("swarm.n").sort_index(),
        )
    (rw_o, sg_o), (_, sg_b) = by["paper-open"], by["paper-obstacle"]
    ratio = {
        a: rw["navigation_delay.all.mean"] / sg["navigation_delay.foragers.mean"]
        for a, (rw, sg) in by.items()
    }
    faster_everywhere = all((r > 1).all() for r in ratio.values())
    fo, fb = sg_o["navigation_delay.foragers.mean"], sg_b["navigation_delay.foragers.mean"]
    lines = [
        f"- **Self-guided foragers are far below random walk**: {ratio['paper-open'].min():.1f} to "
        f"{ratio['paper-open'].max():.1f} times faster without the obstacle and {ratio['paper-obstacle'].min():.1f} "
        f"to {ratio['paper-obstacle'].max():.1f} times with it, "
        f"{'at every N' if faster_everywhere else 'though not at every N'}. They stay well above the lower "
        f"bound, which the paper calls extremely conservative: {_range(fo, 0)} s against "
        f"{sg_o['lower_bound.round_trip.mean'].iloc[0]:.1f} s without the obstacle, and {_range(fb, 0)} s against "
        f"{sg_b['lower_bound.round_trip.mean'].iloc[0]:.1f} s with it."
    ]
    n0 = sg_o.index[0]
    parts = []
    for arena, (_rw, sg) in by.items():
        delay, sd = sg["navigation_delay.all.mean"], sg["navigation_delay.all.std"]
        best = int(delay.idxmin())
        after = delay[delay.index > best]
        where = "without the obstacle" if arena == "paper-open" else "with the obstacle"
        text = f"{where.capitalize()} the delay is lowest at N = {best} ({delay[best]:.1f} s)"
        if not after.empty:
            text += f" and is {_range(after, 0)} s for N > {best}"
        text += (
            f"; its SD goes from {sd.iloc[0]:.1f} s at N = {sd.index[0]} to {sd.iloc[-1]:.1f} s at "
            f"N = {sd.index[-1]}, lowest ({sd.min():.1f} s) at N = {int(sd.idxmin())}."
        )
        parts.append(text)
    rw_up = {
        a: int((rw["navigation_delay.all.mean"].diff().dropna() > 0).sum())
        for a, (rw, _) in by.items()
    }
    steps = len(rw_o) - 1
    rw_text = (
        "The random walk itself gets slower with every step in N in both arenas, which is also a sign of crowding."
        if all(v == steps for v in rw_up.values())
        else f"The random walk itself gets slower with N ({rw_up['paper-open']} of {steps} steps in N without the "
        f"obstacle, {rw_up['paper-obstacle']} with it), which is also a sign of crowding."
    )
    lines.append(
        f"- **Performance improves with N, then crowding sets in.** Counting every agent, the delay falls "
        f"steeply from N = {n0}, where a large part of the swarm is needed as beacons (about "
        f"{sg_o['beacons.final.mean'].iloc[0]:.0f} of {n0} robots are beacons at T without the obstacle, "
        f"{sg_b['beacons.final.mean'].iloc[0]:.0f} with it), and its spread over seeds shrinks at first. "
        + " ".join(parts)
        + f" The foragers' own delay is lowest at N = {int(fo.idxmin())} ({fo.min():.1f} s, open) and "
        f"N = {int(fb.idxmin())} ({fb.min():.1f} s, obstacle) and grows after that, to {fo.iloc[-1]:.1f} s and "
        f"{fb.iloc[-1]:.1f} s at N = {fo.index[-1]}. " + rw_text
    )
    return "\n".join(lines)


def entropy_table(entropy: pd.DataFrame) -> str:
    lines = [
        "| arena | N | policy | peak | at t [s] | at T |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in entropy.iterrows():
        lines.append(
            f"| {r['scenario']} | {r['swarm.n']} | {r['policy']} | {r['peak']:.2f} | {r['peak_t']:.0f} "
            f"| {r['final']:.2f} |"
        )
    return "\n".join(lines)


def entropy_claims(entropy: pd.DataFrame) -> str:
    sg = entropy[entropy["policy"] == "self-guided"].set_index(["scenario", "swarm.n"])
    rw = entropy[entropy["policy"] == "random-walk"]
    open_, obst = sg.loc["paper-open"], sg.loc["paper-obstacle"]
    ns = [n for n in open_.index if n in obst.index]
    higher = [n for n in ns if round(obst.loc[n, "final"], 2) > round(open_.loc[n, "final"], 2)]
    if len(higher) == len(ns):
        settle = (
            "As in the paper, the entropy settles higher with the obstacle than without it, at each of the "
            f"{len(ns)} sizes"
        )
    elif higher:
        settle = (
            "Unlike the paper, the entropy settles higher with the obstacle only at N = "
            + ", ".join(str(n) for n in higher)
        )
    else:
        settle = "Unlike the paper, the entropy does not settle higher with the obstacle at any of the sizes"
    finals = ", ".join(f"{obst.loc[n, 'final']:.2f}" for n in ns)
    finals_open = ", ".join(f"{open_.loc[n, 'final']:.2f}" for n in ns)
    later = obst["peak_t"].min() > open_["peak_t"].max()
    return (
        f"- **Entropy rises during exploration, then settles**: from a low value at t = 0 (every robot at the "
        f"nest), the self-guided swarm's entropy rises to {_range(sg['peak'], 2)} of random while it explores, "
        f"then settles to {_range(sg['final'], 2)} as the foragers gather on a few trajectories. The random walk "
        f"stays close to 1 (at T: {_range(rw['final'], 2)}). {settle} ({finals} against {finals_open}), and with "
        f"the obstacle it {'peaks later' if later else 'does not always peak later'} ({_range(obst['peak_t'], 0)} s against "
        f"{_range(open_['peak_t'], 0)} s)."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="directory of a sweep of scenarios/paper-study.toml")
    add_output_options(ap, "paper-figures")
    args = ap.parse_args()
    root = output_root(args)
    # img/ and data/ go under DOCS; the paper-* blocks into DOCS/studies.md.
    docs, markdown = root / "docs", doc(root, "docs/studies.md")
    table = pd.read_parquet(args.sweep / "results.parquet")

    summary = es.study_summary(table, ["scenario", "policy", "swarm.n"], METRICS)
    summary.to_csv(docs / "data" / "paper-study.csv", index=False, float_format="%.4g")
    navigation_delay_figure(summary, docs / "img" / "paper-navigation-delay.png")
    entropy = entropy_figure(table, args.sweep, docs / "img" / "paper-entropy.png")
    state_run = state_figure(table, args.sweep, docs / "img" / "paper-state.png")

    blocks = {
        "paper-runs": runs_text(table, args.sweep),
        "paper-delay": delay_table(summary),
        "paper-delay-claims": delay_claims(summary),
        "paper-entropy": entropy_table(entropy),
        "paper-entropy-claims": entropy_claims(entropy),
    }
    for name, text in blocks.items():
        print(f"\n{text}")
        replace_block(markdown, name, text)
    print(f"\nswarm state: {state_run} (simulated again: same metrics)")
    print(
        f"wrote {docs}/img/paper-navigation-delay.png, paper-entropy.png, paper-state.png, "
        f"data/paper-study.csv and the blocks {', '.join(blocks)} of {markdown}"
    )


if __name__ == "__main__":
    main()
