"""Digests of every output of a set of runs, to show that a change leaves results bit for bit.

The runs: the default run of every shipped scenario file (seed 0), and, from every shipped
study, the first and last point of each of its grids at the study's first seed (which covers
each fault kind, the extensions, the radio's loss, collisions and noise, and disc bodies). Each
run's metrics, time series, trip log, per-robot table, beacon record and snapshots are hashed
column by column (all but the run's wall-clock time).

    python analysis/bit_identity.py --out before.json            # record
    python analysis/bit_identity.py --compare before.json        # check: exit 1 on any change
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import eventswarm as es
from eventswarm.studies.runs import expand, scenario_of
from eventswarm.studies.study import is_study_file, load_study

ROOT = Path(__file__).resolve().parent.parent
WALL_CLOCK = {"sim.wall_s"}


def _hash_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _hash_frame(frame: pd.DataFrame | None) -> dict[str, str] | None:
    if frame is None:
        return None
    out = {}
    for name in frame.columns:
        values = frame[name].to_numpy()
        data = repr(values.tolist()).encode() if values.dtype == object else values.tobytes()
        out[str(name)] = hashlib.sha256(str(values.dtype).encode() + data).hexdigest()[:16]
    return out


def digest(result: Any) -> dict[str, Any]:
    """Return the digests of one :class:`eventswarm.RunResult`."""
    # The wall-clock time of the run is the one output that is not a result.
    metrics = {k: v for k, v in result.metrics.items() if k not in WALL_CLOCK}
    snaps = {
        k: _hash_bytes(np.ascontiguousarray(v).tobytes())
        for k, v in sorted(result.snapshots.items())
    }
    return {
        "metrics": _hash_bytes(json.dumps(metrics, sort_keys=True).encode()),
        "timeseries": _hash_frame(result.timeseries),
        "trips": _hash_frame(result.trips),
        "robots": _hash_frame(result.robots),
        "beacons": _hash_frame(result.beacons),
        "snapshots": snaps,
    }


def cases() -> list[tuple[str, Any, int]]:
    """Every case: its name, its scenario and its seed."""
    out = []
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        if not is_study_file(path):
            sc, _ = es.load_scenario(path)
            out.append((path.stem, sc, 0))
            continue
        runs, _ = expand(load_study(path))
        seed = runs[0].seed
        for grid in dict.fromkeys(r.grid for r in runs):
            points = [r for r in runs if r.grid == grid and r.seed == seed]
            for r in dict.fromkeys([points[0].run_id, points[-1].run_id]):
                run = next(p for p in points if p.run_id == r)
                out.append((f"{path.stem}/{run.run_id}", scenario_of(run), run.seed))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", type=Path, help="write the digests here")
    group.add_argument("--compare", type=Path, help="compare with digests written before")
    args = parser.parse_args(argv)
    found = {}
    for name, sc, seed in cases():
        found[name] = digest(es.simulate(sc, seed))
        print(name, file=sys.stderr, flush=True)
    if args.out:
        args.out.write_text(json.dumps(found, indent=1, sort_keys=True) + "\n")
        print(f"{len(found)} runs recorded in {args.out}")
        return 0
    before = json.loads(args.compare.read_text())
    # A run of a scenario or study added since the record has nothing to equal: it is new,
    # not changed; one recorded and no longer run is gone.
    changed = [n for n in sorted(set(before) & set(found)) if before[n] != found[n]]
    new, gone = sorted(set(found) - set(before)), sorted(set(before) - set(found))
    for label, names in (("changed", changed), ("new", new), ("gone", gone)):
        for name in names:
            print(f"{label}: {name}")
    print(f"{len(found)} runs; {len(changed)} changed, {len(new)} new, {len(gone)} gone")
    return 1 if changed or gone else 0


if __name__ == "__main__":
    raise SystemExit(main())
