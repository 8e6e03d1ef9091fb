"""The weights in the goal regions against the fixed point of the linearised weight update.

Usage::

    python analysis/weights_fixed_point.py [--seeds 2] [--duration 1000] [--docs]

Runs ``paper-obstacle`` and ``paper-open`` (N = 100, Table I) for seeds 0 … seeds − 1 over
``duration`` seconds and compares, at every snapshot (10 s), the weights of the beacons in the
goal regions, ω^{F₁} of the beacons in 𝒮 and ω^{F₂} of those in 𝒯, with the prediction of
``eq:wupdate`` linearised there, Δ = r + λω: ω*(1 − e^{−t/T_c}), ω* = r/(1 − λ),
T_c = τ/(ρ(1 − λ)) (:mod:`eventswarm.model.equations`). Writes

- ``docs/img/weights-fixed-point.png``: the measured weights and the prediction against t;
- the block ``fixedpoint`` of ``docs/beacon-graph.md``: per run, ω*, T_c, the largest beacon
  weight over ω* (``weights.max_over_fixed_point``) at 400 s and at T, the median weight in
  the goal regions against the prediction, and ``convergence.time`` of the same run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402

import eventswarm as es

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("paper-obstacle", "paper-open")
#: Times at which the table reads the weights [s] (the paper's T, and the run's end).
T_PAPER = 400.0


def goal_weights(res: es.RunResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Snapshot times and, per snapshot, ω^{F₁} of the beacons in 𝒮 and ω^{F₂} of those in 𝒯.

    Returns the times, and two arrays of shape (S, 3): the median, smallest and largest
    weight of those beacons at each snapshot (NaN where there is none).
    """
    snap, sc = res.snapshots, res.scenario
    out = []
    for region, column in ((sc.nest, 0), (sc.target, 1)):
        centre = np.asarray(region.center, dtype=float)
        rows = []
        for pos, state, w in zip(snap["pos"], snap["state"], snap["weights"], strict=True):
            inside = (state == es.BEACON) & (np.hypot(*(pos - centre).T) <= region.radius)
            v = w[inside, column]
            rows.append([np.median(v), v.min(), v.max()] if v.size else [np.nan] * 3)
        out.append(np.asarray(rows))
    return snap["t"], out[0], out[1]


def largest_over_fixed_point(res: es.RunResult, t: float, w_star: float) -> float:
    """The largest ω of a beacon at the snapshot at ``t`` over ω* (``weights.max_over_fixed_point`` at t)."""
    snap = res.snapshots
    k = int(np.argmin(np.abs(snap["t"] - t)))
    beacons = snap["state"][k] == es.BEACON
    return float(snap["weights"][k][beacons].max()) / w_star if beacons.any() else float("nan")


def run_all(seeds: int, duration: float) -> list[tuple[str, int, es.RunResult]]:
    runs = []
    for name in SCENARIOS:
        sc, _ = es.load_scenario(ROOT / "scenarios" / f"{name}.toml", [f"run.duration={duration}"])
        for seed in range(seeds):
            print(f"{name} seed {seed} …", flush=True)
            runs.append((name, seed, es.simulate(sc, seed)))
    return runs


def table(runs: list[tuple[str, int, es.RunResult]], duration: float) -> str:
    lines = [
        "| run | ω* | T_c [s] | max ω/ω* at 400 s | at T | goal ω / prediction at 400 s | at T "
        "| convergence.time [s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, seed, res in runs:
        a, tau = res.scenario.algorithm, res.scenario.clock.tau
        w_star = es.equations.weight_fixed_point(a.r, a.lam)
        t_c = es.equations.weight_time_constant(a.rho, a.lam)
        assert w_star is not None and t_c is not None
        t_c *= tau
        t, nest, target = goal_weights(res)
        ratios = []
        for when in (T_PAPER, duration):
            k = int(np.argmin(np.abs(t - when)))
            goal = np.nanmean([nest[k, 0], target[k, 0]])
            ratios.append(goal / es.equations.weight_linear_response(t[k], w_star, t_c))
        snap = res.snapshots
        conv = es.measures.convergence(
            snap["t"], snap["state"] == es.BEACON, snap["weights"], snap["guides"]
        )
        settled = f"{conv.time:.0f}" if conv.settled else "not settled"
        lines.append(
            f"| {name}, seed {seed} | {w_star:g} | {t_c:g} | "
            f"{largest_over_fixed_point(res, T_PAPER, w_star):.2f} | "
            f"{res.metrics['weights.max_over_fixed_point']:.2f} | {ratios[0]:.2f} | "
            f"{ratios[1]:.2f} | {settled} |"
        )
    return "\n".join(lines)


def figure(runs: list[tuple[str, int, es.RunResult]], path: Path) -> None:
    fig, axes = plt.subplots(1, len(SCENARIOS), figsize=(12, 4.3), sharey=True)
    for ax, name in zip(np.atleast_1d(axes), SCENARIOS, strict=True):
        for seed, res in ((s, r) for n, s, r in runs if n == name):
            a, tau = res.scenario.algorithm, res.scenario.clock.tau
            w_star = es.equations.weight_fixed_point(a.r, a.lam)
            t_c = es.equations.weight_time_constant(a.rho, a.lam)
            assert w_star is not None and t_c is not None
            t, nest, target = goal_weights(res)
            for k, (label, series) in enumerate((("ω^F1 in S", nest), ("ω^F2 in T", target))):
                colour = f"C{2 * seed + k}"
                ax.plot(t, series[:, 0], color=colour, lw=1.3, label=f"seed {seed}: {label}")
                ax.fill_between(t, series[:, 1], series[:, 2], color=colour, alpha=0.15, lw=0)
        grid = np.linspace(0.0, t[-1], 200)
        ax.plot(
            grid,
            [es.equations.weight_linear_response(x, w_star, t_c * tau) for x in grid],
            "k--",
            lw=1.2,
            label="ω*(1 − e^(−t/T_c))",
        )
        ax.axhline(w_star, color="k", lw=0.6, ls=":")
        ax.axvline(T_PAPER, color="grey", lw=0.6, ls=":")
        ax.set_title(name)
        ax.set_xlabel("t [s]")
    np.atleast_1d(axes)[0].set_ylabel("weight of the beacons in the goal region (median, range)")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="seeds per scenario [2]")
    parser.add_argument("--duration", type=float, default=1000.0, help="T [s] [1000]")
    add_output_options(parser, "weights-fixed-point")
    args = parser.parse_args()
    root = output_root(args)
    runs = run_all(args.seeds, args.duration)
    figure(runs, root / "docs" / "img" / "weights-fixed-point.png")
    md = table(runs, args.duration)
    note = (
        f"`paper-obstacle` and `paper-open`, N = 100, Table I, T = {args.duration:g} s; goal ω: "
        "the mean of the median ω^F1 of the beacons in 𝒮 and the median ω^F2 of those in 𝒯, over "
        "the linear prediction ω*(1 − e^(−t/T_c)) at the same t; `python "
        "analysis/weights_fixed_point.py --docs`."
    )
    replace_block(doc(root, "docs/beacon-graph.md"), "fixedpoint", f"{note}\n\n{md}")
    print(md)


if __name__ == "__main__":
    main()
