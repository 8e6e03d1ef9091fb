"""Memory of a long run: does a T = 3,600 s run at N = 157 grow beyond its recorded outputs?

Usage::

    python analysis/long_run_memory.py [--duration 3600] [--n 157] [--markdown docs/performance.md]

Runs ``paper-obstacle`` with point bodies and prints, every tenth of the horizon, the
resident memory of the process (``/proc/self/statm``), and at the end the size of
what the run recorded (snapshots, time series, trip log). Memory that grows by much
more than the recorded outputs would be a leak.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

from docblock import replace_block  # noqa: E402

import eventswarm as es  # noqa: E402


def rss_mb() -> float:
    with open("/proc/self/statm", encoding="ascii") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def outputs_mb(result: es.RunResult) -> float:
    """Size of what the run recorded: snapshots, time series, trip log and per-robot table."""
    snaps = sum(a.nbytes for a in result.snapshots.values())
    frames = sum(
        int(f.memory_usage(deep=True).sum())
        for f in (result.timeseries, result.trips, result.robots)
    )
    return (snaps + frames) / 2**20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--n", type=int, default=157)
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args()
    sc, _ = es.load_scenario(
        ROOT / "scenarios" / "paper-obstacle.toml",
        [f"swarm.n={args.n}", f"run.duration={args.duration}", "motion.body=particle"],
    )
    lines = ["| simulated time [s] | resident memory [MB] |", "| --- | --- |"]
    step = args.duration / 10

    def progress(t: float) -> None:
        if abs(t / step - round(t / step)) < 1e-9:
            lines.append(f"| {t:.0f} | {rss_mb():.1f} |")
            print(lines[-1], flush=True)

    lines.append(f"| before the run | {rss_mb():.1f} |")
    result = es.simulate(sc, 0, progress=progress, chunk=step / 4)
    lines.append("")
    lines.append(
        f"Recorded outputs at the end: {outputs_mb(result):.1f} MB; wall time {result.metrics['sim.wall_s']:.0f} s."
    )
    print("\n".join(lines))
    if args.markdown:
        replace_block(args.markdown, "memory", "\n".join(lines))


if __name__ == "__main__":
    main()
