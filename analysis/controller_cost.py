"""What a robot's cycle costs under a Python controller, against the compiled ``self-guided`` one.

Usage::

    python analysis/controller_cost.py [--duration 100] [--repeats 3] [--docs]

Runs ``paper-obstacle`` (seed 0) under the compiled ``self-guided`` policy, its Python twin
written through the public API (``SelfGuidedPython``, the same results), the docs'
minimal controller (``WallWalker``) and the hop-count gradient (``HopCount``), alternating them ``--repeats`` times after an untimed
warm-up of each. For each it times every robot cycle with ``time.perf_counter`` around the
environment's ``robot_cycle`` and the medium's ``broadcast`` (a Python controller's packet is
sent after its cycle; the compiled cycle sends its own), and the whole run. It prints, and
with ``--docs`` writes into the ``controller-cost`` block of ``docs/controllers.md``, the
median over the repeats of µs per cycle, and the ratio to the compiled policy's.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

from docblock import add_output_options, doc, output_root, replace_block

import eventswarm as es
from eventswarm.swarm.env import SwarmEnv

POLICIES = (
    ("`self-guided` (compiled)", "self-guided"),
    ("`SelfGuidedPython` (the API)", "eventswarm.controllers.self_guided_python:SelfGuidedPython"),
    (
        "`WallWalker` (the minimal example)",
        "eventswarm.controllers.examples.wall_walker:WallWalker",
    ),
    ("`HopCount` (the hop-count gradient)", "eventswarm.controllers.examples.hop_count:HopCount"),
)


def _timed(fn: Any, total: list[float]) -> Any:
    def timed(*args: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args)
        finally:
            total[0] += time.perf_counter() - t0

    return timed


def measure(policy: str, duration: float) -> tuple[int, float, float]:
    """Return the cycles of one run, its µs per cycle in the cycle (and its send), and in all."""
    sc, _ = es.load_scenario("paper-obstacle", [f"policy={policy}", f"run.duration={duration}"])
    wall = time.perf_counter()
    env = SwarmEnv(sc, seed=0)
    spent = [0.0]
    # The clocks pick robot_cycle up when the robots are released, as the run starts.
    env.robot_cycle = _timed(env.robot_cycle, spent)
    env.medium.broadcast = _timed(env.medium.broadcast, spent)  # type: ignore[method-assign]
    env.run(until=duration)
    wall = time.perf_counter() - wall
    return env.cycles, 1e6 * spent[0] / env.cycles, 1e6 * wall / env.cycles


def table(duration: float, repeats: int) -> str:
    for _, policy in POLICIES:
        measure(policy, min(duration, 10.0))  # warm-up: kernels loaded, modules imported
    runs: dict[str, list[tuple[int, float, float]]] = {p: [] for _, p in POLICIES}
    for _ in range(repeats):
        for _, policy in POLICIES:
            runs[policy].append(measure(policy, duration))
    base = statistics.median(r[1] for r in runs["self-guided"])
    rows = [
        "| controller | cycles | µs per cycle (cycle and its send) | × compiled | "
        "µs per cycle (whole run) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for label, policy in POLICIES:
        cycle = statistics.median(r[1] for r in runs[policy])
        whole = statistics.median(r[2] for r in runs[policy])
        rows.append(
            f"| {label} | {runs[policy][0][0]:,} | {cycle:.1f} | {cycle / base:.1f} | {whole:.1f} |"
        )
    return "\n".join(rows) + (
        f"\n\n`paper-obstacle`, seed 0, T = {duration:g} s, median of {repeats} alternated runs "
        f"(`python analysis/controller_cost.py --docs`); load average {os.getloadavg()[0]:.1f} "
        "on 2 cores at the end (on a busy machine, read the ratios rather than the microseconds)."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--repeats", type=int, default=3)
    add_output_options(ap, "controller-cost")
    args = ap.parse_args()
    text = table(args.duration, args.repeats)
    print(text)
    path = doc(output_root(args), "docs/controllers.md")
    replace_block(path, "controller-cost", text)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
