"""Run the extension and fault studies through the sweep and write their tables and figures into docs/.

Usage::

    python analysis/extensions_study.py [--workers W] [--out DIR] [--faults-only] [--docs]

Runs ``scenarios/extensions-study.toml`` (with snapshots, for the beacon graph; not with
``--faults-only``, which reads its rows from ``docs/data/extensions-comparison.csv``) and
``scenarios/faults-study.toml`` through :func:`eventswarm.studies.sweep.sweep` into
``DIR/extensions-study`` and ``DIR/faults-study`` (a run already there is not run again, so a
second call only redraws), reads each sweep's ``results.parquet`` and run directories, and writes
(with ``--docs``; otherwise the same files under ``--out-dir``, ``docblock.output_root``)

* ``docs/data/extensions-comparison.csv``, ``docs/data/faults.csv``: one row per run;
* ``docs/img/extensions-*.png``: beacons, navigation delay and encoded-path length ratio by
  variant, trip rate against time around each fault, round trips lost against the twin and
  recovery time against the share of beacons killed;
* the blocks ``comparison``, ``faults`` and ``findings`` of ``docs/extensions.md``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402
from study_runs import spread, sweep_shipped  # noqa: E402

import eventswarm as es  # noqa: E402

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
    df = sweep_shipped(name, out, workers, snapshots)
    legs = []
    for run_dir in df.run_dir:
        trips = pd.read_parquet(out / run_dir / "trips.parquet")
        legs.append(es.recovery.leg_times(trips.t, trips["from"], trips.to).tolist())
    df["legs"] = legs
    return df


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
        g = es.graph_summary(out / m["run_dir"], reach=REACH)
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
            f"| {scenario} | {variant} | {spread(g.beacons_final, 0)} | {spread(g.delay_foragers)} | "
            f"{spread(g.delay_all)} | {spread(g.beacons_retired, 0)} | {spread(g.moved_distance)} | "
            f"{spread(g.round_trips, 0)} | {int(g.path_reaches_target.sum())}/{len(g)} | "
            f"{spread(g.path_length_ratio, 2)} | {int(g.path_reaches_nest.sum())}/{len(g)} | "
            f"{spread(g.path_return_length_ratio, 2)} |"
        )
    return cmp_df, "\n".join(lines)


def _censoredspread(values: pd.Series, bound: float, digits: int = 1) -> str:
    """Median [25th, 75th percentile] of recovery times, a censored one (NaN) counting as > ``bound``.

    A censored seed has not recovered by T: its time, if it ever comes, is longer than
    ``bound``, so it ranks above every seed that recovered. A quantile that falls on one
    is shown as ``> bound``.
    """
    v = np.sort(values.fillna(math.inf).to_numpy(dtype=float))
    if v.size == 0:
        return "none"
    q1, med, q3 = np.percentile(v, [25, 50, 75], method="inverted_cdf")

    def show(x: float) -> str:
        return f"> {bound:g}" if math.isinf(x) else f"{x:.{digits}f}"

    return f"{show(med)} [{show(q1)}, {show(q3)}]"


def faults_table(df: pd.DataFrame) -> tuple[pd.DataFrame, str, float, float]:
    """Rows of the fault study, its markdown table, the time of its faults and the censoring bound.

    A seed not recovered by T (``faults.0.recovered`` false) could only recover later than
    ``T − W − at`` after the fault: that is the bound its recovery time is shown above. A
    recovery is a return to the twin's level that lasts until T, tested on windows wholly after
    the fault (:func:`eventswarm.metrics.recovery.recovery_time`), so the least time is W.
    """
    faults = [json.loads(f) for f in df.faults]
    at = next(f[0]["at"] for f in faults if f)
    window = next(f[0].get("window", WINDOW) for f in faults if f)
    bound = float(df.duration.iloc[0]) - window - at
    rows = []
    for r, fl in zip(df.to_dict("records"), faults, strict=True):
        # The control has no fault: it is its own twin, with nothing to measure against.
        rows.append(
            {
                "fault": _fault_name(fl),
                "seed": r["seed"],
                "rate_before": _float(r.get("faults.0.rate_before")) if fl else math.nan,
                "deficit": _float(r.get("faults.0.deficit")) if fl else math.nan,
                "deficit_share": _float(r.get("faults.0.deficit_share")) if fl else math.nan,
                "recovered": bool(r["faults.0.recovered"]) if fl else None,
                "recovery_s": _float(r.get("faults.0.recovery_s")) if fl else math.nan,
                "level_share": _float(r.get("faults.0.level_share")) if fl else math.nan,
                "round_trips": r["round_trips"],
                "beacons_final": r["beacons.final"],
                "foragers_final": r["foragers.final"],
            }
        )
    fdf = pd.DataFrame(rows)
    lines = [
        "| fault at 200 s | trips/s before | round trips lost to it | share of the twin's lost | recovered "
        f"| recovery [s] (not recovered: > {bound:g}) | time level after at + W | beacons at T "
        "| foragers at T | round trips |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for fault in dict.fromkeys(fdf.fault):
        g = fdf[fdf.fault == fault]
        if fault.startswith("none"):
            measured = "– | – | – | – | –"
        else:
            measured = (
                f"{spread(g.deficit, 0)} | {spread(g.deficit_share, 2)} | "
                f"{int(g.recovered.sum())}/{len(g)} | {_censoredspread(g.recovery_s, bound)} | "
                f"{spread(g.level_share, 2) if g.level_share.notna().any() else '–'}"
            )
        lines.append(
            f"| {fault} | {spread(g.rate_before, 2) if not fault.startswith('none') else '–'} | "
            f"{measured} | {spread(g.beacons_final, 0)} | {spread(g.foragers_final, 0)} | "
            f"{spread(g.round_trips, 0)} |"
        )
    return fdf, "\n".join(lines), at, bound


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
        rec = g.recovery_s[g.recovered.astype(bool)]
        when = f", median {rec.median():.1f} s" if len(rec) else ""
        parts.append(
            f"{fault.split()[1]}: {100 * g.deficit_share.median():.0f} % lost, "
            f"{int(g.recovered.sum())}/{len(g)} recovered{when}, level "
            f"{100 * g.level_share.median():.0f} % of the time"
        )
    out.append(
        f"- **Killed beacons** (share killed: median share of the twin's round trips after {at:g} s "
        f"that the run did not make; seeds level with 80 % of the twin's trip rate from some time "
        f"on until T, for at least a window, counting only windows wholly after the fault, and "
        f"the median time of those; median share of the time after the first such window at "
        f"which the run was level): {', '.join(parts)}."
    )
    by_seed = kill.assign(share=kill.fault.str.split().str[1].astype(float)).pivot_table(
        index="seed", columns="share", values="deficit_share"
    )
    rising = int((by_seed.diff(axis=1).iloc[:, 1:] > 0).all(axis=1).sum())
    medians = by_seed.median()
    out.append(
        f"  The median share lost {'rises' if medians.is_monotonic_increasing else 'does not rise'} "
        f"with the share killed; seed by seed it rises in {rising}/{len(by_seed)} seeds."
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
        if fault.startswith(("kill", "none")):
            continue
        g = fdf[fdf.fault == fault]
        rec = g.recovery_s[g.recovered.astype(bool)]
        when = f", median {rec.median():.1f} s" if len(rec) else ""
        cost = f"{100 * g.deficit_share.median():.0f} % of the twin's round trips lost"
        if fault == "move target":
            out.append(
                f"- **{fault}**: a first round trip to the new target in {len(rec)}/{len(g)} seeds"
                f"{when}; {cost} (the twin keeps the old target)."
            )
        else:
            kept = f"; level {100 * g.level_share.median():.0f} % of the time after {at:g} s + W"
            out.append(f"- **{fault}**: {cost}; {len(rec)}/{len(g)} seeds recovered{when}{kept}.")
    return "\n".join(out)


def _rate_curve(legs: list[float], grid: np.ndarray) -> np.ndarray:
    t = np.asarray(legs)
    hi = np.searchsorted(t, grid, side="right")
    lo = np.searchsorted(t, grid - WINDOW, side="right")
    return (hi - lo) / 2.0 / WINDOW


def figures(
    cmp_df: pd.DataFrame | None,
    f_legs: list[list[float]],
    fdf: pd.DataFrame,
    at: float,
    bound: float,
) -> None:
    """Write the three figures of docs/extensions.md (the comparison's only with ``cmp_df``)."""
    IMG.mkdir(parents=True, exist_ok=True)
    if cmp_df is not None:
        _comparison_figure(cmp_df)
    _fault_figures(f_legs, fdf, at, bound)


def _comparison_figure(cmp_df: pd.DataFrame) -> None:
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


def _fault_figures(f_legs: list[list[float]], fdf: pd.DataFrame, at: float, bound: float) -> None:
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
    shares = sorted(kill.share.unique())
    fig, (ax_lost, ax_rec) = plt.subplots(1, 2, figsize=(10, 4))
    for share, g in kill.groupby("share"):
        lost = g.deficit_share.dropna().astype(float)
        ax_lost.scatter(np.full(len(lost), share), 100 * lost, color="C0", alpha=0.5)
        ax_lost.plot([share], [100 * lost.median()], "k_", ms=18)
        done = g[g.recovered.astype(bool)].recovery_s.astype(float)
        if not done.empty:
            ax_rec.scatter(np.full(len(done), share), done, color="C0", alpha=0.5)
        censored = len(g) - len(done)
        if censored:
            ax_rec.scatter([share], [bound], marker="^", color="C3", s=40)
            ax_rec.annotate(f"{censored}", (share + 0.04, bound), va="center", fontsize=8)
        ax_rec.annotate(f"{len(done)}/{len(g)}", (share, -12), ha="center", fontsize=8)
    for ax in (ax_lost, ax_rec):
        ax.set_xticks(shares)
        ax.set_xlim(shares[0] - 0.1, shares[-1] + 0.1)
        ax.set_xlabel(f"share of beacons killed at {at:g} s")
    ax_lost.set_ylabel("round trips lost, % of the twin's after the fault")
    # A run can do more round trips than its twin (a negative deficit): no clipping at 0.
    ax_lost.axhline(0.0, color="k", lw=0.6)
    ax_rec.set_ylim(-18, bound + 15)
    ax_rec.axhline(bound, color="C3", lw=0.8, ls=":")
    ax_rec.set_ylabel(f"recovery time [s] (▲: not recovered by T, > {bound:g} s)")
    ax_rec.set_xlabel(f"share of beacons killed at {at:g} s (below: seeds recovered)")
    fig.tight_layout()
    fig.savefig(IMG / "extensions-recovery.png", dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "runs", help="directory of the two sweep directories"
    )
    parser.add_argument(
        "--faults-only",
        action="store_true",
        help="run only the fault study; read the comparison from docs/data/extensions-comparison.csv "
        "(its runs do not depend on the fault measures) and leave its block as it is",
    )
    add_output_options(parser, "extensions-study")
    args = parser.parse_args()
    global DOC, IMG, DATA
    root = output_root(args)
    DOC, IMG, DATA = doc(root, "docs/extensions.md"), root / "docs" / "img", root / "docs" / "data"
    c_out, f_out = args.out / "extensions-study", args.out / "faults-study"
    if args.faults_only:
        cmp_df, cmp_md = pd.read_csv(ROOT / "docs" / "data" / "extensions-comparison.csv"), ""
    else:
        c_df = run_study("extensions-study.toml", c_out, args.workers, snapshots=True)
        cmp_df, cmp_md = comparison(c_df, c_out)
    f_df = run_study("faults-study.toml", f_out, args.workers, snapshots=False)
    fdf, f_md, at, bound = faults_table(f_df)
    DATA.mkdir(parents=True, exist_ok=True)
    if not args.faults_only:
        cmp_df.to_csv(DATA / "extensions-comparison.csv", index=False)
    fdf.to_csv(DATA / "faults.csv", index=False)
    figures(None if args.faults_only else cmp_df, list(f_df.legs), fdf, at, bound)

    def seed_note(seeds: list[int]) -> str:
        return (
            f"Seeds {seeds[0]}–{seeds[-1]} ({len(seeds)} per row); median [25th, 75th percentile] "
            "over seeds; (k/n): only k of n seeds have a value."
        )

    note = seed_note(sorted(cmp_df.seed.unique()))
    f_note = (
        f"{seed_note(sorted(fdf.seed.unique()))} Each fault run is measured against its twin, the "
        "same seed without the fault (the control row); a seed not recovered by T counts as "
        "recovering later than any that did."
    )
    if cmp_md:
        replace_block(DOC, "comparison", f"{note}\n\n{cmp_md}")
    replace_block(DOC, "faults", f"{f_note}\n\n{f_md}")
    replace_block(DOC, "findings", findings(cmp_df, fdf, at))
    print(cmp_md)
    print(f_md)


if __name__ == "__main__":
    main()
