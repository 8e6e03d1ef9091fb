"""The robustness table and its comparisons in docs/communication.md, from a sweep.

Usage::

    eventswarm sweep scenarios/robustness-study.toml --out runs/robustness
    eventswarm plot runs/robustness --out docs/img/robustness.png --table docs/data/robustness.csv
    python analysis/robustness_table.py runs/robustness [--docs]

Makes the table of docs/studies.md's pandas example from the sweep's results.parquet and writes
it, and the comparisons worded from it, into the ``robustness`` and ``robustness-claims``
blocks of docs/communication.md; and the size of its run directories into the ``run-size``
block of docs/studies.md.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

import pandas as pd  # noqa: E402
from docblock import add_output_options, doc, output_root, replace_block  # noqa: E402

# Two channels whose delivery ratios differ by less than this are compared as equals.
SAME_RATIO = 0.04


def robustness_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Means per grid point, as in the pandas example of docs/studies.md."""
    runs = runs.assign(
        collision_rate=runs["radio.collided"] / runs["radio.in_range"],
        capped_rate=runs["radio.capped"] / runs["radio.in_range"],
    )
    return (
        runs.groupby(["grid", "radio.loss", "radio.airtime"])
        .agg(
            delivery_ratio=("radio.delivery_ratio", "mean"),
            collision_rate=("collision_rate", "mean"),
            capped_rate=("capped_rate", "mean"),
            delay_foragers=("navigation_delay.foragers", "mean"),
            delay_foragers_sd=("navigation_delay.foragers", "std"),
            delay_all=("navigation_delay.all", "mean"),
            beacons=("beacons.final", "mean"),
            spurious=("beacons.spurious", "mean"),
            with_round_trip=("t_conv", "count"),
            runs=("seed", "count"),
            n=("n", "first"),
            duration=("duration", "first"),
        )
        .reset_index()
    )


def _label(row: pd.Series) -> str:
    if row["grid"] == "loss":
        return "ideal" if row["radio.loss"] == 0 else f"loss {row['radio.loss']:g}"
    return f"{row['grid']} {row['radio.airtime'] * 1000:g} ms"


def _delay(x: float) -> str:
    return "no round trip" if math.isnan(x) else f"{x:.1f}"


def table_text(table: pd.DataFrame) -> str:
    seeds = sorted(set(table["runs"]))
    lines = [
        f"Means over {' or '.join(str(s) for s in seeds)} seeds:",
        "",
        "| channel | delivery ratio | collision rate | navigation delay, foragers [s] | navigation delay, all [s] "
        "| beacons | spurious | runs with a round trip |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in table.sort_values(
        ["grid", "radio.loss", "radio.airtime"], ascending=[False, True, True]
    ).iterrows():
        collision = "0" if r["collision_rate"] == 0 else f"{r['collision_rate']:.3f}"
        lines.append(
            f"| {_label(r)} | {r['delivery_ratio']:.3f} | {collision} | {_delay(r['delay_foragers'])} "
            f"| {_delay(r['delay_all'])} | {r['beacons']:.1f} | {r['spurious']:.1f} | {r['with_round_trip']} |"
        )
    return "\n".join(lines)


def claims_text(table: pd.DataFrame) -> str:
    """The comparisons of docs/communication.md, worded from the table."""
    loss = table[table["grid"] == "loss"].set_index("radio.loss").sort_index()
    air = table[table["grid"] == "airtime"].set_index("radio.airtime").sort_index()
    ideal, mild = loss.loc[0.0], loss.loc[0.1]
    worst = loss.iloc[-1]
    paras = [
        f"On the ideal channel the delivery ratio is {ideal['delivery_ratio']:.2f}, not 1, because beacons "
        f"drop what the signal cap leaves over ({ideal['capped_rate']:.3f} of the receptions are capped)."
    ]
    extra = mild["beacons"] - ideal["beacons"]
    all_ratio = mild["delay_all"] / ideal["delay_all"]
    slower = mild["delay_foragers"] / ideal["delay_foragers"] - 1
    # Under 10 % is within the spread over a few seeds: neither slower nor faster.
    pace = (
        "about as fast"
        if abs(slower) < 0.1
        else f"about {slower * 100:.0f} % slower"
        if slower > 0
        else f"about {-slower * 100:.0f} % faster"
    )
    dense = table.sort_values("delivery_ratio").iloc[:2]
    size = int(ideal["n"])
    beacons = [int(round(b)) for b in dense["beacons"]]
    beacons_text = (
        f"all {size} robots are"
        if beacons == [size, size]
        else " and ".join(str(b) for b in beacons) + f" of the {size} robots are"
    )
    trips = int(worst["with_round_trip"])
    runs = int(worst["runs"])
    trips_text = (
        "no run completes a round trip"
        if trips == 0
        else f"{trips} of the {runs} runs complete a round trip"
        if trips < runs
        else "every run still completes a round trip"
    )
    paras.append(
        'The rule "no beacon heard, so become a beacon" is where a real channel hurts. Every lost beacon '
        f"packet is a chance to create a needless beacon. Ten percent loss already adds about {extra:.0f} "
        f"beacons out of {size} robots. Those robots stop foraging, so the whole-swarm delay is "
        f"{all_ratio:.1f} times that of the ideal channel, while the foragers that are left are "
        f"{pace} ({mild['delay_foragers']:.1f} s, SD {mild['delay_foragers_sd']:.1f} s "
        f"over the seeds, against {ideal['delay_foragers']:.1f} s). At the lowest delivery ratios, "
        + " and ".join(f"{r['delivery_ratio']:.2f} ({_label(r)})" for _, r in dense.iterrows())
        + f", {beacons_text} beacons at T. At {worst['delivery_ratio']:.2f} with independent loss, "
        f"{trips_text} within {worst['duration']:g} s. Runs without a round trip have no navigation delay and are left out "
        "of the means; the last column says how many runs remain."
    )
    matched = air[(air["delivery_ratio"] - mild["delivery_ratio"]).abs() < SAME_RATIO]
    if matched.empty:
        paras.append(
            f"No airtime gives a delivery ratio within {SAME_RATIO} of that of 10 % loss, so the "
            "two kinds of impairment are not compared at the same delivery ratio."
        )
    else:
        fewer = bool((matched["spurious"] < mild["spurious"]).all())
        faster = bool((matched["delay_foragers"] < mild["delay_foragers"]).all())
        ratios = f"{matched['delivery_ratio'].min():.2f}–{max(matched['delivery_ratio'].max(), mild['delivery_ratio']):.2f}"
        spur = " and ".join(f"{v:.0f}" for v in matched["spurious"])
        delay = " and ".join(f"{v:.0f}" for v in matched["delay_foragers"])
        base = (
            "airtimes of "
            + " and ".join(f"{a * 1000:g}" for a in matched.index)
            + f" ms give {spur} spurious beacons against {mild['spurious']:.0f} with 10 % loss, and a forager "
            f"delay of {delay} s against {mild['delay_foragers']:.0f} s."
        )
        if fewer and faster:
            text = (
                f"At the same delivery ratio, collisions hurt less than independent loss. At {ratios}, "
                + base
                + " A likely reason is that collisions are concentrated where robots are dense, around the nest "
                "and on the busy path. Beacons are created at the sparse edge of the covered area, and there "
                "the channel is almost clean. Independent loss strikes everywhere alike."
            )
        else:
            text = (
                f"At about the same delivery ratio ({ratios}), "
                + base
                + f" With {runs} seeds, this does not show that one kind of impairment hurts less than the other."
            )
        paras.append(text)
    return "\n\n".join(paras)


def size_text(sweep: Path, runs: pd.DataFrame) -> str:
    """The mean size of a run directory without pictures or snapshots."""
    sizes = [
        sum(f.stat().st_size for f in (sweep / d).rglob("*") if f.is_file())
        for d in runs["run_dir"]
    ]
    kb = sum(sizes) / len(sizes) / 1e3
    return (
        f"Without them, a run directory of the robustness study (N = {runs['n'].iloc[0]}, "
        f"T = {runs['duration'].iloc[0]:g} s) takes about {kb:.0f} kB, so 1,000 runs take about {kb:.0f} MB."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "sweep", type=Path, help="directory of a sweep of scenarios/robustness-study.toml"
    )
    add_output_options(ap, "robustness-table")
    args = ap.parse_args()
    out = output_root(args)
    # The robustness blocks go into communication.md, the run-size block into studies.md.
    args.markdown, args.studies = doc(out, "docs/communication.md"), doc(out, "docs/studies.md")
    runs = pd.read_parquet(args.sweep / "results.parquet")
    table = robustness_table(runs)
    size = size_text(args.sweep, runs)
    print(f"{size}\n")
    replace_block(args.studies, "run-size", size)
    for name, text in (
        ("robustness", table_text(table)),
        ("robustness-claims", claims_text(table)),
    ):
        print(f"{text}\n")
        replace_block(args.markdown, name, text)
    print(
        f"wrote the blocks robustness, robustness-claims of {args.markdown} and run-size of {args.studies}"
    )


if __name__ == "__main__":
    main()
