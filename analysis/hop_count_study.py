"""The hop-count gradient swarm against the self-guided one under loss and collisions (docs/controllers.md).

Usage::

    python analysis/hop_count_study.py [--out runs/hop-count-study] [--workers 2] [--docs]

Sweeps ``scenarios/hop-count-study.toml`` into ``--out`` (resumable: runs already there are
not run again): ``paper-obstacle`` with N = 157, T = 400 s, Bernoulli loss 0 to 0.4, with no
airtime and with 10 ms per packet (collisions and half-duplex on), under the compiled
``self-guided`` policy and the example ``HopCount`` controller. Writes the means per point
(``docs/data/hop-count-study.csv``), a figure of the round trips, the forager navigation
delay, the beacons and the delivery ratio against the loss (``docs/img/hop-count-study.png``), and the
``hop-count-study`` and ``hop-count-claims`` blocks of ``docs/controllers.md``. What a
cycle of each controller costs is measured by ``analysis/controller_cost.py``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402
from study_runs import sweep_shipped  # noqa: E402

STUDY = "hop-count-study.toml"
HOP = "eventswarm.controllers.examples.hop_count:HopCount"
NAMES = {"self-guided": "self-guided", HOP: "hop-count"}
PAGE = "docs/controllers.md"


def point_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Means over the seeds of every point (channel, loss, controller)."""
    runs = runs.assign(controller=runs["policy"].map(NAMES))
    return (
        runs.groupby(["grid", "radio.loss", "controller"])
        .agg(
            delivery_ratio=("radio.delivery_ratio", "mean"),
            collided=("radio.collided", "mean"),
            in_range=("radio.in_range", "mean"),
            delay=("navigation_delay.foragers", "mean"),
            delay_min=("navigation_delay.foragers", "min"),
            delay_max=("navigation_delay.foragers", "max"),
            round_trips=("round_trips", "mean"),
            t_conv=("t_conv", "mean"),
            beacons=("beacons.final", "mean"),
            spurious=("beacons.spurious", "mean"),
            entropy=("entropy.final_normalised", "mean"),
            with_round_trip=("t_conv", "count"),
            runs=("seed", "count"),
        )
        .reset_index()
    )


def _num(x: float, digits: int = 1) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def table_text(table: pd.DataFrame) -> str:
    """The study's table, one row per point."""
    seeds = sorted(set(table["runs"]))
    lines = [
        f"Means over {' or '.join(str(s) for s in seeds)} seeds (`paper-obstacle`, N = 157, "
        "T = 400 s; delay: `navigation_delay.foragers`, [min, max] over the seeds):",
        "",
        "| channel | loss | controller | delivery ratio | navigation delay [s] | round trips "
        "| t_conv [s] | beacons | spurious | entropy at T (of random) |",
        "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    order = table.sort_values(["grid", "radio.loss", "controller"], ascending=[False, True, False])
    for _, r in order.iterrows():
        lines.append(
            f"| {r['grid']} | {r['radio.loss']:g} | {r['controller']} | {r['delivery_ratio']:.3f} "
            f"| {_num(r['delay'])} [{_num(r['delay_min'])}, {_num(r['delay_max'])}] "
            f"| {r['round_trips']:.1f} | {_num(r['t_conv'])} | {r['beacons']:.1f} "
            f"| {r['spurious']:.1f} | {r['entropy']:.2f} |"
        )
    return "\n".join(lines)


def claims_text(table: pd.DataFrame) -> str:
    """The comparisons the page makes, worded from the table."""
    t = table.set_index(["grid", "radio.loss", "controller"])
    out = []
    for grid in sorted(set(table["grid"]), reverse=True):
        losses = sorted(set(table[table["grid"] == grid]["radio.loss"]))
        lo, hi = losses[0], losses[-1]
        parts = []
        for loss in (lo, hi):
            sg, hc = t.loc[(grid, loss, "self-guided")], t.loc[(grid, loss, "hop-count")]
            parts.append(
                f"at loss {loss:g} the hop-count swarm's delay is {hc['delay'] / sg['delay']:.2f} "
                f"times the self-guided one's ({_num(hc['delay'])} s against {_num(sg['delay'])} s; "
                f"round trips {hc['round_trips']:.0f} against {sg['round_trips']:.0f}, first round "
                f"trip at {_num(hc['t_conv'])} s against {_num(sg['t_conv'])} s)"
            )
        growth = {
            c: t.loc[(grid, hi, c)]["delay"] / t.loc[(grid, lo, c)]["delay"]
            for c in ("self-guided", "hop-count")
        }
        trips = {
            c: t.loc[(grid, hi, c)]["round_trips"] / t.loc[(grid, lo, c)]["round_trips"]
            for c in ("self-guided", "hop-count")
        }
        out.append(
            f"- {grid}: {parts[0]}; {parts[1]}. From loss {lo:g} to {hi:g} the delay changes "
            f"{growth['self-guided']:.2f}-fold under self-guided and {growth['hop-count']:.2f}-fold "
            f"under hop-count, and the round trips keep {trips['self-guided']:.2f} and "
            f"{trips['hop-count']:.2f} of what they were."
        )
    return "\n".join(out)


def figure(table: pd.DataFrame, path: Path) -> None:
    """Round trips, delay, beacons and delivery ratio against the loss, per controller and channel."""
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.2))
    panels = (
        ("round_trips", "round trips"),
        ("delay", "forager navigation delay [s]"),
        ("beacons", "beacons at T"),
        ("delivery_ratio", "delivery ratio"),
    )
    colours = {"self-guided": "tab:blue", "hop-count": "tab:orange"}
    styles = {"no airtime": "-", "airtime 10 ms": "--"}
    for ax, (col, label) in zip(axes, panels, strict=True):
        for (grid, ctl), g in table.groupby(["grid", "controller"]):
            g = g.sort_values("radio.loss")
            ax.plot(
                g["radio.loss"],
                g[col],
                styles.get(str(grid), ":"),
                marker="o",
                color=colours[str(ctl)],
                label=f"{ctl}, {grid}",
            )
        ax.set_xlabel("radio.loss")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("paper-obstacle, N = 157, T = 400 s: self-guided against hop-count")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/hop-count-study"))
    ap.add_argument("--workers", type=int, default=2, help="local worker processes")
    add_output_options(ap, "hop-count-study")
    args = ap.parse_args()
    root = output_root(args)
    table = point_table(sweep_shipped(STUDY, args.out, args.workers))
    table.to_csv(root / "docs" / "data" / "hop-count-study.csv", index=False)
    figure(table, root / "docs" / "img" / "hop-count-study.png")
    page = doc(root, PAGE)
    text = table_text(table)
    print(text)
    replace_block(page, "hop-count-study", text)
    claims = claims_text(table)
    print(claims)
    replace_block(page, "hop-count-claims", claims)
    print(f"wrote {page}")


if __name__ == "__main__":
    main()
