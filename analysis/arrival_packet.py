"""The arrival packet's velocity: its share of the packets, the u field at the goals, the delay.

On a switch at 𝒮 or 𝒯 the forager's packet is tagged with its new state; by Algorithm 2
read literally (``algorithm.arrival_velocity = "inbound"``) it carries the velocity that
brought it in, which eq:nupdate turns, with its minus sign, into a push of u^{F₂} around 𝒯
(u^{F₁} around 𝒮) *away* from the goal. :func:`arrival_table` compares the three readings
on runs of ``analysis/long_runs.py`` (which calls it):

- the share of the F₂ (F₁) packets that are arrival packets in the first 400 s: the
  F₁ → F₂ (F₂ → F₁) switches over the robot·seconds spent in F₂ (F₁), one packet per
  τ = 1 s;
- the direction of u^{F₂} at the beacons within δ of 𝒯's edge, as the mean cosine of the
  angle between u^{F₂} and the line from the beacon to 𝒯's centre (1: pointing at 𝒯), and
  of u^{F₁} around 𝒮 likewise, at t = 400 s and at T;
- the forager navigation delay over [t_conv, 400 s] and the trip rate at the end.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from study_runs import spread

import eventswarm as es


def state_time(trips: pd.DataFrame, horizon: float) -> dict[int, float]:
    """Robot·seconds spent in F₁ and in F₂ up to ``horizon``, from the trip log."""
    total = {es.F1: 0.0, es.F2: 0.0}
    for _, g in trips.sort_values(["robot", "t"], kind="stable").groupby("robot"):
        t = np.append(g.t.to_numpy(dtype=float), horizon)
        for k, s in enumerate(g["to"].to_numpy()):
            if s in total:
                total[int(s)] += t[k + 1] - t[k]
    return total


def arrival_shares(trips: pd.DataFrame, horizon: float) -> tuple[float, float]:
    """Share of the F₂ packets and of the F₁ packets that are arrival packets (τ = 1 s)."""
    time = state_time(trips, horizon)
    into_f2 = int(((trips["from"] == es.F1) & (trips["to"] == es.F2)).sum())
    into_f1 = int(((trips["from"] == es.F2) & (trips["to"] == es.F1)).sum())
    return into_f2 / time[es.F2], into_f1 / time[es.F1]


def goal_cosines(d: Path, at: float) -> tuple[float, float]:
    """Mean cosine of u^{F₂} towards 𝒯 and of u^{F₁} towards 𝒮 at the beacons near each."""
    res = es.read_run(d)
    sc, snaps = res.scenario, res.snapshots
    k = int(np.argmin(np.abs(snaps["t"] - at)))
    pos, state, u = snaps["pos"][k], snaps["state"][k], snaps["guides"][k]
    out = []
    for centre, radius, s in (
        (sc.target.center, sc.target.radius, es.F2),
        (sc.nest.center, sc.nest.radius, es.F1),
    ):
        to = np.asarray(centre, dtype=float) - pos
        dist = np.hypot(to[:, 0], to[:, 1])
        g = u[:, s - 1]
        norm = np.hypot(g[:, 0], g[:, 1])
        near = (state == es.BEACON) & (dist <= radius + sc.radio.range) & (norm > 0) & (dist > 0)
        cos = (g[near] * to[near]).sum(axis=1) / (norm[near] * dist[near])
        out.append(float(cos.mean()) if cos.size else math.nan)
    return out[0], out[1]


def arrival_table(rows: pd.DataFrame) -> str:
    """Median [IQR] over seeds of the measures above, one line per reading of the packet."""
    keep = rows[
        rows.key.isin(["defaults", "arrival_velocity = none", "arrival_velocity = outbound"])
    ]
    lines = [
        "| arrival packet's ṽ | F₂ packets that are arrivals, 0–400 s | F₁ packets that are arrivals, 0–400 s "
        "| u^{F₂} towards 𝒯, 400 s | u^{F₁} towards 𝒮, 400 s | u^{F₂} towards 𝒯, T "
        "| u^{F₁} towards 𝒮, T | delay at 400 s [s] | round trips per 100 s, 1900–2000 s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for key, g in keep.groupby("key", sort=False):
        m = []
        for r in g.itertuples(index=False):
            trips = pd.read_parquet(r.dir / "trips.parquet")
            horizon = float(r.ends[-1])
            f2, f1 = arrival_shares(trips[trips.t <= 400.0], 400.0)
            c400 = goal_cosines(r.dir, 400.0)
            c_t = goal_cosines(r.dir, horizon)
            m.append((100 * f2, 100 * f1, *c400, *c_t, r.delay_400, r.rates[-1]))
        df = pd.DataFrame(m)
        name = "inbound (default)" if key == "defaults" else key.split(" = ")[1]
        cells = [spread(df[0], 1) + " %", spread(df[1], 1) + " %"]
        cells += [spread(df[j], 2) for j in range(2, 6)]
        cells += [spread(df[6], 0), spread(df[7], 0)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
