"""Two of the paper study's claims held to their noise, from the committed summary of its sweep.

Usage::

    python analysis/paper_claims_noise.py [--docs]

Reads ``docs/data/paper-study.csv`` (means, standard deviations and counts over seeds per
arena, policy and N, written by ``analysis/paper_figures.py``) and writes the block
``paper-noise`` of ``docs/studies.md``:

* the random walk's navigation delay over the self-guided swarm's, for the foragers and for
  every agent, with a 95 % interval: the delta method on the log of the ratio of two means
  (variance s²/(n·mean²) for each), with the t quantile of min(n) − 1 degrees of freedom;
* the difference of the normalised entropy at T with and without the obstacle at each N of the
  entropy table, its standard error √(s₁²/n₁ + s₂²/n₂), the difference in standard errors and
  a 95 % t interval (same degrees of freedom).
"""

from __future__ import annotations

import argparse
import math

import pandas as pd
from docblock import ROOT, add_output_options, doc, output_root, replace_block
from scipy.stats import t as student

ARENAS = ("paper-open", "paper-obstacle")
#: The sizes of the entropy table of docs/studies.md.
ENTROPY_N = (49, 97, 157)


def _row(df: pd.DataFrame, arena: str, policy: str, n: int) -> pd.Series:
    rows = df[(df.scenario == arena) & (df.policy == policy) & (df["swarm.n"] == n)]
    if len(rows) != 1:
        raise SystemExit(f"paper-study.csv: no single row for {arena}, {policy}, N = {n}")
    return rows.iloc[0]


def ratio_interval(
    m1: float, s1: float, n1: int, m2: float, s2: float, n2: int
) -> tuple[float, float, float]:
    """m1/m2 and its 95 % interval (delta method on the log ratio, t with min(n) − 1 df)."""
    ratio = m1 / m2
    se = math.sqrt(s1**2 / (n1 * m1**2) + s2**2 / (n2 * m2**2))
    q = float(student.ppf(0.975, min(n1, n2) - 1))
    return ratio, ratio * math.exp(-q * se), ratio * math.exp(q * se)


def gains(df: pd.DataFrame) -> list[str]:
    lines = [
        "| arena | N | random walk / self-guided, foragers | random walk / self-guided, every agent |",
        "| --- | --- | --- | --- |",
    ]
    for arena in ARENAS:
        for n in sorted(df[df.scenario == arena]["swarm.n"].unique()):
            rw, sg = _row(df, arena, "random-walk", n), _row(df, arena, "self-guided", n)
            cells = []
            for who in ("foragers", "all"):
                key = f"navigation_delay.{who}"
                r, lo, hi = ratio_interval(
                    rw["navigation_delay.all.mean"],
                    rw["navigation_delay.all.std"],
                    int(rw["navigation_delay.all.count"]),
                    sg[f"{key}.mean"],
                    sg[f"{key}.std"],
                    int(sg[f"{key}.count"]),
                )
                cells.append(f"{r:.2f} [{lo:.2f}, {hi:.2f}]")
            lines.append(f"| {arena} | {n} | {cells[0]} | {cells[1]} |")
    return lines


def entropy(df: pd.DataFrame) -> tuple[list[str], float]:
    lines = [
        "| N | entropy at T / random, obstacle | open | difference | its standard error "
        "| difference / SE | 95 % interval |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    worst = 0.0
    key = "entropy.final_normalised"
    for n in ENTROPY_N:
        a, b = (
            _row(df, "paper-obstacle", "self-guided", n),
            _row(df, "paper-open", "self-guided", n),
        )
        na, nb = int(a[f"{key}.count"]), int(b[f"{key}.count"])
        diff = a[f"{key}.mean"] - b[f"{key}.mean"]
        se = math.sqrt(a[f"{key}.std"] ** 2 / na + b[f"{key}.std"] ** 2 / nb)
        q = float(student.ppf(0.975, min(na, nb) - 1))
        worst = max(worst, abs(diff) / se)
        lines.append(
            f"| {n} | {a[f'{key}.mean']:.3f} | {b[f'{key}.mean']:.3f} | {diff:+.3f} | {se:.3f} | "
            f"{diff / se:+.2f} | [{diff - q * se:+.3f}, {diff + q * se:+.3f}] |"
        )
    return lines, worst


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    add_output_options(parser, "paper-claims-noise")
    args = parser.parse_args()
    root = output_root(args)
    df = pd.read_csv(ROOT / "docs" / "data" / "paper-study.csv")
    seeds = int(df["navigation_delay.all.count"].max())
    ent, worst = entropy(df)
    text = "\n".join(
        [
            f"From `docs/data/paper-study.csv` ({seeds} seeds per row; "
            "`python analysis/paper_claims_noise.py --docs`). Navigation delay of the random walk "
            "over the self-guided swarm's, mean over seeds, with a 95 % interval (delta method on "
            "the log of the ratio of the two means, t quantile with min(n) − 1 degrees of freedom):",
            "",
            *gains(df),
            "",
            "Normalised social entropy at T of the self-guided swarm, obstacle against open arena "
            "(mean over seeds; standard error of the difference √(s₁²/n₁ + s₂²/n₂); 95 % t "
            f"interval): the largest difference is {worst:.2f} standard errors.",
            "",
            *ent,
        ]
    )
    replace_block(doc(root, "docs/studies.md"), "paper-noise", text)
    print(text)


if __name__ == "__main__":
    main()
