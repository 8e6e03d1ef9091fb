"""Speed and scale of eventswarm next to its bare-SimPy floor and a plain vectorised lock-step numpy swarm.

Usage::

    python analysis/benchmark.py [--repeats 3] [--quick] [--big [--big-duration 1000]]
                                 [--big-row FILE] [--rows FILE]
                                 [--json docs/data/benchmark.json]
                                 [--plot docs/img/cost-per-robot-second.png]
                                 [--markdown docs/performance.md]

Everything of ``docs/performance.md``'s benchmark (its table and verdicts, the figure,
``docs/data/benchmark.json``) comes from one run of
``python analysis/benchmark.py --big --json docs/data/benchmark.json --plot
docs/img/cost-per-robot-second.png --markdown docs/performance.md``. Without ``--big``
the 100,000-robot case is left out: the other cases take a few minutes on an idle
2-core machine, the 100,000-robot case about half an hour more (one eventswarm run,
its floor, its peer). ``--big-row FILE`` takes that case's row from the JSON line a
``--child scaled-100000 --repeats 1 --write-dir`` run printed instead of running it;
``--rows FILE`` runs nothing and writes the block, figure and JSON again from the
JSON file of an earlier run. ``--onset N T`` prints when the ``scaled-N`` world first
forages in T seconds (the first forager in 𝒯, the first back in 𝒮): the times
``docs/performance.md`` extrapolates to N = 100,000 from N = 10,000 over 300 s.

Cases (seed 0, ideal channel unless said):

- ``paper-obstacle``: the paper's arena with its obstacle, disc bodies, N = 157, 400 s;
- ``point``: the same arena with point bodies (``motion.body = "particle"``);
- ``point-open``: ``paper-open`` with point bodies;
- ``point+collisions``: ``point`` with airtime 5 ms, collisions and half-duplex on;
- ``disc+collisions``: ``paper-obstacle`` with the same channel;
- ``scaled-N``: the point-body world at the densities of N = 157, at N = 1,000, 3,000
  and 10,000 over 100 s, and (``--big``) N = 100,000 over 1,000 s, for trips
  between 𝒮 and 𝒯: every length of the world (arena, obstacle, nest and
  target, centres and radii) scales by √(N/157), and the release batch with the
  nest's area (:func:`scaled_world`). The 100,000-robot run samples its time series
  every 20 s and its snapshots every 100 s.

Every case runs in a fresh process (one core), so that its peak memory is the
whole process's (``ru_maxrss``) and compiled kernels are loaded from their
cache, not compiled in the timed run: one untimed warm-up run of a small
scenario comes first in each process; its peak memory is taken after the first
eventswarm run. After each eventswarm run, in the same process, the same world
runs as its floor (``analysis/floor.py``: the same SimPy processes and timeouts,
no work; its robot cycles must equal the run's) and, with point bodies, in
``analysis/lockstep.py``: the three take turns, so that a slow spell of the
shared machine falls on all three, and the table gives the ratios of the best
wall times. Events are robot cycles plus motion steps. The cost per
robot-second is the wall time over N·T. The last line gives the load average
at the start and the end: on a busy machine, compare ratios, not times.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

from docblock import replace_block  # noqa: E402

from eventswarm.config.params import Obstacle, Scenario  # noqa: E402
from eventswarm.config.scenario import load_scenario  # noqa: E402

BASE_N = 157
COLLISIONS = ["radio.airtime=0.005", "radio.collisions=true", "radio.half_duplex=true"]
SCALED_N = (1000, 3000, 10000)
#: The 100,000-robot world: its N, duration [s] and sampling periods [s].
BIG_N, BIG_T, BIG_SAMPLE_EVERY, BIG_SNAPSHOT_EVERY = 100_000, 1000.0, 20.0, 100.0


def scaled_world(n: int, duration: float, snapshot_every: float | None = None) -> Scenario:
    """The point-body paper arena scaled to ``n`` robots at the densities of N = 157.

    Every length of the world scales by f = √(n/157): the arena, the obstacle,
    the centres of nest and target and their radii; the release batch grows
    with the nest's area (f²), so that robots per m² of arena and of nest, and
    the rate of release per m² of nest, are those of N = 157. What belongs to
    a robot (δ, v₀, its sensing gap and clock) is not a length of the world
    and is kept. ``snapshot_every`` sets ``run.snapshot_every`` (None: the
    scenario's).
    """
    sc, _ = load_scenario(
        ROOT / "scenarios" / "paper-obstacle.toml",
        [f"swarm.n={n}", f"run.duration={duration}", "motion.body=particle"],
    )
    f = math.sqrt(n / BASE_N)
    arena = replace(
        sc.arena,
        width=sc.arena.width * f,
        height=sc.arena.height * f,
        obstacles=tuple(
            Obstacle(tuple((x * f, y * f) for x, y in ob.polygon)) for ob in sc.arena.obstacles
        ),
    )
    nest = replace(
        sc.nest, center=(sc.nest.center[0] * f, sc.nest.center[1] * f), radius=sc.nest.radius * f
    )
    target = replace(
        sc.target,
        center=(sc.target.center[0] * f, sc.target.center[1] * f),
        radius=sc.target.radius * f,
    )
    swarm = replace(sc.swarm, release_batch=max(1, round(sc.swarm.release_batch * f * f)))
    run = sc.run if snapshot_every is None else replace(sc.run, snapshot_every=snapshot_every)
    return replace(
        sc, name=f"scaled-{n}", arena=arena, nest=nest, target=target, swarm=swarm, run=run
    )


def case_scenario(case: str, big_duration: float = BIG_T) -> Scenario:
    base = ROOT / "scenarios" / "paper-obstacle.toml"
    n157 = [f"swarm.n={BASE_N}", "run.duration=400"]
    if case == "paper-obstacle":
        return load_scenario(base, n157)[0]
    if case == "point":
        return load_scenario(base, [*n157, "motion.body=particle"])[0]
    if case == "point-open":
        return load_scenario(
            ROOT / "scenarios" / "paper-open.toml", [*n157, "motion.body=particle"]
        )[0]
    if case == "point+collisions":
        return load_scenario(base, [*n157, "motion.body=particle", *COLLISIONS])[0]
    if case == "disc+collisions":
        return load_scenario(base, [*n157, *COLLISIONS])[0]
    if case == f"scaled-{BIG_N}":
        # Long enough for trips between 𝒮 and 𝒯, 53 m apart at this size;
        # the time series and snapshots sampled so that what the run keeps
        # stays a few hundred MB (see docs/performance.md).
        sc = scaled_world(BIG_N, big_duration, snapshot_every=BIG_SNAPSHOT_EVERY)
        return replace(sc, run=replace(sc.run, sample_every=BIG_SAMPLE_EVERY))
    if case.startswith("scaled-"):
        return scaled_world(int(case.split("-")[1]), 100.0)
    raise ValueError(case)


def _child(case: str, repeats: int, lockstep: bool, write_dir: bool, big_duration: float) -> None:
    """Time one case in this process and print one JSON line."""
    from floor import release_times, simulate_floor
    from lockstep import simulate_lockstep

    from eventswarm.api import write_run
    from eventswarm.run import simulate

    warm, _ = load_scenario(
        ROOT / "scenarios" / "paper-open.toml", ["swarm.n=20", "run.duration=5"]
    )
    t = time.perf_counter()
    simulate(warm, 0)
    simulate(replace(warm, motion=replace(warm.motion, body="particle")), 0)
    warm_s = time.perf_counter() - t
    sc = case_scenario(case, big_duration)
    walls: list[float] = []
    floor_walls: list[float] = []
    ls_walls: list[float] = []
    rss_sim = 0.0
    extra: dict[str, object] = {}
    # eventswarm, the floor and the peer take turns, so that a slow spell of
    # the machine falls on all three.
    for _ in range(repeats):
        t = time.perf_counter()
        res = simulate(sc, 0)
        walls.append(time.perf_counter() - t)
        cycles = int(res.metrics["sim.cycles"])
        per_packet = res.metrics["radio.in_range"] / max(1, res.metrics["radio.sent"])
        released = release_times(res.trips, sc.swarm.n)
        if not floor_walls:
            # Peak memory of the process after the first run, before the
            # floor and the peer allocate their own.
            rss_sim = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
            extra.update(_trips_over_time(res))
            if write_dir:
                with tempfile.TemporaryDirectory() as out:
                    t = time.perf_counter()
                    write_run(res, Path(out) / "run")
                    extra["write_run_s"] = time.perf_counter() - t
                    extra["run_dir_mb"] = _size_mb(Path(out) / "run")
        del res
        # What is known so far, in case a long run is cut short.
        print(
            json.dumps({"case": case, "walls": walls, "peak_mb": rss_sim, **extra}), file=sys.stderr
        )
        t = time.perf_counter()
        fl = simulate_floor(sc, 0, released)
        floor_walls.append(time.perf_counter() - t)
        if fl.cycles != cycles:
            raise SystemExit(f"{case}: the floor made {fl.cycles} cycles, eventswarm {cycles}")
        print(json.dumps({"case": case, "floor_walls": floor_walls}), file=sys.stderr)
        if lockstep:
            t = time.perf_counter()
            simulate_lockstep(sc, 0)
            ls_walls.append(time.perf_counter() - t)
    events = cycles + fl.motion_steps
    out = {
        "case": case,
        "n": sc.swarm.n,
        "duration": sc.run.duration,
        "body": sc.motion.body,
        "walls": walls,
        "best": min(walls),
        "cycles": cycles,
        "motion_steps": fl.motion_steps,
        "events": events,
        "floor_events": fl.cycles + fl.motion_steps,
        "floor_simpy_events": fl.events,
        "events_per_s": events / min(walls),
        "peak_mb": rss_sim,
        "floor_walls": floor_walls,
        "floor_best": min(floor_walls),
        "lockstep_walls": ls_walls,
        "lockstep_best": min(ls_walls) if ls_walls else None,
        "warmup_s": warm_s,
        "receivers_per_packet": per_packet,
        "cost_us_per_robot_s": min(walls) / (sc.swarm.n * sc.run.duration) * 1e6,
        **extra,
    }
    print(json.dumps(out))


def _trips_over_time(res: object) -> dict[str, object]:
    """When the swarm forages: the first arrival at 𝒯 and back at 𝒮, and round trips per 100 s."""
    trips = res.trips  # type: ignore[attr-defined]
    out_t = trips.t[(trips["from"] == 1) & (trips["to"] == 2)].to_numpy()
    back_t = trips.t[(trips["from"] == 2) & (trips["to"] == 1)].to_numpy()
    duration = res.scenario.run.duration  # type: ignore[attr-defined]
    edges = np.arange(0.0, duration + 100.0, 100.0)
    legs = np.sort(np.concatenate((out_t, back_t)))
    return {
        "round_trips": float(res.metrics["round_trips"]),  # type: ignore[attr-defined]
        "first_at_target_s": float(out_t.min()) if out_t.size else None,
        "first_back_at_nest_s": float(back_t.min()) if back_t.size else None,
        "round_trips_per_100s": (np.histogram(legs, edges)[0] / 2.0).tolist(),
    }


def _size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 2**20


def compile_times() -> tuple[float, float, bool]:
    """Seconds of importing eventswarm and warming its kernels up in a fresh process with an empty cache, then again with that cache.

    Some kernels compile when their module is imported (those with a
    signature), the others at the warm-up: both are counted. Also tells
    whether the first run said on stderr that it compiles.
    """
    code = (
        "import time; t = time.perf_counter(); from eventswarm import run; from eventswarm.core import jit; jit.warm_up(); "
        "print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = [
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
            )
            for _ in range(2)
        ]
    return float(out[0].stdout), float(out[1].stdout), "compiling" in out[0].stderr


def run_case(
    case: str, repeats: int, lockstep: bool, write_dir: bool = False, big_duration: float = BIG_T
) -> dict:
    cmd = [sys.executable, __file__, "--child", case, "--repeats", str(repeats)]
    cmd += ["--big-duration", str(big_duration)]
    if not lockstep:
        cmd.append("--no-lockstep")
    if write_dir:
        cmd.append("--write-dir")
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _cost(r: dict, key: str) -> float | None:
    """Wall time per robot-second [µs] of the run ``key`` (best, floor_best, lockstep_best) of a row."""
    return None if r.get(key) is None else r[key] / (r["n"] * r["duration"]) * 1e6


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = sorted(
        (r for r in rows if r["case"] == "point" or r["case"].startswith("scaled-")),
        key=lambda r: r["n"],
    )
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for key, style, label in (
        ("best", "o-", "eventswarm"),
        ("floor_best", "^:", "bare SimPy floor"),
        ("lockstep_best", "s--", "lock-step numpy"),
    ):
        have = [r for r in pts if r.get(key) is not None]
        ax.plot([r["n"] for r in have], [_cost(r, key) for r in have], style, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("robots N (densities of N = 157 kept)")
    ax.set_ylabel("wall time per robot-second [µs]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def _fmt(x: float | None, spec: str) -> str:
    return "" if x is None else format(x, spec)


def _ratio(x: float | None, y: float | None) -> str:
    return "" if x is None or y is None else f"{x / y:.2f}×"


def table(rows: list[dict]) -> list[str]:
    """The benchmark table: one row per case, eventswarm beside its floor and its peer."""
    lines = [
        "| case | N | T [s] | eventswarm [s] | floor [s] | lock-step [s] | eventswarm / floor "
        "| eventswarm / lock-step | events (eventswarm = floor) | peak [MB] "
        "| receivers per packet | cost [µs/robot·s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ls, fl = r.get("lockstep_best"), r.get("floor_best")
        events = "" if r.get("events") is None else f"{r['events']:,}"
        if r.get("floor_events") is not None:
            same = "=" if r["events"] == r["floor_events"] else "≠"
            events += f" {same} {r['floor_events']:,}"
        lines.append(
            f"| {r['case']} | {r['n']} | {r['duration']:g} | {r['best']:.2f} | "
            f"{'' if fl is None else f'{fl:.2f}'} | {'' if ls is None else f'{ls:.2f}'} | "
            f"{_ratio(r['best'], fl)} | {_ratio(r['best'], ls)} | "
            f"{events} | {r['peak_mb']:.0f} | "
            f"{_fmt(r.get('receivers_per_packet'), '.1f')} | {r['cost_us_per_robot_s']:.2f} |"
        )
    return lines


def verdicts(by: dict[str, dict]) -> dict[str, tuple[float, float]]:
    """Each figure of the issue's "done when" that this benchmark measures, with its limit."""
    point = by["point"]
    ratios = {
        "point, N = 157: eventswarm / floor": (point["best"] / point["floor_best"], 1.5),
        "point, N = 157: eventswarm / lock-step": (point["best"] / point["lockstep_best"], 1.5),
        "collisions and half-duplex / ideal channel (point)": (
            by["point+collisions"]["best"] / point["best"],
            1.5,
        ),
        "disc bodies / point bodies": (by["paper-obstacle"]["best"] / point["best"], 1.5),
        "disc: collisions and half-duplex / ideal channel": (
            by["disc+collisions"]["best"] / by["paper-obstacle"]["best"],
            1.5,
        ),
    }
    if "scaled-10000" in by:
        big = by["scaled-10000"]
        ratios["N = 10,000: eventswarm / floor"] = (big["best"] / big["floor_best"], 1.5)
        ratios["N = 10,000: eventswarm / lock-step"] = (big["best"] / big["lockstep_best"], 1.5)
        ratios["N = 10,000: peak memory [GB]"] = (big["peak_mb"] / 1024.0, 2.0)
        ratios["cost per robot-second, N = 10,000 / N = 157"] = (
            big["cost_us_per_robot_s"] / point["cost_us_per_robot_s"],
            1.5,
        )
    huge = by.get(f"scaled-{BIG_N}")
    if huge is not None:
        ratios["N = 100,000: peak memory [GB]"] = (huge["peak_mb"] / 1024.0, 4.0)
        ratios["cost per robot-second, N = 100,000 / N = 157"] = (
            huge["cost_us_per_robot_s"] / point["cost_us_per_robot_s"],
            1.5,
        )
    return ratios


def big_block(r: dict, base: dict) -> str:
    """The 100,000-robot run: what it cost beside N = 157, its trips over time, its run directory."""
    per = ", ".join(f"{x:g}" for x in r["round_trips_per_100s"])
    first, back = r["first_at_target_s"], r["first_back_at_nest_s"]
    lines = [
        "| quantity | value |",
        "| --- | --- |",
        f"| N, T | {r['n']:,}, {r['duration']:g} s |",
        f"| wall time of the run | {r['best']:.0f} s |",
        f"| peak memory (ru_maxrss) | {r['peak_mb'] / 1024.0:.2f} GB |",
        f"| cost per robot-second | {r['cost_us_per_robot_s']:.2f} µs, "
        f"{r['cost_us_per_robot_s'] / base['cost_us_per_robot_s']:.2f}× that of N = 157 "
        f"({base['cost_us_per_robot_s']:.2f} µs, the `point` row of the table) |",
        f"| first forager in 𝒯, first back in 𝒮 | "
        f"{'never' if first is None else f'{first:.0f} s'}, "
        f"{'never' if back is None else f'{back:.0f} s'} |",
        f"| round trips per 100 s | {per} ({r['round_trips']:g} in all) |",
        f"| writing the run directory (`eventswarm.api.write_run`, with final.png and "
        f"snapshots.npz) | {r['write_run_s']:.1f} s, {r['run_dir_mb']:.0f} MB |",
    ]
    if r.get("floor_best") is not None:
        lines.append(f"| its floor | {r['floor_best']:.0f} s |")
    if r.get("lockstep_best") is not None:
        lines.append(f"| its lock-step peer | {r['lockstep_best']:.0f} s |")
    return "\n".join(lines)


def _big_row(path: Path, duration: float) -> dict:
    """The row of the 100,000-robot case from the output of its child (or, cut short, its stderr).

    A child cut short before its floor and peer were done left only what it had printed to
    stderr: eventswarm's wall time, memory, trips and run directory.
    """
    lines = [json.loads(x) for x in path.read_text().strip().splitlines()]
    if "best" in lines[-1]:
        return lines[-1]
    last = {k: v for line in lines for k, v in line.items()}
    if "floor_walls" in last:
        last["floor_best"] = min(last["floor_walls"])
    sc = case_scenario(last["case"], duration)
    best = min(last["walls"])
    out = {"n": sc.swarm.n, "duration": sc.run.duration, "best": best, "lockstep_best": None}
    out["cost_us_per_robot_s"] = best / (sc.swarm.n * sc.run.duration) * 1e6
    return {**out, **last}


def _arguments() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="N = 157 cases only")
    ap.add_argument(
        "--big", action="store_true", help=f"add the scaled-{BIG_N} case (long: see the docstring)"
    )
    ap.add_argument(
        "--big-duration",
        type=float,
        default=BIG_T,
        help=f"T of the scaled-{BIG_N} case [s] (default {BIG_T:g})",
    )
    ap.add_argument(
        "--big-row",
        type=Path,
        default=None,
        help=f"take the scaled-{BIG_N} row from this file (the JSON line of an earlier --big run)",
    )
    ap.add_argument(
        "--rows",
        type=Path,
        default=None,
        help="run nothing: write the table, figure and JSON from the file an earlier --json wrote",
    )
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument(
        "--markdown",
        type=Path,
        default=None,
        help="write the table into this file's benchmark block",
    )
    ap.add_argument(
        "--onset",
        nargs=2,
        type=float,
        metavar=("N", "T"),
        default=None,
        help="run nothing else: print when the scaled-N world first forages in T seconds",
    )
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--no-lockstep", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--write-dir", action="store_true", help=argparse.SUPPRESS)
    return ap.parse_args()


def measure(args: argparse.Namespace) -> dict:
    """Run every case, each in its own process, and the compile times: the benchmark's record."""
    cases = ["point", "point-open", "point+collisions", "paper-obstacle", "disc+collisions"]
    if not args.quick:
        cases += [f"scaled-{n}" for n in SCALED_N]
    if args.big and args.big_row is None:
        cases.append(f"scaled-{BIG_N}")
    print(
        f"Python {platform.python_version()} on {platform.machine()}, best of {args.repeats}, one core per case"
    )
    load_start = os.getloadavg()[0]
    started = time.perf_counter()
    rows = []
    for case in cases:
        big = case == f"scaled-{BIG_N}"
        rows.append(
            run_case(
                case,
                1 if big else args.repeats,
                lockstep=case not in ("paper-obstacle", "disc+collisions"),
                write_dir=big,
                big_duration=args.big_duration,
            )
        )
        print(f"  {case:18s} done: {rows[-1]['best']:.2f} s", file=sys.stderr)
    cases_s = time.perf_counter() - started
    first, again, said = compile_times()
    return {
        "python": platform.python_version(),
        "repeats": args.repeats,
        "rows": rows,
        "compile_first_s": first,
        "compile_cached_s": again,
        "compile_said": said,
        "load_average": [load_start, os.getloadavg()[0]],
        "cases_s": cases_s,
    }


def report(saved: dict) -> list[str]:
    """The benchmark block: the table, each verdict, the compile times, the 100,000-robot run."""
    rows = saved["rows"]
    by = {r["case"]: r for r in rows}
    lines = table(rows)
    ratios = verdicts(by)
    saved["ratios"] = ratios
    lines.append("")
    lines += [
        f"- {k}: {v:.2f} (at most {lim:g}: {'met' if v <= lim else 'not met'})"
        for k, (v, lim) in ratios.items()
    ]
    said = saved.get("compile_said", True)
    lines.append(
        f"- first run after an install (empty kernel cache): {saved['compile_first_s']:.1f} s to"
        f" import eventswarm and compile its kernels{', announced on stderr' if said else ''};"
        f" every later run imports it and loads the kernels in {saved['compile_cached_s']:.2f} s"
    )
    tail = f"- Python {saved['python']}, best of {saved.get('repeats', 3)}"
    if f"scaled-{BIG_N}" in by:
        tail += f" (scaled-{BIG_N}: one run)"
    if "load_average" in saved:
        start, end = saved["load_average"]
        tail += (
            f"; load average {start:.1f} at the start and {end:.1f} at the end ({os.cpu_count()}"
            f" cores); {saved['cases_s']:.0f} s for the cases"
        )
    lines.append(tail)
    return lines


def main() -> None:
    args = _arguments()
    if args.child:
        _child(args.child, args.repeats, not args.no_lockstep, args.write_dir, args.big_duration)
        return
    if args.onset is not None:
        from eventswarm.run import simulate

        n, duration = int(args.onset[0]), args.onset[1]
        res = simulate(scaled_world(n, duration, snapshot_every=BIG_SNAPSHOT_EVERY), 0)
        print(json.dumps({"n": n, "duration": duration, **_trips_over_time(res)}))
        return
    saved = json.loads(args.rows.read_text()) if args.rows is not None else measure(args)
    if args.big_row is not None:
        big = _big_row(args.big_row, args.big_duration)
        saved["rows"] = [r for r in saved["rows"] if r["case"] != big["case"]] + [big]
    lines = report(saved)
    print("\n".join(lines))
    if args.markdown:
        replace_block(args.markdown, "benchmark", "\n".join(lines))
        by = {r["case"]: r for r in saved["rows"]}
        if f"scaled-{BIG_N}" in by and "point" in by:
            replace_block(args.markdown, "big-world", big_block(by[f"scaled-{BIG_N}"], by["point"]))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(saved, indent=2) + "\n")
    if args.plot:
        plot(saved["rows"], args.plot)


if __name__ == "__main__":
    main()
