"""The figures, animation and seed table of docs/beacon-graph.md.

Usage::

    python analysis/beacon_graph_figures.py [--seeds 10] [--workers 2] [--runs DIR] [--docs]
    python analysis/beacon_graph_figures.py --seed0-figures --docs   # the seed-0 figures only

Sweeps ``scenarios/beacon-graph-study.toml`` into ``--runs`` (resumable, with
snapshots): ``paper-obstacle`` and ``paper-open`` (N = 100, T = 400 s) for seeds
0 … seeds − 1; runs one 2000-s ``paper-obstacle`` run and one with a snapshot every 2 s
(for the animation) into ``--runs``-extra (kept for the next call), and writes

- ``docs/img/beacon-graph-<scenario>.png``: the graph over the arena at three times;
- ``docs/img/beacon-graph-omega-hops.png``: ω against hop distance at T;
- ``docs/img/beacon-graph-convergence.png``: the relative rates of change of ω and u;
- ``docs/img/beacon-graph-paths.png``: the encoded paths against the shortest path;
- ``docs/img/beacon-graph-evolution.png``: beacons, components and coverage over time;
- ``docs/img/paper-obstacle-run.gif``: the animation linked from the README;
- ``docs/data/beacon-graph-seeds.csv``: the analyses of every seed at T,

and rewrites the seed table of ``docs/beacon-graph.md`` (between its markers).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from docblock import add_output_options, doc, output_root, replace_block
from study_runs import sweep_shipped

import eventswarm as es

Region = Literal["nest", "target"]
ROOT = Path(__file__).resolve().parent.parent
IMG, DATA = ROOT / "docs" / "img", ROOT / "docs" / "data"
STUDY = "beacon-graph-study.toml"
SCENARIOS = ("paper-obstacle", "paper-open")
TIMES = (50.0, 150.0, 400.0)
#: The runs outside the study: paper-obstacle, seed 0, one change each.
EXTRA = {"long": "run.duration=2000", "dense": "run.snapshot_every=2"}
#: The weights in mathtext: a literal "ω^F1" is not what a reader should see.
W1, W2 = r"$\omega^{F_1}$", r"$\omega^{F_2}$"


def study_runs(runs: Path, seeds: int, workers: int) -> dict[str, list[str]]:
    """Sweep the study into ``runs``; return each scenario's run directories, by seed."""
    df = sweep_shipped(STUDY, runs, workers, snapshots=True, seeds=seeds)
    return {
        name: [str(runs / d) for d in g.sort_values("seed")["run_dir"]]
        for name, g in df.groupby("scenario", sort=False)
    }


def extra_run(runs: Path, which: str) -> str:
    """The run directory of the extra run ``which`` beside ``runs`` (kept), simulated if missing."""
    out = runs.with_name(f"{runs.name}-extra") / f"paper-obstacle-seed0-{which}"
    try:
        es.read_run(out)
    except ValueError:  # not there yet, or incomplete: run it
        sc, _ = es.load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", [EXTRA[which]])
        es.write_run(es.simulate(sc, 0), out, picture=False)
    return str(out)


def seed_rows(paths: list[str]) -> pd.DataFrame:
    rows = []
    for path in paths:
        run = es.load_run(path)
        row = {"scenario": run.scenario.name, "seed": run.seed}
        for reach in (1.0, 2.0):
            s = es.graph_summary(run, reach=reach)
            tag = "" if reach == 1.0 else "_2delta"
            row.update(
                {
                    f"{k}{tag}": s[k]
                    for k in (
                        "components",
                        "gradient.spearman_f1",
                        "gradient.spearman_f2",
                        "gradient.falling_share_f1",
                        "gradient.falling_share_f2",
                    )
                }
            )
        row.update(
            {
                k: s[k]
                for k in (
                    "beacons",
                    "coverage",
                    "path.reaches_target",
                    "path.end",
                    "path.length_ratio",
                    "path.reaches_nest",
                    "path.return_end",
                    "path.return_length_ratio",
                    "convergence.time",
                )
            }
        )
        # The gradient had the edges through obstacles been kept (as before they were left out).
        through = es.beacon_graph(run, reach=2.0, blocked=True)
        row["edges_blocked_2delta"] = through.graph["blocked_edges"]
        for a, b in through.edges():
            through.edges[a, b]["kind"] = "clear"
        kept = es.measures.gradient(through)
        row["gradient.spearman_f1_2delta_through"] = kept["spearman_f1"]
        row["gradient.spearman_f2_2delta_through"] = kept["spearman_f2"]
        # Where a failed walk stopped: how far from a wall or the obstacle.
        arena = es.Arena.from_scenario(run.scenario)
        g = es.beacon_graph(run)
        ends: tuple[tuple[Region, str], ...] = (
            ("nest", "path.end_clearance"),
            ("target", "path.return_end_clearance"),
        )
        for start, col in ends:
            walk = es.measures.encoded_path(g, arena, start)
            row[col] = None if walk.reached else float(arena.clearance(walk.points[-1:])[0])
        rows.append(row)
    return pd.DataFrame(rows)


def blocked_text(df: pd.DataFrame) -> str:
    """How much leaving out the edges through obstacles moves the 2δ gradient, per scenario."""
    parts = []
    for name, g in df.groupby("scenario", sort=False):
        n = int(g["edges_blocked_2delta"].sum())
        if n == 0:
            parts.append(f"{name}: no pair of beacons within 2δ across an obstacle")
            continue
        parts.append(
            f"{name}: {n} pairs within 2δ across the obstacle over {len(g)} seeds, left out; with them "
            f"kept, the median Spearman ω^F1 ~ hops would be "
            f"{g['gradient.spearman_f1_2delta_through'].median():.3f} instead of "
            f"{g['gradient.spearman_f1_2delta'].median():.3f}, ω^F2 "
            f"{g['gradient.spearman_f2_2delta_through'].median():.3f} instead of "
            f"{g['gradient.spearman_f2_2delta'].median():.3f}"
        )
    return "\n\nEdges through obstacles: " + "; ".join(parts) + "."


def _median(x: pd.Series) -> str:
    x = x.dropna()
    return f"{x.median():.2f}" if len(x) else "n/a"


def seed_table(df: pd.DataFrame) -> str:
    lines = [
        "| scenario | seeds | beacons | components (δ / 2δ) | Spearman ω^F1 ~ hops from 𝒮 (δ / 2δ) | Spearman ω^F2 ~ hops from 𝒯 (δ / 2δ) "
        "| falling share F1 / F2 (2δ) | path 𝒮→𝒯 reaches 𝒯 | its length ratio | path 𝒯→𝒮 reaches 𝒮 "
        "| its length ratio | convergence.time |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, g in df.groupby("scenario", sort=False):
        conv = g["convergence.time"].dropna()
        conv_txt = (
            f"{conv.median():.0f} s ({len(conv)} of {len(g)} settled)"
            if len(conv)
            else f"none of {len(g)} settled"
        )
        lines.append(
            f"| {name} | {len(g)} | {g['beacons'].median():g} "
            f"| {g['components'].median():g} / {g['components_2delta'].median():g} "
            f"| {_median(g['gradient.spearman_f1'])} / {_median(g['gradient.spearman_f1_2delta'])} "
            f"| {_median(g['gradient.spearman_f2'])} / {_median(g['gradient.spearman_f2_2delta'])} "
            f"| {_median(g['gradient.falling_share_f1_2delta'])} / {_median(g['gradient.falling_share_f2_2delta'])} "
            f"| {int(g['path.reaches_target'].sum())} of {len(g)} | {_median(g['path.length_ratio'])} "
            f"| {int(g['path.reaches_nest'].sum())} of {len(g)} | {_median(g['path.return_length_ratio'])} "
            f"| {conv_txt} |"
        )
    lines.append("")
    for column, what in (("path.end", "𝒮 → 𝒯"), ("path.return_end", "𝒯 → 𝒮")):
        ends = df.groupby("scenario", sort=False)[column].value_counts().unstack(fill_value=0)
        lines.append(
            f"Why the {what} walks stopped: "
            + "; ".join(
                f"{name}: " + ", ".join(f"{k} {v}" for k, v in row.items() if v)
                for name, row in ends.iterrows()
            )
            + "."
        )
    failed = pd.concat([df["path.end_clearance"], df["path.return_end_clearance"]]).dropna()
    if len(failed):
        lines.append(
            f"{int((failed < 0.05).sum())} of the {len(failed)} walks that failed stopped within 5 cm of a "
            "wall or the obstacle."
        )
    lines.append(
        "Medians over the seeds; a length ratio only over the paths that arrived, a convergence "
        "time only over the runs that settled."
    )
    return "\n".join(lines)


def graph_panels(path: str, out: Path) -> None:
    run = es.load_run(path)
    sc = run.scenario
    fig, axes = plt.subplots(1, len(TIMES), figsize=(15.0, 4.6))
    top = max(es.beacon_graph(run, t).graph["t"] for t in TIMES)
    vmax = max((d["w1"] for _, d in es.beacon_graph(run, top).nodes(data=True)), default=1.0)
    for ax, t in zip(axes, TIMES, strict=True):
        g = es.beacon_graph(run, t, reach=2.0)
        dots = es.draw_beacon_graph(ax, g, sc, "w1", vmax=vmax)
        ax.set_title(
            f"t = {t:g} s: {g.number_of_nodes()} beacons, {g.number_of_edges()} edges", fontsize=10
        )
    fig.colorbar(dots, ax=axes, shrink=0.85, label=W1)
    fig.suptitle(f"{sc.name} (seed {run.seed}): the beacon graph (edges ≤ 2δ), coloured by {W1}")
    fig.savefig(out, dpi=90, bbox_inches="tight")
    plt.close(fig)


def omega_hops(paths: dict[str, str], out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2), sharey=True)
    panels: tuple[tuple[Region, str, str], ...] = (
        ("nest", "w1", rf"{W1} against hops from $\mathcal{{S}}$"),
        ("target", "w2", rf"{W2} against hops from $\mathcal{{T}}$"),
    )
    for ax, (region, key, label) in zip(axes, panels, strict=True):
        for (name, path), marker in zip(paths.items(), ("o", "s"), strict=True):
            g = es.beacon_graph(path, reach=2.0)
            hops = es.measures.hop_distances(g, region)
            h = np.array(sorted(hops.values()), dtype=float)
            nodes = sorted(hops, key=lambda n: hops[n])
            w = np.array([g.nodes[n][key] for n in nodes])
            rho = es.measures.spearman_gradient(g, region)
            ax.scatter(
                h + (0.1 if marker == "s" else -0.1),
                np.maximum(w, 1e-7),
                marker=marker,
                s=18,
                alpha=0.7,
                label=f"{name} (Spearman {rho:.2f})",
            )
        ax.set_yscale("log")
        ax.set_xlabel("hop distance in the 2δ graph")
        ax.set_title(label)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("weight at T = 400 s (0 drawn at 1e-7)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def convergence_curves(paths: dict[str, str], out: Path) -> tuple[float, float]:
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.0), sharex=True)
    long_level = (float("nan"), float("nan"))
    for name, path in paths.items():
        run = es.load_run(path)
        s = run.snapshots
        conv = es.measures.convergence(s["t"], s["state"] == es.BEACON, s["weights"], s["guides"])
        label = f"{name}, seed {run.seed}" + (
            f", settled at {conv.time:g} s" if conv.settled else ", not settled by T"
        )
        # The long run repeats the first 400 s of seed 0: drawn under it, thinner.
        long = run.scenario.run.duration > 1000
        style = {"lw": 0.8, "zorder": 1, "alpha": 0.8} if long else {"lw": 1.4, "zorder": 2}
        # The tolerances apply to the trailing means, which are what is drawn.
        axes[0].plot(conv.t, conv.smooth_w, label=label, **style)
        axes[1].plot(conv.t, conv.smooth_u, label=label, **style)
        if long:
            late = conv.t > 1000.0
            long_level = (
                float(np.nanmedian(conv.smooth_w[late])),
                float(np.nanmedian(conv.smooth_u[late])),
            )
    for ax, tol, what in ((axes[0], es.measures.TOL_W, "ω"), (axes[1], es.measures.TOL_U, "u")):
        ax.axhline(tol, color="black", ls="--", lw=1.0, label=f"tolerance {tol:g}/s")
        ax.set_yscale("log")
        ax.set_xscale("log")
        ax.set_xlabel("t [s]")
        ax.set_title(
            f"largest relative change of {what} per second, {es.measures.SMOOTH:g}-s mean",
            fontsize=10,
        )
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return long_level


def evolution_figure(paths: dict[str, str], out: Path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 3.6))
    for name, path in paths.items():
        run = es.load_run(path)
        arena = es.Arena.from_scenario(run.scenario)
        near = es.measures.evolution(es.graph_history(run), arena)
        far = es.measures.evolution(es.graph_history(run, reach=2.0), arena)
        (line,) = axes[0].plot(near["t"], near["beacons"], label=name)
        axes[1].plot(
            near["t"], near["components"], color=line.get_color(), label=f"{name}, edges ≤ δ"
        )
        axes[1].plot(
            far["t"],
            far["components"],
            color=line.get_color(),
            ls="--",
            label=f"{name}, edges ≤ 2δ",
        )
        axes[2].plot(near["t"], 100.0 * near["coverage"], color=line.get_color(), label=name)
    for ax, what in zip(
        axes,
        ("beacons", "connected components", "free space within δ of a beacon [%]"),
        strict=True,
    ):
        ax.set_xlabel("t [s]")
        ax.set_title(what, fontsize=10)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def path_figure(paths: dict[str, str], out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.8))
    for ax, path in zip(axes, paths.values(), strict=True):
        run = es.load_run(path)
        arena = es.Arena.from_scenario(run.scenario)
        g = es.beacon_graph(run, reach=2.0)
        walks = [
            (es.measures.encoded_path(g, arena, "nest"), "tab:blue", "S→T"),
            (es.measures.encoded_path(g, arena, "target"), "tab:orange", "T→S"),
        ]
        es.draw_beacon_graph(ax, g, run.scenario, "w2", walks, arena.shortest_path()[1])
        ratios = ", ".join(
            f"{lab} {w.length_ratio:.2f}" if w.reached else f"{lab} {w.end}" for w, _, lab in walks
        )
        ax.set_title(f"{run.scenario.name}, T = 400 s: length / L = {ratios}", fontsize=10)
        ax.legend(
            loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8, frameon=False
        )
    fig.suptitle(
        f"Encoded paths (noise-free guidance, coloured by {W2}) against the shortest path (dotted)"
    )
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def seed0_figures(first: dict[str, str]) -> None:
    """Draw the figures of the seed-0 run of each scenario (``first``: name to run directory)."""
    for name, path in first.items():
        graph_panels(path, IMG / f"beacon-graph-{name}.png")
    omega_hops(first, IMG / "beacon-graph-omega-hops.png")
    path_figure(first, IMG / "beacon-graph-paths.png")
    evolution_figure(first, IMG / "beacon-graph-evolution.png")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--runs",
        type=Path,
        default=None,
        help="the study directory, resumed if it exists [runs/beacon-graph-study, or "
        "runs/beacon-graph-seed0 with --seed0-figures]",
    )
    ap.add_argument(
        "--seed0-figures",
        action="store_true",
        help="Only the figures drawn from seed 0 (the graph panels, ω against hops, the paths, "
        "the evolution): two runs, not the seed table, the long run or the animation.",
    )
    add_output_options(ap, "beacon-graph-figures")
    args = ap.parse_args()
    global IMG, DATA
    out = output_root(args)
    IMG, DATA = out / "docs" / "img", out / "docs" / "data"
    if args.seed0_figures:
        by_name = study_runs(args.runs or Path("runs/beacon-graph-seed0"), 1, args.workers)
        seed0_figures({name: dirs[0] for name, dirs in by_name.items()})
        return
    runs = args.runs or Path("runs/beacon-graph-study")
    by_name = study_runs(runs, args.seeds, args.workers)
    long_run, dense = extra_run(runs, "long"), extra_run(runs, "dense")
    first = {name: dirs[0] for name, dirs in by_name.items()}

    df = seed_rows([d for name in SCENARIOS for d in by_name[name]])
    DATA.mkdir(exist_ok=True)
    df.to_csv(DATA / "beacon-graph-seeds.csv", index=False)
    seed0_figures(first)
    level = convergence_curves(
        {**first, "paper-obstacle, 2000 s": long_run}, IMG / "beacon-graph-convergence.png"
    )
    es.animate_run(
        es.load_run(dense), IMG / "paper-obstacle-run.gif", edges=True, fps=10.0, dpi=64.0
    )

    table = seed_table(df)
    table += (
        f"\n\nIn the 2000-s run, the median {es.measures.SMOOTH:g}-s trailing means of the relative rates "
        f"of change after t = 1000 s are {level[0]:.4f}/s for ω (tolerance {es.measures.TOL_W:g}/s) and "
        f"{level[1]:.4f}/s for u (tolerance {es.measures.TOL_U:g}/s)." + blocked_text(df)
    )
    replace_block(doc(out, "docs/beacon-graph.md"), "seeds", table)
    print(table)


if __name__ == "__main__":
    main()
