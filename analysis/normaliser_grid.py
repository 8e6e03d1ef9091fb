"""Accuracy and cost of the interpolated entropy normaliser above 1,000 foragers.

Usage::

    python analysis/normaliser_grid.py [--layouts 24] [--markdown docs/performance.md]

In the arena of the benchmark's ``scaled-10000`` world (the paper's arena scaled
to N = 10,000 at the paper's density), the mean social entropy of uniform random
layouts is estimated at counts 5 % apart from 1,000 to 10,000, with ``--layouts``
layouts each; log(value) is fitted by a quadratic in log(n). The error of an
interpolation is measured on that fitted curve (so that the layouts' own noise
does not enter it): the recorder's log-log interpolation on its 25 % grid, and,
for comparison, linear interpolation in n on a 25 % and on a 2 % grid. It is set
against the relative standard error of the mean of 8 layouts (``run.entropy_samples``),
the spread the recorder's exact values have anyway.

It also times ``entropy_normaliser`` (8 layouts) at a few counts with the merges
of the layouts from their threshold graph completed by nearest-neighbour queries
(what ``social_entropy`` does) and from the Delaunay triangulation, and checks
that both give the same value.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

from benchmark import scaled_world  # noqa: E402
from docblock import replace_block  # noqa: E402

from eventswarm.core.jit import warm_up  # noqa: E402
from eventswarm.metrics import entropy as metrics  # noqa: E402
from eventswarm.space.arena import Arena  # noqa: E402
from eventswarm.swarm import recorder  # noqa: E402

H_MIN = 0.04


def grid(step: float, top: float) -> np.ndarray:
    """Counts of the recorder's grid of ratio ``step`` from 1,000 up to past ``top``."""
    k = math.ceil(math.log(top / 1000.0) / math.log(step)) + 1
    return np.unique(np.round(1000.0 * step ** np.arange(k)))


def interpolation_error(curve, step: float, log: bool, top: float = 10000.0) -> float:
    """Largest relative error of interpolating ``curve`` between grid counts of ratio ``step``."""
    nodes = grid(step, top)
    n = np.linspace(1000.0, top, 20001)
    i = np.clip(np.searchsorted(nodes, n, side="right") - 1, 0, nodes.size - 2)
    lo, hi = nodes[i], nodes[i + 1]
    if log:
        f = np.log(n / lo) / np.log(hi / lo)
        est = np.exp((1 - f) * np.log(curve(lo)) + f * np.log(curve(hi)))
    else:
        f = (n - lo) / (hi - lo)
        est = (1 - f) * curve(lo) + f * curve(hi)
    return float(np.max(np.abs(est / curve(n) - 1.0)))


def timed_normaliser(arena: Arena, n: int, merges) -> tuple[float, float]:
    """Seconds and value of one 8-layout normaliser of ``n`` points with the layouts' merges by ``merges``."""
    saved = metrics._merges
    metrics._merges = merges
    try:
        best, value = math.inf, 0.0
        for _ in range(3):
            layouts = np.random.default_rng(n)
            t = time.perf_counter()
            value = metrics.entropy_normaliser(
                lambda m, g=layouts: arena.sample_free(g, m), n, 8, H_MIN
            )
            best = min(best, time.perf_counter() - t)
        return best, value
    finally:
        metrics._merges = saved


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=24)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--markdown", type=Path)
    args = ap.parse_args()
    warm_up()
    arena = Arena.from_scenario(scaled_world(10000, 100.0))
    rng = np.random.default_rng(args.seed)
    counts = grid(1.05, 10000.0)
    counts = counts[counts <= 10000]
    means, rel_se8 = [], []
    for n in counts.astype(int):
        v = np.array(
            [metrics.social_entropy(arena.sample_free(rng, n), H_MIN) for _ in range(args.layouts)]
        )
        means.append(v.mean())
        rel_se8.append(v.std(ddof=1) / math.sqrt(8) / v.mean())
    coef = np.polyfit(np.log(counts), np.log(means), 2)

    def curve(n: np.ndarray) -> np.ndarray:
        return np.exp(np.polyval(coef, np.log(n)))

    slope = np.polyval(np.polyder(coef), np.log([1000.0, 10000.0]))
    resid = np.log(means) - np.polyval(coef, np.log(counts))
    step = recorder._GRID_STEP
    err_log = interpolation_error(curve, step, log=True)
    err_lin = interpolation_error(curve, step, log=False)
    err_lin2 = interpolation_error(curve, 1.02, log=False)
    # Layouts whose merges needed the Delaunay edges (too many clusters apart).
    needed = [0, 0]
    fast, delaunay = metrics._merges, metrics._delaunay_merges

    def counting(x: np.ndarray) -> None:
        calls: list[int] = []
        metrics._delaunay_merges = lambda y: calls.append(1) or delaunay(y)
        try:
            fast(x)
        finally:
            metrics._delaunay_merges = delaunay
        needed[0] += 1
        needed[1] += bool(calls)

    times = []
    for n in (1000, 3000, 9000):
        t_fast, v_fast = timed_normaliser(arena, n, fast)
        t_del, v_del = timed_normaliser(arena, n, delaunay)
        times.append((n, t_fast, t_del, v_fast == v_del))
    for n in counts.astype(int):
        for _ in range(4):
            counting(arena.sample_free(rng, n))
    lines = [
        f"Arena of `scaled-10000` ({arena.width:.1f} m × {arena.height:.1f} m with its obstacle), "
        f"{counts.size} counts from 1,000 to 10,000, {args.layouts} layouts each (seed {args.seed}).",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| slope d log S / d log n at 1,000 and at 10,000 | {slope[0]:.3f}, {slope[1]:.3f} |",
        f"| residual of the quadratic fit of log S, r.m.s. | {np.sqrt(np.mean(resid**2)):.1e} |",
        f"| relative standard error of an 8-layout mean, smallest and largest | "
        f"{min(rel_se8):.1e}, {max(rel_se8):.1e} |",
        f"| largest error, log-log on the {(step - 1) * 100:.0f} % grid (the recorder's) | {err_log:.1e} |",
        f"| largest error, linear in n on the {(step - 1) * 100:.0f} % grid | {err_lin:.1e} |",
        f"| largest error, linear in n on a 2 % grid | {err_lin2:.1e} |",
        f"| layouts whose merges needed the Delaunay edges | {needed[1]} of {needed[0]} |",
        "",
        "| n | normaliser, threshold-graph merges [s] | normaliser, Delaunay merges [s] | same value |",
        "| --- | --- | --- | --- |",
    ]
    lines += [f"| {n} | {a:.3f} | {b:.3f} | {'yes' if same else 'no'} |" for n, a, b, same in times]
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        replace_block(args.markdown, "normaliser", text)


if __name__ == "__main__":
    main()
