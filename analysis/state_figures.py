"""Regenerate the swarm-state pictures of the docs (like the paper's Figs. 1b and 2b).

Usage::

    python analysis/state_figures.py --docs   # into the repository's docs/img
    python analysis/state_figures.py          # into analysis-out/state-figures/docs/img

Runs ``paper-obstacle`` and ``paper-open`` (seed 0) and writes
``docs/img/<scenario>-t<time>.png`` at t = 50 s and t = 400 s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from docblock import add_output_options, output_root

import eventswarm as es

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    add_output_options(ap, "state-figures")
    out = output_root(ap.parse_args()) / "docs" / "img"
    for name in ("paper-obstacle", "paper-open"):
        sc, _ = es.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        result = es.simulate(sc, 0)
        times = result.snapshots["t"]
        for t in (50.0, 400.0):
            k = int(np.argmin(np.abs(times - t)))
            path = es.plot_state(
                sc, result.snapshots, k, out / f"{name}-t{int(times[k])}.png", seed=0
            )
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
