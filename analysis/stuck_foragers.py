"""Where the foragers of a long run are stuck, what they hear and the guidance they get.

For a run directory written with snapshots (``eventswarm run ... `` or a sweep with
``--snapshots``), at each chosen snapshot time it splits the foragers into *stalled*
(no arrival in 𝒮 or 𝒯 for ``--window`` seconds, the rule of ``foragers.stalled``) and
*active*, and reports for each group: how many, their states, the densest 0.25 m cell and
how many stalled foragers sit in it, how many beacons are within δ, the largest weight
ω^{s̄} heard (the weight of the opposite state, which steers a forager in state s), the
share whose guidance is undefined (no ω^{s̄} ≥ ``algorithm.w_min``) or tiny (largest
ω^{s̄} below 0.01), the share heading within 0.3 rad of ±π/2, and the median time since
their last arrival. The guidance is that of :func:`eventswarm.model.equations.guidance`
from the snapshot's beacons within δ, without the noise μ; "toward goal" is the median
cosine between it and the straight line to the centre of the region sought (𝒯 for F₁, 𝒮
for F₂), which is the way to go near that region.

    python analysis/stuck_foragers.py RUN_DIR [RUN_DIR ...] [--at 400 1200 2000]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

import eventswarm as es

TINY = 0.01

#: Side of the cells in which crowding is counted [m].
CELL = 0.25


def last_arrival(trips: pd.DataFrame, n: int, t: float) -> np.ndarray:
    """Time of each robot's last log entry into F₁/F₂ up to ``t`` (release, retirement or arrival)."""
    log = trips[(trips.t <= t) & trips["to"].isin([es.F1, es.F2])]
    out = np.full(n, -math.inf)
    last = log.groupby("robot").t.max()
    out[last.index.to_numpy()] = last.to_numpy()
    return out


def hearing(
    snap: dict[str, np.ndarray], f: int, delta: float, w_min: float, goals: np.ndarray
) -> dict[str, float]:
    """What forager ``f`` hears at the snapshot: beacons within δ, largest ω^{s̄}, its guidance.

    ``goals`` holds the centres of 𝒯 and 𝒮 (rows 0 and 1): the region sought in F₁ and F₂.
    """
    goal = goals[int(snap["state"][f]) - 1]
    pos, state = snap["pos"], snap["state"]
    beacons = np.flatnonzero(state == es.BEACON)
    near = beacons[np.hypot(*(pos[beacons] - pos[f]).T) <= delta]
    opp = 3 - int(state[f])  # s̄, whose weights and guides steer a forager in state s
    w = snap["weights"][near, opp - 1]
    u = snap["guides"][near, opp - 1]
    g = es.equations.guidance(list(w), [tuple(v) for v in u], 1.0, w_min) if near.size else None
    raw = (w[:, None] * u).sum(axis=0) if near.size else np.zeros(2)
    return {
        "beacons": float(near.size),
        "w_max": float(w.max()) if near.size else 0.0,
        "undefined": float(g is None),
        "g_norm": float(np.hypot(*raw)),
        "g_dir": math.nan if g is None else math.atan2(g[1], g[0]),
        "toward": math.nan if g is None else _cos_to(g, pos[f], goal),
    }


def _cos_to(v: tuple[float, float], x: np.ndarray, goal: np.ndarray) -> float:
    """Cosine of the angle between ``v`` and the direction from ``x`` to ``goal``."""
    d = goal - x
    return float((v[0] * d[0] + v[1] * d[1]) / (math.hypot(*v) * math.hypot(*d) + 1e-300))


def groups(run_dir: Path, at: float, window: float) -> list[dict[str, object]]:
    """One row per group (stalled, active) of the foragers of ``run_dir`` at snapshot time ``at``."""
    res = es.read_run(run_dir)
    sc = res.scenario
    snaps = res.snapshots
    k = int(np.argmin(np.abs(snaps["t"] - at)))
    t = float(snaps["t"][k])
    snap = {key: snaps[key][k] for key in ("pos", "state", "weights", "guides", "heading")}
    state = snap["state"]
    goals = np.array([sc.target.center, sc.nest.center], dtype=float)
    foragers = np.flatnonzero((state == es.F1) | (state == es.F2))
    since = t - last_arrival(res.trips, sc.swarm.n, t)[foragers]
    stalled = since > window
    rows = []
    for name, sel in (("stalled", stalled), ("active", ~stalled)):
        ids = foragers[sel]
        heard = pd.DataFrame(
            [hearing(snap, int(f), sc.radio.range, sc.algorithm.w_min, goals) for f in ids],
            columns=["beacons", "w_max", "undefined", "g_norm", "g_dir", "toward"],
        )
        cells = np.floor(snap["pos"][ids] / CELL).astype(int)
        if ids.size:
            uniq, count = np.unique(cells, axis=0, return_counts=True)
            top = int(np.argmax(count))
            cell = f"({(uniq[top, 0] + 0.5) * CELL:.2f}, {(uniq[top, 1] + 0.5) * CELL:.2f}): {count[top]}"
        else:
            cell = "-"
        vertical = np.abs(np.abs(snap["heading"][ids]) - math.pi / 2) < 0.3
        rows.append(
            {
                "run": f"{sc.name}, {sc.motion.body}, seed {res.seed}",
                "t": t,
                "group": name,
                "foragers": int(ids.size),
                "F2 share": float(np.mean(state[ids] == es.F2)) if ids.size else math.nan,
                "densest cell": cell,
                "beacons in range": float(heard.beacons.median()) if ids.size else math.nan,
                "median max ω^s̄": float(heard.w_max.median()) if ids.size else math.nan,
                "undefined": float(heard.undefined.mean()) if ids.size else math.nan,
                "tiny (< 0.01)": float(np.mean((heard.w_max < TINY) & (heard.undefined == 0)))
                if ids.size
                else math.nan,
                "guidance toward goal (median cos)": float(heard.toward.median())
                if ids.size
                else math.nan,
                "heading ±π/2": float(np.mean(vertical)) if ids.size else math.nan,
                "median since arrival [s]": float(np.median(since[sel])) if ids.size else math.nan,
            }
        )
    return rows


def table(rows: list[dict[str, object]]) -> str:
    """A markdown table of :func:`groups` rows."""
    df = pd.DataFrame(rows)
    head = "| " + " | ".join(df.columns) + " |\n| " + " | ".join("---" for _ in df.columns) + " |"
    lines = [head]
    for _, r in df.iterrows():
        cells = [f"{v:.3g}" if isinstance(v, float) else str(v) for v in r]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the table for the run directories given."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--at", nargs="+", type=float, default=[2000.0])
    p.add_argument("--window", type=float, default=100.0)
    args = p.parse_args()
    rows = [r for d in args.runs for at in args.at for r in groups(d, at, args.window)]
    print(table(rows))


if __name__ == "__main__":
    main()
