"""Long horizons: the trip rate against time, the stuck foragers, the lock-step check, the remedies.

Runs the shipped studies ``scenarios/long-horizon-study.toml`` (three arenas, two bodies,
T = 2000 s, 8 seeds) and ``scenarios/long-remedies-study.toml`` (paper-obstacle, point
bodies, one change at a time) through the package's sweep, with snapshots, and writes:

- ``docs/img/long-runs.png``: round trips per 100 s against time, median and IQR over seeds;
- ``docs/img/long-remedies.png``: the same for the remedies;
- the blocks ``long-study``, ``long-mechanism``, ``long-lockstep``, ``long-remedies`` and
  ``arrival-packet`` of ``docs/long-runs.md`` (and ``arrival-packet`` of ``docs/model.md``).

The lock-step check runs ``analysis/lockstep.py`` (an independent, vectorised lock-step
implementation without a radio) on the same arena and bodies for seeds 0 … 3.

    python analysis/long_runs.py [--docs] [--workers 2] [--runs runs/long]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from docblock import ROOT, add_output_options, doc, output_root, replace_block  # noqa: E402
from lockstep import simulate_lockstep  # noqa: E402
from stuck_foragers import groups, hearing, table  # noqa: E402
from study_runs import spread, sweep_shipped  # noqa: E402

import eventswarm as es

#: Window of the rates [s], the default of run.rate_window.
WINDOW = 100.0
#: Windows shown in the tables, by their start [s].
SHOWN = (0, 100, 200, 300, 400, 500, 900, 1400, 1900)
#: (scenario, body, seed, times) of the instrumented runs.
INSTRUMENTED = [
    ("paper-obstacle", "particle", 0, (400.0, 1200.0, 2000.0)),
    ("paper-obstacle", "particle", 1, (400.0, 1200.0, 2000.0)),
    ("paper-obstacle", "disc", 0, (1200.0, 2000.0)),
    ("paper-obstacle", "disc", 1, (1200.0, 2000.0)),
    ("paper-open", "particle", 0, (1200.0, 2000.0)),
    ("detour-wall", "particle", 0, (1200.0, 2000.0)),
]
LOCKSTEP_SEEDS = (0, 1, 2, 3)


def load(out: Path, study: str, workers: int) -> pd.DataFrame:
    """Sweep ``study`` into ``out``; one row per run, with its rates per window and its directory."""
    df = sweep_shipped(study, out, workers, snapshots=True)
    rows = []
    for r in df.to_dict("records"):
        d = out / r["run_dir"]
        trips = pd.read_parquet(d / "trips.parquet")
        horizon = float(r["duration"])
        ends, rates = es.trips.window_rates(trips.t, trips["from"], trips["to"], horizon, WINDOW)
        rows.append(
            {
                "scenario": r["scenario"],
                "body": r.get("motion.body", "particle"),
                "grid": r["grid"],
                "seed": int(r["seed"]),
                "dir": d,
                "ends": ends,
                "rates": 100.0 * rates,  # round trips per 100 s
                "stalled": float(r["foragers.stalled"]),
                "delay_400": delay_until(trips, int(r["n"]), 400.0),
                "delay_T": delay_until(trips, int(r["n"]), horizon),
                "wall": float(r["sim.wall_s"]),
            }
        )
    return pd.DataFrame(rows)


def delay_until(trips: pd.DataFrame, n: int, horizon: float) -> float:
    """navigation_delay.foragers over [t_conv, horizon] from the log up to ``horizon``."""
    log = trips[trips.t <= horizon]
    cols = (log.t, log.robot, log["from"], log["to"])
    tc = es.trips.t_conv(*cols)
    if tc is None:
        return math.nan
    k = es.trips.round_trips(log.t, log["from"], log["to"], tc, horizon)
    starts, ends = es.trips.forager_stints(*cols, n)
    d = es.trips.navigation_delay(
        n, tc, horizon, k, es.trips.forager_time(starts, ends, tc, horizon)
    )
    return math.nan if d["foragers"] is None else float(d["foragers"])


def rate_table(rows: pd.DataFrame, label: str) -> str:
    """Median [IQR] of the round trips per 100 s in the shown windows, per setting."""
    head = " | ".join(f"{a}–{a + 100:g}" for a in SHOWN)
    lines = [
        f"| {label} | {head} | peak | final / peak | stalled at T | delay at 400 s | delay at T |",
        "| --- | " + " | ".join("---" for _ in SHOWN) + " | --- | --- | --- | --- | --- |",
    ]
    for key, g in rows.groupby("key", sort=False):
        rates = np.stack(g.rates.to_numpy())
        ends = g.ends.iloc[0]
        cells = []
        for a in SHOWN:
            k = int(np.argmin(np.abs(ends - (a + WINDOW))))
            cells.append(spread(pd.Series(rates[:, k]), 0))
        peak = rates.max(axis=1)
        ratio = pd.Series(rates[:, -1] / np.where(peak > 0, peak, np.nan))
        lines.append(
            f"| {key} | {' | '.join(cells)} | {spread(pd.Series(peak), 0)} | {spread(ratio, 2)} | "
            f"{spread(g.stalled, 0)} | {spread(g.delay_400, 0)} | {spread(g.delay_T, 0)} |"
        )
    return "\n".join(lines)


def figure(rows: pd.DataFrame, panels: str, path: Path, title: str) -> None:
    """Round trips per 100 s against time: median line and IQR band per key, a panel per ``panels``."""
    names = list(dict.fromkeys(rows[panels]))
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        for key, g in rows[rows[panels] == name].groupby("key", sort=False):
            rates = np.stack(g.rates.to_numpy())
            mid = g.ends.iloc[0] - WINDOW / 2
            q1, med, q3 = np.percentile(rates, [25, 50, 75], axis=0)
            (line,) = ax.plot(mid, med, label=key.split(", ")[-1])
            ax.fill_between(mid, q1, q3, color=line.get_color(), alpha=0.25)
        ax.axvline(400.0, color="0.5", ls=":", lw=1)
        ax.set_title(name)
        ax.set_xlabel("time [s] (window centre)")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("round trips per 100 s")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def mechanism(rows: pd.DataFrame) -> str:
    """The stuck-forager table of the instrumented runs."""
    out = []
    for scenario, body, seed, times in INSTRUMENTED:
        hit = rows[(rows.scenario == scenario) & (rows.body == body) & (rows.seed == seed)]
        for t in times:
            out.extend(groups(hit.dir.iloc[0], t, WINDOW))
    return table(out)


def lockstep(scenario_file: str, overrides: tuple[str, ...]) -> list[dict[str, object]]:
    """Lock-step runs of paper-obstacle with point bodies, T = 2000 s: rates and the final swarm."""
    sc, _ = es.load_scenario(ROOT / "scenarios" / scenario_file, overrides)
    out = []
    for seed in LOCKSTEP_SEEDS:
        res = simulate_lockstep(sc, seed)
        legs = res.switch_times
        zeros = np.zeros(legs.size, dtype=int)
        ends, rates = es.trips.window_rates(
            legs, zeros + es.F1, zeros + es.F2, sc.run.duration, WINDOW
        )
        out.append({"seed": seed, "ends": ends, "rates": 100.0 * rates, "final": res.final})
    return out


def lockstep_table(runs: dict[str, list[dict[str, object]]], sc_file: str) -> str:
    """Rates per window of the lock-step runs, and what their foragers hear at T."""
    sc, _ = es.load_scenario(ROOT / "scenarios" / sc_file)
    goals = np.array([sc.target.center, sc.nest.center], dtype=float)
    head = " | ".join(f"{a}–{a + 100:g}" for a in SHOWN)
    lines = [
        f"| lock-step | seed | {head} | foragers at T | max ω^s̄ heard < 0.01 | F₂ share |",
        "| --- | --- | " + " | ".join("---" for _ in SHOWN) + " | --- | --- | --- |",
    ]
    for label, group in runs.items():
        for r in group:
            ends, rates, final = r["ends"], r["rates"], r["final"]
            cells = [f"{rates[int(np.argmin(np.abs(ends - (a + WINDOW))))]:.0f}" for a in SHOWN]
            state = final["state"]
            foragers = np.flatnonzero((state == es.F1) | (state == es.F2))
            heard = [
                hearing(final, int(f), sc.radio.range, sc.algorithm.w_min, goals) for f in foragers
            ]
            tiny = np.mean([h["w_max"] < 0.01 for h in heard]) if heard else math.nan
            f2 = np.mean(state[foragers] == es.F2) if foragers.size else math.nan
            lines.append(
                f"| {label} | {r['seed']} | {' | '.join(cells)} | {foragers.size} | {tiny:.2f} | {f2:.2f} |"
            )
    return "\n".join(lines)


def collapsed(rates: np.ndarray) -> bool:
    """The rule of ``faults.<i>.twin_collapsed``: the last window below a share of the peak."""
    return bool(rates[-1] < es.recovery.COLLAPSE_SHARE * rates.max())


def reading(
    long: pd.DataFrame, both: pd.DataFrame, runs: dict[str, list[dict[str, object]]]
) -> str:
    """How many runs of each setting lost their path (final window < half the peak)."""
    share = f"{es.recovery.COLLAPSE_SHARE:g}"
    out = [
        f"Runs whose last 100-s window is below {share} of their peak (the rule of `twin_collapsed`):",
        "",
    ]
    for title, frame in (("long study", long), ("remedies", both)):
        parts = []
        for key, g in frame.groupby("key", sort=False):
            k = sum(collapsed(r) for r in g.rates)
            parts.append(f"{key}: {k} of {len(g)}")
        out.append(f"- {title}: " + "; ".join(parts) + ".")
    parts = []
    for label, group in runs.items():
        k = sum(collapsed(r["rates"]) for r in group)
        parts.append(f"{label}: {k} of {len(group)}")
    out.append("- lock-step, paper-obstacle, point bodies: " + "; ".join(parts) + ".")
    walls = pd.concat([long.wall, both[both.key != "defaults"].wall])
    out += [
        "",
        f"The {len(walls)} runs of the two studies took {walls.sum() / 60:.1f} wall-clock minutes in all "
        "(`sim.wall_s`, on a shared 2-core machine).",
    ]
    return "\n".join(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", type=Path, default=Path("runs"), help="where the sweeps go [runs/]")
    add_output_options(p, "long_runs")
    args = p.parse_args()
    root = output_root(args)
    long = load(args.runs / "long-horizon", "long-horizon-study.toml", args.workers)
    long["key"] = long.scenario + ", " + long.body
    remedies = load(args.runs / "long-remedies", "long-remedies-study.toml", args.workers)
    figure(
        long,
        "scenario",
        root / "docs/img/long-runs.png",
        "round trips per 100 s, median and IQR over 8 seeds",
    )
    page = doc(root, "docs/long-runs.md")
    replace_block(page, "long-study", rate_table(long, "arena, body"))
    replace_block(page, "long-mechanism", mechanism(long))
    base = long[(long.scenario == "paper-obstacle") & (long.body == "particle")].copy()
    base["key"] = "defaults"
    variants = remedies.copy()
    variants["key"] = [label(d) for d in variants.dir]
    both = pd.concat([base, variants], ignore_index=True)
    both["panel"] = "paper-obstacle, point bodies"
    figure(
        both, "panel", root / "docs/img/long-remedies.png", "paper-obstacle, point bodies: remedies"
    )
    replace_block(page, "long-remedies", rate_table(both, "variant"))
    runs = {
        "defaults": lockstep(
            "paper-obstacle.toml", ('motion.body="particle"', "run.duration=2000")
        ),
        "w_min = 0.01": lockstep(
            "paper-obstacle.toml",
            ('motion.body="particle"', "run.duration=2000", "algorithm.w_min=0.01"),
        ),
    }
    replace_block(page, "long-lockstep", lockstep_table(runs, "paper-obstacle.toml"))
    replace_block(page, "long-reading", reading(long, both, runs))
    from arrival_packet import arrival_table

    text = arrival_table(both)
    replace_block(page, "arrival-packet", text)
    replace_block(doc(root, "docs/model.md"), "arrival-packet", text)


def label(d: Path) -> str:
    """The one change of a remedies run, from its directory name."""
    point = d.name.rsplit("_seed=", 1)[0]
    key, value = point.split("=", 1)
    return f"{key.split('.')[-1]} = {value}"


if __name__ == "__main__":
    main()
