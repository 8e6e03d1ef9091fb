"""How the self-guided swarm degrades on a real channel: the robustness figure of docs/communication.md.

Usage::

    python analysis/robustness.py [--seeds 3] [--n 100]

Runs ``paper-obstacle`` (N robots, 400 s) on
- the ideal channel with independent loss ∈ {0, 0.1, 0.3, 0.5};
- a contended channel: collisions and half-duplex on, airtime from 1 ms to
  40 ms (collision rates from a few percent to over half);
with several seeds each, and plots the forager navigation delay and the
spurious beacons against the delivery ratio (delivered / in range). Writes
docs/img/robustness.png and docs/data/robustness.csv, and prints the table.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from eventswarm.run import simulate  # noqa: E402
from eventswarm.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
LOSSES = [0.0, 0.1, 0.3, 0.5]
AIRTIMES = [0.001, 0.003, 0.006, 0.012, 0.025, 0.04]


def one(args: tuple[str, float, int, int]) -> dict:
    family, value, n, seed = args
    overrides = [f"swarm.n={n}"]
    if family == "loss":
        overrides.append(f"radio.loss={value}")
    else:
        overrides += [f"radio.airtime={value}", "radio.collisions=true", "radio.half_duplex=true"]
    sc, _ = load_scenario(ROOT / "scenarios" / "paper-obstacle.toml", overrides)
    m = simulate(sc, seed).metrics
    rng = m["radio.in_range"]
    return {
        "family": family,
        "value": value,
        "seed": seed,
        "delivery_ratio": m["radio.delivered"] / rng,
        "collision_rate": m["radio.collided"] / rng,
        "loss_rate": m["radio.lost"] / rng,
        "half_duplex_rate": m["radio.half_duplex"] / rng,
        "navigation_delay_foragers": m["navigation_delay.foragers"],
        "navigation_delay_all": m["navigation_delay.all"],
        "t_conv": m["t_conv"],
        "beacons": m["beacons.final"],
        "spurious": m["beacons.spurious"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--n", type=int, default=100)
    args = ap.parse_args()
    jobs = [("loss", v, args.n, s) for v in LOSSES for s in range(args.seeds)]
    jobs += [("airtime", v, args.n, s) for v in AIRTIMES for s in range(args.seeds)]
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(one, jobs))
    df = pd.DataFrame(rows)
    (ROOT / "docs" / "data").mkdir(parents=True, exist_ok=True)
    df.to_csv(ROOT / "docs" / "data" / "robustness.csv", index=False)
    summary = df.groupby(["family", "value"]).mean(numeric_only=True).drop(columns="seed")
    with pd.option_context("display.width", 160, "display.precision", 3):
        print(summary)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for family, marker, label in (("loss", "o", "independent loss"), ("airtime", "s", "collisions (airtime)")):
        part = df[df.family == family]
        means = part.groupby("value").mean(numeric_only=True)
        axes[0].scatter(part.delivery_ratio, part.navigation_delay_foragers, marker=marker, alpha=0.35)
        axes[0].plot(means.delivery_ratio, means.navigation_delay_foragers, marker=marker, label=label)
        axes[1].scatter(part.delivery_ratio, part.spurious, marker=marker, alpha=0.35)
        axes[1].plot(means.delivery_ratio, means.spurious, marker=marker, label=label)
    axes[0].set_ylabel("navigation delay, foragers [s]")
    axes[1].set_ylabel("spurious beacons")
    for ax in axes:
        ax.set_xlabel("delivery ratio (delivered / in range)")
        ax.invert_xaxis()
        ax.legend()
    fig.suptitle(f"paper-obstacle, N = {args.n}, T = 400 s, {args.seeds} seeds per point")
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "img" / "robustness.png", dpi=110)
    print("wrote docs/img/robustness.png and docs/data/robustness.csv")


if __name__ == "__main__":
    main()
