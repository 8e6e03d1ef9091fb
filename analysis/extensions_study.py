"""Run the extension and fault studies and write their tables and figures into docs/.

Usage::

    python analysis/extensions_study.py [--seeds K] [--workers W] [--out runs/extensions]

Reads ``scenarios/extensions-study.toml`` and ``scenarios/faults-study.toml`` (the
study-file format of ``eventswarm sweep``: a ``[study]`` table with ``scenario``, ``seeds``,
``set`` and ``[[study.grid]]`` tables, each the product of its keys), runs every point and seed
through the public API, keeps each run's metrics and trip legs in ``--out`` (a run already
there is not run again), and writes

* ``docs/data/extensions-comparison.csv``, ``docs/data/faults.csv``: one row per run;
* ``docs/img/extensions-*.png``: beacons and navigation delay by variant, trip rate against
  time around each fault, recovery time against the share of beacons killed;
* the tables of ``docs/extensions.md`` between its ``<!-- name -->`` markers.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import itertools
import json
import math
import sys
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from eventswarm.recovery import leg_times, rate_before, recovery_time  # noqa: E402
from eventswarm.run import simulate  # noqa: E402
from eventswarm.scenario import scenario_from_dict  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "extensions.md"
IMG = ROOT / "docs" / "img"
DATA = ROOT / "docs" / "data"
#: Sliding window of the trip-rate curves [s] (the faults' default ``window``).
WINDOW = 30.0


def expand(study_file: Path, seeds: int | None) -> list[dict[str, Any]]:
    """Every (scenario, grid point, seed) of a study file, as plain data."""
    study = tomllib.loads(study_file.read_text(encoding="utf-8"))["study"]
    names = study["scenario"] if isinstance(study["scenario"], list) else [study["scenario"]]
    seed_list = list(range(study["seeds"])) if isinstance(study["seeds"], int) else list(study["seeds"])
    if seeds is not None:
        seed_list = seed_list[:seeds]
    jobs = []
    for name in names:
        base = tomllib.loads((study_file.parent / name).read_text(encoding="utf-8"))
        for grid in study["grid"]:
            keys = [k for k in grid if k != "label"]
            for values in itertools.product(*(grid[k] for k in keys)):
                point = dict(zip(keys, values, strict=True))
                data = copy.deepcopy(base)
                for key, value in {**study.get("set", {}), **point}.items():
                    *parents, leaf = key.split(".")
                    table = data
                    for part in parents:
                        table = table.setdefault(part, {})
                    table[leaf] = value
                for seed in seed_list:
                    jobs.append(
                        {"scenario": Path(name).stem, "grid": grid.get("label", ""), "point": point,
                         "seed": seed, "data": data}
                    )
    return jobs


def _key(job: dict[str, Any]) -> str:
    text = json.dumps([job["scenario"], job["point"], job["seed"], job["data"]], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Simulate one job; return its metrics and the times of its trip legs."""
    scenario, _ = scenario_from_dict(job["data"], name=job["scenario"])
    result = simulate(scenario, job["seed"])
    trips = result.trips
    legs = leg_times(trips.t, trips["from"], trips.to)
    metrics = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in result.metrics.items()}
    return {"metrics": metrics, "legs": legs.tolist()}


def run_all(jobs: list[dict[str, Any]], out: Path, workers: int) -> list[dict[str, Any]]:
    """Run the jobs not yet in ``out`` (in ``workers`` processes) and return every job's result."""
    out.mkdir(parents=True, exist_ok=True)
    todo = [j for j in jobs if not (out / f"{_key(j)}.json").exists()]
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="run")
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for job, res in zip(todo, pool.map(run_job, todo), strict=True):
            (out / f"{_key(job)}.json").write_text(json.dumps(res), encoding="utf-8")
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    return [json.loads((out / f"{_key(j)}.json").read_text(encoding="utf-8")) for j in jobs]


def _spread(values: pd.Series, digits: int = 1) -> str:
    v = values.dropna()
    if v.empty:
        return "none"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    text = f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"
    return text if len(v) == len(values) else f"{text} ({len(v)}/{len(values)})"


def _variant(point: dict[str, Any]) -> str:
    retire = point.get("extensions.retire_after", math.inf) < math.inf
    gain = point.get("extensions.move_gain", 0.0)
    if not retire and gain == 0.0:
        return "static"
    parts = (["retire 60 s"] if retire else []) + ([f"move k = {gain:g}"] if gain else [])
    return " + ".join(parts)


def _fault_name(point: dict[str, Any]) -> str:
    faults = point.get("faults", [])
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


def comparison(jobs: list[dict[str, Any]], results: list[dict[str, Any]]) -> tuple[pd.DataFrame, str]:
    """Rows of the comparison study and its markdown table."""
    rows = []
    for job, res in zip(jobs, results, strict=True):
        m = res["metrics"]
        rows.append({
            "scenario": job["scenario"], "variant": _variant(job["point"]), "seed": job["seed"],
            "beacons_final": m["beacons.final"], "beacons_retired": m["beacons.retired"],
            "moved_distance": m["beacons.moved_distance"], "round_trips": m["round_trips"],
            "delay_foragers": m["navigation_delay.foragers"], "delay_all": m["navigation_delay.all"],
            "lower_bound": m["lower_bound.round_trip"],
        })
    df = pd.DataFrame(rows)
    lines = [
        "| arena | variant | beacons at T | forager delay [s] | delay, all [s] | retired | moved [m] | round trips |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    order = list(dict.fromkeys(df.variant))
    for (scenario, variant), g in sorted(df.groupby(["scenario", "variant"]), key=lambda kv: (kv[0][0], order.index(kv[0][1]))):
        lines.append(
            f"| {scenario} | {variant} | {_spread(g.beacons_final, 0)} | {_spread(g.delay_foragers)} | "
            f"{_spread(g.delay_all)} | {_spread(g.beacons_retired, 0)} | {_spread(g.moved_distance)} | "
            f"{_spread(g.round_trips, 0)} |"
        )
    return df, "\n".join(lines)


def faults_table(jobs: list[dict[str, Any]], results: list[dict[str, Any]]) -> tuple[pd.DataFrame, str]:
    """Rows of the fault study and its markdown table."""
    rows = []
    at = next(j["point"]["faults"][0]["at"] for j in jobs if j["point"].get("faults"))
    for job, res in zip(jobs, results, strict=True):
        m = res["metrics"]
        rate, recovery = m.get("faults.0.rate_before"), m.get("faults.0.recovery_s")
        if not job["point"].get("faults"):
            # The control: the same measures at the faults' time, in runs without one.
            rate = rate_before(res["legs"], at, WINDOW)
            recovery = recovery_time(res["legs"], at, WINDOW, 0.8, rate, m["duration"])
        rows.append({
            "fault": _fault_name(job["point"]), "seed": job["seed"], "rate_before": rate,
            "recovery_s": recovery, "round_trips": m["round_trips"],
            "beacons_final": m["beacons.final"], "foragers_final": m["foragers.final"],
        })
    df = pd.DataFrame(rows)
    lines = [
        "| fault at 200 s | trips/s before | recovery [s] | recovered | beacons at T | foragers at T | round trips |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for fault in dict.fromkeys(df.fault):
        g = df[df.fault == fault]
        rec = g.recovery_s.astype(float)
        lines.append(
            f"| {fault} | {_spread(g.rate_before.astype(float), 2)} | {_spread(rec[rec.notna()]) if rec.notna().any() else 'none'} | "
            f"{int(rec.notna().sum())}/{len(g)} | {_spread(g.beacons_final, 0)} | {_spread(g.foragers_final, 0)} | "
            f"{_spread(g.round_trips, 0)} |"
        )
    return df, "\n".join(lines)


def findings(cmp_df: pd.DataFrame, fdf: pd.DataFrame, at: float) -> str:
    """The paper's qualitative claims against the measured medians, as markdown."""
    out = ["### The paper's claims", ""]
    med = cmp_df.groupby(["scenario", "variant"]).median(numeric_only=True)
    n_seeds = cmp_df.seed.nunique()

    def paired(scenario: str, variant: str, col: str) -> int:
        a = cmp_df[(cmp_df.scenario == scenario) & (cmp_df.variant == "static")].set_index("seed")[col]
        b = cmp_df[(cmp_df.scenario == scenario) & (cmp_df.variant == variant)].set_index("seed")[col]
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
    kill = fdf[fdf.fault.str.startswith("kill")]
    parts = []
    for fault in dict.fromkeys(kill.fault):
        g = kill[kill.fault == fault]
        parts.append(f"{fault.split()[1]}: {int(g.recovery_s.notna().sum())}/{len(g)}")
    out.append(f"- **Killed beacons** (share: seeds that recovered to 80 % of the trip rate): {', '.join(parts)}.")
    base = fdf[fdf.fault == "none (control)"]
    if not base.empty:
        lost = ", ".join(
            f"{f.split()[1]}: {kill[kill.fault == f].beacons_final.median():.0f} beacons and "
            f"{kill[kill.fault == f].foragers_final.median():.0f} foragers"
            for f in dict.fromkeys(kill.fault)
        )
        out.append(
            f"  Without a fault the swarm ends with {base.beacons_final.median():.0f} beacons and "
            f"{base.foragers_final.median():.0f} foragers; after the kill ({lost}). The beacon set is rebuilt, "
            "but out of the foragers, since the killed robots are gone: the trip rate, which grows with the "
            "number of foragers, stays lower."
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
            out.append(f"- **{fault}**: a first round trip to the new target in {len(rec)}/{len(g)} seeds{when}.")
        else:
            out.append(f"- **{fault}**: {len(rec)}/{len(g)} seeds recovered{when}.")
    return "\n".join(out)


def _rate_curve(legs: list[float], grid: np.ndarray) -> np.ndarray:
    t = np.asarray(legs)
    hi = np.searchsorted(t, grid, side="right")
    lo = np.searchsorted(t, grid - WINDOW, side="right")
    return (hi - lo) / 2.0 / WINDOW


def figures(cmp_df: pd.DataFrame, f_jobs: list[dict[str, Any]], f_results: list[dict[str, Any]], fdf: pd.DataFrame) -> None:
    """Write the three figures of docs/extensions.md."""
    IMG.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    variants = list(dict.fromkeys(cmp_df.variant))
    for ax, col, label in ((axes[0], "beacons_final", "beacons at T"), (axes[1], "delay_foragers", "forager navigation delay [s]")):
        for k, scenario in enumerate(sorted(cmp_df.scenario.unique())):
            g = cmp_df[cmp_df.scenario == scenario]
            data = [g[g.variant == v][col].dropna().to_numpy() for v in variants]
            pos = np.arange(len(variants)) + (k - 0.5) * 0.35
            ax.boxplot(data, positions=pos, widths=0.3, patch_artist=True,
                       boxprops={"facecolor": f"C{k}", "alpha": 0.6}, medianprops={"color": "k"})
            ax.plot([], [], color=f"C{k}", lw=6, alpha=0.6, label=scenario)
        ax.set_xticks(np.arange(len(variants)), variants, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(label)
        if col == "delay_foragers":
            ax.set_yscale("log")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(IMG / "extensions-comparison.png", dpi=110)
    plt.close(fig)

    grid = np.arange(0.0, 400.0 + 1e-9, 2.0)
    names = list(dict.fromkeys(_fault_name(j["point"]) for j in f_jobs))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, name in enumerate(names):
        curves = [_rate_curve(r["legs"], grid) for j, r in zip(f_jobs, f_results, strict=True) if _fault_name(j["point"]) == name]
        ax.plot(grid, np.mean(curves, axis=0), color=f"C{k}", label=name, lw=1.4)
    ax.axvline(200.0, color="k", ls=":", lw=1)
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
    ax.set_xlabel("share of beacons killed at 200 s (below: seeds recovered)")
    ax.set_ylabel("recovery time [s] (seeds that recovered)")
    fig.tight_layout()
    fig.savefig(IMG / "extensions-recovery.png", dpi=110)
    plt.close(fig)


def _write_tables(tables: dict[str, str]) -> None:
    text = DOC.read_text(encoding="utf-8")
    for name, body in tables.items():
        start, end = f"<!-- {name} -->", f"<!-- /{name} -->"
        head, rest = text.split(start)
        _, tail = rest.split(end)
        text = f"{head}{start}\n{body}\n{end}{tail}"
    DOC.write_text(text, encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=None, help="use only the first K seeds of each study")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "extensions")
    args = parser.parse_args()
    c_jobs = expand(ROOT / "scenarios" / "extensions-study.toml", args.seeds)
    f_jobs = expand(ROOT / "scenarios" / "faults-study.toml", args.seeds)
    results = run_all(c_jobs + f_jobs, args.out, args.workers)
    c_results, f_results = results[: len(c_jobs)], results[len(c_jobs) :]
    cmp_df, cmp_md = comparison(c_jobs, c_results)
    fdf, f_md = faults_table(f_jobs, f_results)
    DATA.mkdir(parents=True, exist_ok=True)
    cmp_df.to_csv(DATA / "extensions-comparison.csv", index=False)
    fdf.to_csv(DATA / "faults.csv", index=False)
    figures(cmp_df, f_jobs, f_results, fdf)
    seeds = sorted({j["seed"] for j in c_jobs})
    note = (f"Seeds {seeds[0]}–{seeds[-1]} ({len(seeds)} per row); median [25th, 75th percentile] over seeds; "
            "(k/n): only k of n seeds have a value.")
    _write_tables({"comparison": f"{note}\n\n{cmp_md}", "faults": f"{note}\n\n{f_md}", "findings": findings(cmp_df, fdf, f_jobs[-1]["point"]["faults"][0]["at"])})
    print(cmp_md)
    print(f_md)


if __name__ == "__main__":
    main()
