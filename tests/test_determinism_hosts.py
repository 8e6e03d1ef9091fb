"""Same seed, same bits, whatever BLAS kernel, SIMD path or thread count the host picks.

Each case runs the recorded default runs (``tests/data/baseline_metrics.json``) in a
fresh interpreter (this file run as a script) under one setting that a different x86 host would make for itself:
OpenBLAS's kernel for another processor (``OPENBLAS_CORETYPE``), another thread count,
numpy's dispatch without AVX2/FMA (``NPY_DISABLE_CPU_FEATURES``), and, in the slow
set, numba's kernels compiled for a generic x86-64 without AVX or FMA. The whole of
every run (its metrics but the wall time, and every table and snapshot array) must be
the same as this process's, bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent

BASELINE = ROOT / "tests" / "data" / "baseline_metrics.json"


def digests() -> dict[str, dict]:
    """Every recorded run: its metrics but the wall time, and a digest of all its outputs."""
    import eventswarm as es

    out = {}
    for case in json.loads(BASELINE.read_text()):
        scenario, _ = es.load_scenario(case["scenario"], case["set"])
        result = es.simulate(scenario, seed=case["seed"])
        metrics = {k: v for k, v in result.metrics.items() if k != "sim.wall_s"}
        h = hashlib.sha256(json.dumps(metrics, sort_keys=True).encode())
        for table in (result.timeseries, result.trips, result.robots, result.beacons):
            if table is not None:
                h.update(table.to_csv(float_format="%.17g").encode())  # 17 digits: every bit
        for name in sorted(result.snapshots):
            h.update(name.encode() + np.ascontiguousarray(result.snapshots[name]).tobytes())
        out[f"{case['scenario']}-{case['seed']}"] = {"digest": h.hexdigest(), "metrics": metrics}
    return out


def _run_child(env_extra: dict[str, str], tmp: Path) -> dict[str, dict]:
    env = {**os.environ, **env_extra}
    proc = subprocess.run(
        [sys.executable, __file__],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def reference() -> dict[str, dict]:
    return digests()


def _has_x86_v3() -> bool:
    from numpy._core._multiarray_umath import __cpu_features__ as feats

    return bool(feats.get("AVX2")) and bool(feats.get("FMA3"))


SETTINGS = [
    {"OPENBLAS_CORETYPE": "Prescott"},
    {"OPENBLAS_CORETYPE": "Sandybridge", "OPENBLAS_NUM_THREADS": "1"},
    {"OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2"},
]


@pytest.mark.parametrize(
    "setting", SETTINGS, ids=lambda s: ",".join(f"{k}={v}" for k, v in s.items())
)
def test_blas_kernels_and_threads_reach_no_result(setting, reference, tmp_path):
    got = _run_child(setting, tmp_path)
    assert got.keys() == reference.keys()
    for case, ref in reference.items():
        assert got[case]["metrics"] == ref["metrics"], case
        assert got[case]["digest"] == ref["digest"], case


@pytest.mark.skipif(not _has_x86_v3(), reason="this processor has no AVX2/FMA paths to turn off")
def test_numpy_simd_paths_reach_no_result(reference, tmp_path):
    got = _run_child({"NPY_DISABLE_CPU_FEATURES": "X86_V3"}, tmp_path)
    assert got == reference


def test_the_reference_is_the_recorded_baseline(reference):
    # The child's metrics are the recorded ones: the comparison above is against the
    # same bits every host must give, not against whatever this host happens to give.
    for case in json.loads(BASELINE.read_text()):
        got = reference[f"{case['scenario']}-{case['seed']}"]["metrics"]
        assert {k: got[k] for k in case["metrics"]} == case["metrics"], case["scenario"]


@pytest.mark.slow
def test_kernels_compiled_for_a_generic_x86_reach_no_result(reference, tmp_path):
    # A cold compile for another target (no AVX, no FMA): about a minute.
    got = _run_child(
        {"NUMBA_CPU_NAME": "generic", "NUMBA_CACHE_DIR": str(tmp_path / "nb")}, tmp_path
    )
    assert got == reference


if __name__ == "__main__":
    print(json.dumps(digests()))
