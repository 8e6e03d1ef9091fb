"""Inputs that crashed after validation or never ended: refused by `validate`, one line, exit 2."""

from __future__ import annotations

import json

import pytest
from helpers import OPEN, SCENARIOS

from eventswarm.cli import main

SMALL = ["--set", "swarm.n=10", "--set", "run.duration=10"]


def _call(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, [line for line in err.splitlines() if "warning:" not in line]


def _circle(k: int) -> str:
    import math

    points = [
        [
            round(1.5 + 0.3 * math.cos(2 * math.pi * i / k), 6),
            round(1.25 + 0.3 * math.sin(2 * math.pi * i / k), 6),
        ]
        for i in range(k)
    ]
    return f"arena.obstacles=[{{ polygon = {json.dumps(points)} }}]"


CASES = {
    "arena of 1e300 m": (["arena.width=1e300"], "cells of radio.range/2"),
    "snapshots every microsecond": (
        ["run.snapshot_every=1e-6"],
        "run.snapshot_every: must be >= motion.dt",
    ),
    "samples every microsecond": (
        ["run.sample_every=1e-6"],
        "run.sample_every: must be >= motion.dt",
    ),
    "failure rate 1e300": (
        ['faults=[{ kind = "failures", at = 1.0, rate = 1e300 }]'],
        "faults[0].rate: must be <= 1/clock.tau",
    ),
    "csma without backoff": (["radio.csma=true", "radio.backoff=0"], "radio.backoff: must be > 0"),
    "a billion retries": (
        ["radio.csma=true", "radio.max_retries=1000000000"],
        "radio.max_retries: at most",
    ),
    "1e9 entropy samples": (["run.entropy_samples=1000000000"], "run.entropy_samples: at most"),
    "dt of 1e-9": (
        ["motion.dt=1e-9", "run.sample_every=1", "run.snapshot_every=1"],
        "motion steps",
    ),
    "tau of 1e-9": (["clock.tau=1e-9"], "robot cycles"),
    "T of 1e12": (["run.duration=1e12"], "robot cycles"),
    "snapshots filling memory": (
        ["swarm.n=1000", "run.duration=1e6", "run.snapshot_every=0.05"],
        "of memory, more than",
    ),
    "4,000-vertex obstacle": ([_circle(4000)], "4,000 vertices in all; at most 1,000"),
    # Sizes whose cell count overflows a float, or whose half range is 0.0.
    "arena of 1e300 x 1e300 m": (
        ["arena.width=1e300", "arena.height=1e300"],
        "more than 1e+300 cells of radio.range/2",
    ),
    "arena of 1e308 m": (["arena.width=1e308"], "more than 1e+300 cells of radio.range/2"),
    "range of 1e-300 m": (["radio.range=1e-300"], "more than 1e+300 cells of radio.range/2"),
    "range of 1e-320 m": (["radio.range=1e-320"], "more than 1e+300 cells of radio.range/2"),
    "range of 5e-324 m": (["radio.range=5e-324"], "cells of radio.range/2 = 0 m"),
    "range of 1e-4 m": (["radio.range=1e-4"], "3e+09 cells of radio.range/2"),
    "a 20,000-character description": (
        ["description=" + "x" * 20_000],
        "description: at most 10,000 characters, got 20,000",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_validate_refuses_what_cannot_run(capsys, case):
    sets, message = CASES[case]
    argv = ["validate", OPEN, *SMALL]
    for s in sets:
        argv += ["--set", s]
    code, out, err = _call(capsys, *argv)
    assert code == 2 and out == "" and len(err) == 1, err
    assert err[0].startswith("eventswarm: error: ") and message in err[0], err[0]


def test_the_papers_scenarios_stay_valid(capsys):
    for name in ("paper-open", "paper-obstacle"):
        code, _, err = _call(capsys, "validate", str(SCENARIOS / f"{name}.toml"))
        assert code == 0, err
    code, _, err = _call(capsys, "validate", str(SCENARIOS / "paper-study.toml"))
    assert code == 0, err


SWEEP = ["sweep", OPEN, *SMALL, "--no-progress"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--seeds", "18446744073709551616,1"], "seeds: must be from 0 to 2**63 - 1"),
        (["--seeds", "99999999999"], "seeds: at most 100,000 seeds"),
        (["--seeds", "-1"], "seeds: a count must be >= 1, got -1"),
        (
            ["--grid", "swarm.n=" + ",".join(map(str, range(10, 1010))), "--seeds", "101"],
            "the study has 101,000 runs",
        ),
        (
            [
                "--grid",
                "swarm.n=" + ",".join(map(str, range(10, 1010))),
                "--grid",
                "radio.loss=" + ",".join(str(i / 1000) for i in range(1000)),
            ],
            "the study has 1,000,000 grid points",
        ),
        (["--scheduler", "tcp://127.0.0.1:9", "--timeout", "nan"], "--timeout: must be a finite"),
    ],
)
def test_sweep_inputs_refused_before_anything_runs(capsys, tmp_path, argv, message):
    out = tmp_path / "study"
    code, text, err = _call(capsys, *SWEEP, *argv, "--out", str(out))
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_study_file_mistakes(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(f'[study]\nscenario = "{OPEN}"\nseeds = "3"\n')
    code, _, err = _call(capsys, "validate", str(study))
    assert code == 2 and "study.seeds: expected a count or a list of integers" in err[0]
    code, _, err = _call(capsys, "run", str(SCENARIOS / "robustness-study.toml"))
    assert code == 2 and "is a study file" in err[-1] and "eventswarm sweep" in err[-1]


def test_deeply_nested_toml_is_one_line(capsys, tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    code, _, err = _call(capsys, "validate", str(deep))
    assert code == 2 and err == [f"eventswarm: error: {deep}: tables or arrays nested too deeply"]
    # Tables nested by a dotted header: the parser takes them, the copy recursed once a level.
    deep.write_text("[" + ".".join(["a"] * 5000) + "]\nx = 1\n")
    code, _, err = _call(capsys, "validate", str(deep))
    assert code == 2 and err == [
        f"eventswarm: error: {deep}: tables or arrays nested too deeply (more than 32 levels)"
    ]


def test_discs_that_cannot_fit_are_warned_of():
    from eventswarm.config.scenario import load_scenario

    _, warns = load_scenario(OPEN, ["swarm.n=200", "motion.diameter=0.5"])
    assert any("most robots will never be released" in w for w in warns), warns
    _, warns = load_scenario(OPEN)
    assert not any("never be released" in w for w in warns)


def test_a_huge_scenario_file_is_refused_before_it_is_parsed(capsys, tmp_path):
    # A 50 MB description took 49 s to parse and validate; it is refused unread.
    big = tmp_path / "desc.toml"
    big.write_text('description = "' + "x" * 50_000_000 + '"\n')
    code, _, err = _call(capsys, "validate", str(big))
    assert code == 2 and err == [
        f"eventswarm: error: {big}: larger than 1,000,000 bytes; not a scenario file "
        "(parsing it would take minutes)"
    ]


def test_a_study_of_too_many_grid_points_is_refused_before_it_is_expanded(capsys, tmp_path):
    # 10,000 grid points x 10 seeds took over a minute to validate (a scenario per point).
    study = tmp_path / "study.toml"
    values = ",".join(str(i) for i in range(10, 10_010))
    study.write_text(
        f'[study]\nscenario = "{OPEN}"\nseeds = 10\n[[study.grid]]\n"swarm.n" = [{values}]\n'
    )
    code, _, err = _call(capsys, "validate", str(study))
    assert code == 2 and len(err) == 1 and "the study has 10,000 grid points" in err[0], err


def test_seeds_of_a_float_in_a_study_file_are_one_line(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(f'[study]\nscenario = "{OPEN}"\nseeds = 2.0\n')
    code, _, err = _call(capsys, "validate", str(study))
    assert code == 2 and err == [
        f"eventswarm: error: {study}: study.seeds: expected a count or a list of integers, got 2.0"
    ]


def _limit_address_space(limit: int) -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def test_the_memory_bound_respects_the_address_space_limit(tmp_path):
    # 10^7 robots for 100 s: about 23 GiB. Under `ulimit -v` 6 GiB it passed validation and died
    # of a MemoryError; it is refused up front, naming the limit.
    import functools
    import subprocess
    import sys

    argv = [sys.executable, "-m", "eventswarm.cli", "validate", OPEN, "--set", "swarm.n=10000000"]
    argv += ["--set", "run.duration=100"]
    proc = subprocess.run(
        argv,
        capture_output=True,
        text=True,
        timeout=600,
        preexec_fn=functools.partial(_limit_address_space, 6 * 2**30),
    )
    err = [
        line
        for line in proc.stderr.splitlines()
        if "warning:" not in line and "compiling" not in line
    ]
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(err) == 1 and "more than the address-space limit (ulimit -v) left" in err[0], err


def test_the_memory_bound_reads_the_cgroup_limits(tmp_path):
    from eventswarm.config.bounds import memory_limits

    (tmp_path / "memory").mkdir()
    (tmp_path / "memory.max").write_text("max\n")  # v2, no limit
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert "the control group's memory limit" not in dict(memory_limits(tmp_path))
    (tmp_path / "memory.max").write_text("2147483648\n")
    assert dict(memory_limits(tmp_path))["the control group's memory limit"] == 2**31
    (tmp_path / "memory.max").unlink()
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("1073741824\n")  # v1
    assert dict(memory_limits(tmp_path))["the control group's memory limit"] == 2**30
