"""Cost of one range query by compiled scan and by cell grid, against swarm size.

Usage::

    python analysis/range_queries.py [--markdown docs/performance.md]

Bodies are uniform at the paper's density (157 robots on 7.5 m²) and the radius is
δ = 0.4 m; the grid has the cells a run builds (δ / ``motion._CELLS_PER_RADIUS``).
A query is timed from Python (call overhead included; a run's queries are made
inside the compiled robot event); the grid build is timed separately, and is paid once per motion step
(every 0.05 s), while a swarm of N robots makes N · 0.05 queries in that time.
The fastest at each size is what ``Motion.neighbours`` uses (``_SCAN_MAX``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

from docblock import replace_block  # noqa: E402

from eventswarm.core.jit import warm_up  # noqa: E402
from eventswarm.space.cellgrid import NO_GRID, build_grid, neighbours  # noqa: E402
from eventswarm.space.motion import _CELLS_PER_RADIUS  # noqa: E402

#: The cell of the grid a run builds for queries of radius 0.4 m.
CELL = 0.4 / _CELLS_PER_RADIUS

SIZES = (157, 250, 400, 1000, 3000, 10000)


def best_of(fn, *args, repeats: int = 3) -> float:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn(*args)
        out.append(time.perf_counter() - t)
    return min(out)


def scans(pos, act, q):
    for i in q:
        neighbours(pos, act, i, 0.4, *NO_GRID)


def queries(pos, act, grid, q):
    for i in q:
        neighbours(pos, act, i, 0.4, *grid)


def builds(pos, ids, times):
    for _ in range(times):
        build_grid(pos, ids, CELL)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args()
    warm_up()
    rng = np.random.default_rng(0)
    lines = [
        "| N | scan [µs/query] | grid [µs/query] | grid build [µs/step] | grid, build shared [µs/query] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for n in SIZES:
        side = np.sqrt(n * 7.5 / 157)
        pos = rng.uniform(0.0, side, (n, 2))
        act = np.ones(n, dtype=bool)
        ids = np.arange(n)
        q = rng.integers(0, n, 5000).tolist()
        grid = build_grid(pos, ids, CELL)
        # Compiled (once) at their first call: not inside the timing.
        neighbours(pos, act, 0, 0.4, *NO_GRID)
        neighbours(pos, act, 0, 0.4, *grid)
        scan = best_of(scans, pos, act, q) / len(q)
        query = best_of(queries, pos, act, grid, q) / len(q)
        build = best_of(builds, pos, ids, 50) / 50
        shared = query + build / (n * 0.05)
        lines.append(
            f"| {n} | {scan * 1e6:.2f} | {query * 1e6:.2f} | {build * 1e6:.1f} | {shared * 1e6:.2f} |"
        )
    print("\n".join(lines))
    if args.markdown:
        replace_block(args.markdown, "range-queries", "\n".join(lines))


if __name__ == "__main__":
    main()
