"""Run the extension and fault studies through the sweep and write their tables and figures into docs/.

Usage::

    python analysis/extensions_study.py [--workers W] [--out DIR] [--docs]

Runs ``scenarios/extensions-study.toml`` (with snapshots, for the beacon graph) and
``scenarios/faults-study.toml`` through :func:`eventswarm.studies.sweep.sweep` into
``DIR/extensions-study`` and ``DIR/faults-study`` (a run already there is not run again, so a
second call only redraws), reads each sweep's ``results.parquet`` and run directories, and writes
(with ``--docs``; otherwise the same files under ``--out-dir``, ``docblock.output_root``)

* ``docs/data/extensions-comparison.csv``, ``docs/data/faults.csv``: one row per run;
* ``docs/img/extensions-*.png``: beacons, navigation delay and encoded-path length ratio by
  variant, trip rate against time around each fault, recovery time against the share of
  beacons killed;
* the blocks ``comparison``, ``faults`` and ``findings`` of ``docs/extensions.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402

from eventswarm.graph.build import summary  # noqa: E402
from eventswarm.metrics.recovery import leg_times, rate_before, recovery_time  # noqa: E402
from eventswarm.studies.study import expand, load_study  # noqa: E402
from eventswarm.studies.sweep import local_executor, sweep  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "extensions.md"
IMG = ROOT / "docs" / "img"
DATA = ROOT / "docs" / "data"
#: Sliding window of the trip-rate curves [s] (the faults' default ``window``).
WINDOW = 30.0
#: Reach of the beacon graph whose encoded path is measured: the 2δ-graph, along which the
#: weights spread (docs/beacon-graph.md).
REACH = 2.0


def run_study(name: str, out: Path, workers: int, snapshots: bool) -> pd.DataFrame:
    """Sweep the shipped study ``name`` into ``out`` and return its runs that succeeded.

    The rows are those of ``results.parquet``, with ``legs`` (the times of the forager
    switches F₁ ↔ F₂, from ``trips.parquet``) added.
    """
    study = load_study(ROOT / "scenarios" / name)
    runs, _ = expand(study)
    bar: Any = None
    on_start: Callable[[int, int], None] | None = None
    progress: Callable[[str, str], None] | None = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        def on_start(total: int, todo: int) -> None:
            nonlocal bar
            bar = tqdm(total=todo, unit="run", desc=name)

        def progress(run_id: str, status: str) -> None:
            bar.update()

    summ = sweep(
        study,
        runs,
        out,
        executor=local_executor(workers),
        snapshots=snapshots,
        progress=progress,
        on_start=on_start,
    )
    if bar is not None:
        bar.close()
    df = pd.read_parquet(summ.table)
    failed = df[df.status != "ok"]
    if len(failed) or len(df) != len(runs):
        print(
            f"{name}: {len(failed)} failed runs, {len(runs) - len(df)} missing; they are left out",
            file=sys.stderr,
        )
    df = df[df.status == "ok"].reset_index(drop=True)
    legs = []
    for run_dir in df.run_dir:
        trips = pd.read_parquet(out / run_dir / "trips.parquet")
        legs.append(leg_times(trips.t, trips["from"], trips.to).tolist())
    df["legs"] = legs
    return df


def _spread(values: pd.Series, digits: int = 1) -> str:
    v = values.dropna()
    if v.empty:
        return "none"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    text = f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"
    return text if len(v) == len(values) else f"{text} ({len(v)}/{len(values)})"


def _variant(retire_after: float, move_gain: float) -> str:
    retire = retire_after < math.inf
    if not retire and move_gain == 0.0:
        return "static"
    parts = (["retire 60 s"] if retire else []) + ([f"move k = {move_gain:g}"] if move_gain else [])
    return " + ".join(parts)


def _fault_name(faults: list[dict[str, Any]]) -> str:
    if not faults:
        return "none (control)"
    f = faults[0]
    if f["kind"] == "kill-beacons":
        return f"kill {f['share']:g} of beacons"
    if f["kind"] == "failures":
        return f"failures {f['rate']:g}/s"
    if f["kind"] == "blackout":
        where = " (middle band)" if f.get("polygon") else ""
        return f"blackout {f['until'] - f['at']:g} s{where}"
    return "move target"


def _float(x: Any) -> float:
    return math.nan if x is None else float(x)


def comparison(df: pd.DataFrame, out: Path) -> tuple[pd.DataFrame, str]:
    """Rows of the comparison study (with the beacon graph at T of each run) and its markdown table."""
    rows = []
    for m in df.to_dict("records"):
        g = summary(out / m["run_dir"], reach=REACH)
        rows.append(
            {
                "scenario": m["scenario"],
                "variant": _variant(
                    float(m["extensions.retire_after"]), float(m["extensions.move_gain"])
                ),
                "seed": m["seed"],
                "beacons_final": m["beacons.final"],
                "beacons_retired": m["beacons.retired"],
                "moved_distance": m["beacons.moved_distance"],
                "round_trips": m["round_trips"],
                "delay_foragers": _float(m["navigation_delay.foragers"]),
                "delay_all": _float(m["navigation_delay.all"]),
                "lower_bound": _float(m["lower_bound.round_trip"]),
                "path_reaches_target": bool(g["path.reaches_target"]),
                "path_end": g["path.end"],
                "path_length_ratio": _float(g["path.length_ratio"]),
                "path_reaches_nest": bool(g["path.reaches_nest"]),
                "path_return_length_ratio": _float(g["path.return_length_ratio"]),
            }
        )
    cmp_df = pd.DataFrame(rows)
    lines = [
        "| arena | variant | beacons at T | forager delay [s] | delay, all [s] | retired | moved [m] | round trips "
        "| path 𝒮→𝒯 reaches 𝒯 | its length ratio | path 𝒯→𝒮 reaches 𝒮 | its length ratio |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    order = list(dict.fromkeys(cmp_df.variant))
    for (scenario, variant), g in sorted(
        cmp_df.groupby(["scenario", "variant"]), key=lambda kv: (kv[0][0], order.index(kv[0][1]))
    ):
        lines.append(
            f"| {scenario} | {variant} | {_spread(g.beacons_final, 0)} | {_spread(g.delay_foragers)} | "
            f"{_spread(g.delay_all)} | {_spread(g.beacons_retired, 0)} | {_spread(g.moved_distance)} | "
            f"{_spread(g.round_trips, 0)} | {int(g.path_reaches_target.sum())}/{len(g)} | "
            f"{_spread(g.path_length_ratio, 2)} | {int(g.path_reaches_nest.sum())}/{len(g)} | "
            f"{_spread(g.path_return_length_ratio, 2)} |"
        )
    return cmp_df, "\n".join(lines)


def faults_table(df: pd.DataFrame) -> tuple[pd.DataFrame, str, float]:
    """Rows of the fault study, its markdown table and the time of its faults."""
    faults = [json.loads(f) for f in df.faults]
    at = next(f[0]["at"] for f in faults if f)
    rows = []
    for r, fl in zip(df.to_dict("records"), faults, strict=True):
        if fl:
            rate, recovery = r["faults.0.rate_before"], r["faults.0.recovery_s"]
        else:
            # The control: the same measures at the faults' time, in runs without one.
            rate = rate_before(r["legs"], at, WINDOW)
            recovery = recovery_time(r["legs"], at, WINDOW, 0.8, rate, r["duration"])
        rows.append(
            {
                "fault": _fault_name(fl),
                "seed": r["seed"],
                "rate_before": _float(rate),
                "recovery_s": _float(recovery),
                "round_trips": r["round_trips"],
                "beacons_final": r["beacons.final"],
                "foragers_final": r["foragers.final"],
            }
        )
    fdf = pd.DataFrame(rows)
    lines = [
        "| fault at 200 s | trips/s before | recovery [s] | recovered | beacons at T | foragers at T | round trips |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for fault in dict.fromkeys(fdf.fault):
        g = fdf[fdf.fault == fault]
        rec = g.recovery_s
        lines.append(
            f"| {fault} | {_spread(g.rate_before, 2)} | {_spread(rec.dropna())} | "
            f"{int(rec.notna().sum())}/{len(g)} | {_spread(g.beacons_final, 0)} | {_spread(g.foragers_final, 0)} | "
            f"{_spread(g.round_trips, 0)} |"
        )
    return fdf, "\n".join(lines), at


def findings(cmp_df: pd.DataFrame, fdf: pd.DataFrame, at: float) -> str:
    """The paper's qualitative claims against the measured medians, as markdown."""
    out = ["### The paper's claims", ""]
    med = cmp_df.groupby(["scenario", "variant"]).median(numeric_only=True)
    n_seeds = cmp_df.seed.nunique()

    def paired(scenario: str, variant: str, col: str) -> int:
        a = cmp_df[(cmp_df.scenario == scenario) & (cmp_df.variant == "static")].set_index("seed")[
            col
        ]
        b = cmp_df[(cmp_df.scenario == scenario) & (cmp_df.variant == variant)].set_index("seed")[
            col
        ]
        return int((b < a).sum())

    for scenario in sorted(cmp_df.scenario.unique()):
        s, r = med.loc[(scenario, "static")], med.loc[(scenario, "retire 60 s")]
        m = med.loc[(scenario, "move k = 0.05")]
        gains = [v for v in med.loc[scenario].index if v.startswith("move k")]
        best = min(gains, key=lambda v: med.loc[(scenario, v), "delay_foragers"])
        b = med.loc[(scenario, best)]
        out.append(
            f"- **{scenario}.** Retirement: {r.beacons_final:.0f} beacons at T against {s.beacons_final:.0f} static "
            f"(fewer in {paired(scenario, 'retire 60 s', 'beacons_final')}/{n_seeds} seeds), forager delay "
            f"{r.delay_foragers:.1f} s against {s.delay_foragers:.1f} s (lower in "
            f"{paired(scenario, 'retire 60 s', 'delay_foragers')}/{n_seeds}). Moving beacons with the prototype's "
            f"gain: {m.beacons_final:.0f} beacons, forager delay {m.delay_foragers:.1f} s. Best gain of the grid "
            f"for the forager delay: {best}, {b.beacons_final:.0f} beacons and {b.delay_foragers:.1f} s (lower than "
            f"static in {paired(scenario, best, 'delay_foragers')}/{n_seeds} seeds). Variants with a lower "
            f"median forager delay than static: "
            f"{', '.join(v for v in med.loc[scenario].index if med.loc[(scenario, v), 'delay_foragers'] < s.delay_foragers) or 'none'}."
        )
        g = cmp_df[cmp_df.scenario == scenario]
        ratios = ", ".join(
            f"{v} {int(h.path_reaches_target.sum())}/{len(h)}"
            + (
                f" (ratio {h.path_length_ratio.median():.2f})"
                if h.path_reaches_target.any()
                else ""
            )
            for v, h in g.groupby("variant", sort=False)
        )
        out.append(f"  Encoded path 𝒮 → 𝒯 at T (2δ-graph) reaches 𝒯 in: {ratios}.")
        ends = ", ".join(f"{end} {n}" for end, n in g.path_end.value_counts().items())
        out.append(f"  Why the walks 𝒮 → 𝒯 stopped, over all variants: {ends}.")
    kill = fdf[fdf.fault.str.startswith("kill")]
    parts = []
    for fault in dict.fromkeys(kill.fault):
        g = kill[kill.fault == fault]
        parts.append(f"{fault.split()[1]}: {int(g.recovery_s.notna().sum())}/{len(g)}")
    out.append(
        f"- **Killed beacons** (share: seeds that recovered to 80 % of the trip rate): {', '.join(parts)}."
    )
    base = fdf[fdf.fault == "none (control)"]
    if not base.empty:
        lost = ", ".join(
            f"{f.split()[1]}: {kill[kill.fault == f].beacons_final.median():.0f} beacons and "
            f"{kill[kill.fault == f].foragers_final.median():.0f} foragers"
            for f in dict.fromkeys(kill.fault)
        )
        out.append(
            f"  Without a fault the swarm ends with {base.beacons_final.median():.0f} beacons and "
            f"{base.foragers_final.median():.0f} foragers; after the kill ({lost})."
        )
    for fault in dict.fromkeys(fdf.fault):
        if fault.startswith("kill"):
            continue
        g = fdf[fdf.fault == fault]
        rec = g.recovery_s.dropna().astype(float)
        when = f", median {rec.median():.1f} s" if len(rec) else ""
        if fault.startswith("none"):
            zero, made = int((rec == 0.0).sum()), rec[rec > 0.0]
            made_text = f" (median {made.median():.1f} s)" if len(made) else ""
            out.append(
                f"- **No fault** (the control: the same measures at {at:g} s in runs without a fault): no drop "
                f"in {zero}/{len(g)} seeds, a drop made up by T in {len(made)}/{len(g)}{made_text}, a drop not "
                f"made up by T in {len(g) - len(rec)}/{len(g)}."
            )
        elif fault == "move target":
            out.append(
                f"- **{fault}**: a first round trip to the new target in {len(rec)}/{len(g)} seeds{when}."
            )
        else:
            out.append(f"- **{fault}**: {len(rec)}/{len(g)} seeds recovered{when}.")
    return "\n".join(out)


def _rate_curve(legs: list[float], grid: np.ndarray) -> np.ndarray:
    t = np.asarray(legs)
    hi = np.searchsorted(t, grid, side="right")
    lo = np.searchsorted(t, grid - WINDOW, side="right")
    return (hi - lo) / 2.0 / WINDOW


def figures(cmp_df: pd.DataFrame, f_legs: list[list[float]], fdf: pd.DataFrame, at: float) -> None:
    """Write the three figures of docs/extensions.md."""
    IMG.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    variants = list(dict.fromkeys(cmp_df.variant))
    panels = (
        (axes[0], "beacons_final", "beacons at T"),
        (axes[1], "delay_foragers", "forager navigation delay [s]"),
        (axes[2], "path_length_ratio", "encoded path S→T: length ratio"),
    )
    for ax, col, label in panels:
        for k, scenario in enumerate(sorted(cmp_df.scenario.unique())):
            g = cmp_df[cmp_df.scenario == scenario]
            data = [g[g.variant == v][col].dropna().to_numpy() for v in variants]
            pos = np.arange(len(variants)) + (k - 0.5) * 0.35
            ax.boxplot(
                data,
                positions=pos,
                widths=0.3,
                patch_artist=True,
                boxprops={"facecolor": f"C{k}", "alpha": 0.6},
                medianprops={"color": "k"},
            )
            ax.plot([], [], color=f"C{k}", lw=6, alpha=0.6, label=scenario)
        ax.set_xticks(np.arange(len(variants)), variants, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(label)
        if col == "delay_foragers":
            ax.set_yscale("log")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(IMG / "extensions-comparison.png", dpi=110)
    plt.close(fig)

    grid = np.arange(0.0, 2.0 * at + 1e-9, 2.0)
    names = list(dict.fromkeys(fdf.fault))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, name in enumerate(names):
        curves = [
            _rate_curve(legs, grid)
            for legs, fault in zip(f_legs, fdf.fault, strict=True)
            if fault == name
        ]
        ax.plot(grid, np.mean(curves, axis=0), color=f"C{k}", label=name, lw=1.4)
    ax.axvline(at, color="k", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"round trips per second, {WINDOW:g} s window (mean over seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "extensions-trip-rate.png", dpi=110)
    plt.close(fig)

    kill = fdf[fdf.fault.str.startswith("kill")].copy()
    kill["share"] = kill.fault.str.split().str[1].astype(float)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for share, g in kill.groupby("share"):
        rec = g.recovery_s.dropna().astype(float)
        if not rec.empty:
            ax.scatter(np.full(len(rec), share), rec, color="C0", alpha=0.5)
            ax.plot([share], [rec.median()], "k_", ms=18)
        ax.annotate(f"{len(rec)}/{len(g)}", (share, -6), ha="center", fontsize=8)
    shares = sorted(kill.share.unique())
    ax.set_xticks(shares)
    ax.set_xlim(shares[0] - 0.1, shares[-1] + 0.1)
    ax.set_ylim(bottom=-8)
    ax.set_xlabel(f"share of beacons killed at {at:g} s (below: seeds recovered)")
    ax.set_ylabel("recovery time [s] (seeds that recovered)")
    fig.tight_layout()
    fig.savefig(IMG / "extensions-recovery.png", dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "runs", help="directory of the two sweep directories"
    )
    add_output_options(parser, "extensions-study")
    args = parser.parse_args()
    global DOC, IMG, DATA
    root = output_root(args)
    DOC, IMG, DATA = doc(root, "docs/extensions.md"), root / "docs" / "img", root / "docs" / "data"
    c_out, f_out = args.out / "extensions-study", args.out / "faults-study"
    c_df = run_study("extensions-study.toml", c_out, args.workers, snapshots=True)
    f_df = run_study("faults-study.toml", f_out, args.workers, snapshots=False)
    cmp_df, cmp_md = comparison(c_df, c_out)
    fdf, f_md, at = faults_table(f_df)
    DATA.mkdir(parents=True, exist_ok=True)
    cmp_df.to_csv(DATA / "extensions-comparison.csv", index=False)
    fdf.to_csv(DATA / "faults.csv", index=False)
    figures(cmp_df, list(f_df.legs), fdf, at)
    seeds = sorted(cmp_df.seed.unique())
    note = (
        f"Seeds {seeds[0]}–{seeds[-1]} ({len(seeds)} per row); median [25th, 75th percentile] over seeds; "
        "(k/n): only k of n seeds have a value."
    )
    replace_block(DOC, "comparison", f"{note}\n\n{cmp_md}")
    replace_block(DOC, "faults", f"{note}\n\n{f_md}")
    replace_block(DOC, "findings", findings(cmp_df, fdf, at))
    print(cmp_md)
    print(f_md)


if __name__ == "__main__":
    main()
