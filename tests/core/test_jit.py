"""Tests of the compile policy: where kernels are cached, and that they also run as plain Python."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import OPEN, ROOT, SCENARIOS

from eventswarm.core.jit import cache_dir

RUN = """
import json, sys
from eventswarm.run import simulate
from eventswarm.config.scenario import load_scenario
sc, _ = load_scenario(sys.argv[1], ["swarm.n=12", "run.duration=12", "motion.body=" + sys.argv[2]])
m = simulate(sc, 3).metrics
m.pop("sim.wall_s")
print(json.dumps(m, sort_keys=True))
"""


def test_cache_goes_next_to_a_writable_package(tmp_path: Path) -> None:
    got = cache_dir(tmp_path, env={}, writable=lambda p: True, digest="abc")
    assert got == str(tmp_path / "__pycache__" / "numba" / "abc")


def test_cache_falls_back_to_the_user_cache_for_a_read_only_package(tmp_path: Path) -> None:
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    package = tmp_path / "site-packages" / "eventswarm"
    got = cache_dir(package, env=env, writable=lambda p: False, digest="abc")
    assert got == str(tmp_path / "xdg" / "eventswarm" / "numba" / "abc")
    home = cache_dir(tmp_path, env={}, writable=lambda p: False, digest="abc")
    assert home == str(Path.home() / ".cache" / "eventswarm" / "numba" / "abc")


def test_a_change_to_any_module_starts_a_new_cache(tmp_path: Path) -> None:
    # Kernels compile in the equations of another module: numba alone would
    # not see a change there.
    (tmp_path / "algorithm.py").write_text("x = 1\n")
    (tmp_path / "event.py").write_text("y = 2\n")
    before = cache_dir(tmp_path, env={}, writable=lambda p: True)
    (tmp_path / "algorithm.py").write_text("x = 2\n")
    after = cache_dir(tmp_path, env={}, writable=lambda p: True)
    assert before != after
    assert cache_dir(tmp_path, env={}, writable=lambda p: True) == after
    # Modules in the subsystem folders count too.
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "equations.py").write_text("z = 3\n")
    assert cache_dir(tmp_path, env={}, writable=lambda p: True) != after


def test_kernels_cache_by_version_even_when_numba_was_imported_first() -> None:
    # numba reads its configuration when first imported: an earlier import must
    # not send the kernels to a cache that does not know the sources' version.
    code = (
        "import numba\n"
        "import eventswarm.swarm.env\n"
        "from eventswarm.core import jit\n"
        "from eventswarm.radio import rules as radio\n"
        "print(radio.send._cache._cache_file._index_path)\n"
        "print(jit.source_digest())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    index, digest = out
    assert f"{os.sep}{digest}{os.sep}" in index


def test_numba_cache_dir_set_by_the_user_wins(tmp_path: Path) -> None:
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "mine"), "XDG_CACHE_HOME": str(tmp_path)}
    assert cache_dir(tmp_path, env=env, writable=lambda p: False) == str(tmp_path / "mine")
    assert cache_dir(tmp_path, env=env, writable=lambda p: True) == str(tmp_path / "mine")


def _run(body: str, **env: str) -> tuple[dict, str]:
    proc = subprocess.run(
        [sys.executable, "-c", RUN, str(ROOT / "scenarios" / "paper-obstacle.toml"), body],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **env},
        timeout=600,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


@pytest.mark.parametrize("body", ["particle", pytest.param("disc", marks=pytest.mark.slow)])
def test_kernels_run_unchanged_as_python(body: str) -> None:
    """NUMBA_DISABLE_JIT=1 runs the same source as plain Python: the same run, the same metrics."""
    compiled, _ = _run(body)
    python, _ = _run(body, NUMBA_DISABLE_JIT="1")
    assert python == compiled
    assert compiled["sim.cycles"] > 0


@pytest.mark.slow
def test_first_run_compiles_once_and_says_so(tmp_path: Path) -> None:
    cache = str(tmp_path / "cache")
    first, err1 = _run("disc", NUMBA_CACHE_DIR=cache)
    assert "eventswarm: compiling" in err1
    second, err2 = _run("disc", NUMBA_CACHE_DIR=cache)
    assert "compiling" not in err2
    assert first == second


def test_direct_calls_the_one_compiled_version_and_gives_the_same_result() -> None:
    import numba

    from eventswarm.core.jit import direct

    @numba.njit("float64(float64, int64)")
    def scaled(x: float, k: int) -> float:
        return x * k + 0.5

    fast = direct(scaled)
    assert fast is not scaled
    assert fast(1.25, 3) == scaled(1.25, 3) == 4.25

    @numba.njit
    def twice(x: float) -> float:
        return 2 * x

    twice(1.0)
    twice(1)
    # Two compiled versions: which one a call needs is the dispatcher's choice.
    assert direct(twice) is twice

    def plain(x: float) -> float:
        return x

    assert direct(plain) is plain


def test_robot_events_skip_numba_dispatch() -> None:
    from eventswarm.core.jit import direct, warm_up
    from eventswarm.swarm.cycle import self_guided_cycle

    warm_up()
    if not getattr(self_guided_cycle, "signatures", None):
        pytest.skip("kernels run as Python")
    assert direct(self_guided_cycle) is not self_guided_cycle


def test_kernels_of_modules_imported_after_a_warm_up_are_warmed_by_the_next() -> None:
    import eventswarm.space.motion  # noqa: F401  (its kernels, warmed first)
    from eventswarm.core import jit

    jit.warm_up()

    @jit.kernel(warm=lambda: (2.0,))
    def later(x: float) -> float:
        return x + 1.0

    if not hasattr(later, "signatures"):
        pytest.skip("kernels run as Python")
    assert later.signatures == []
    jit.warm_up()
    assert len(later.signatures) == 1


RUN_IN_A_CHILD = [
    sys.executable,
    "-c",
    "from eventswarm.cli import main; main()",
    "run",
    str(SCENARIOS / "paper-open.toml"),
    "--set",
    "swarm.n=10",
    "--set",
    "run.duration=5",
    "--no-picture",
    "--no-progress",
]


@pytest.mark.slow
def test_a_corrupt_cache_file_is_compiled_again(tmp_path):
    # A cache of its own: compiling it twice takes a minute or two, hence slow.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    first = subprocess.run(
        [*RUN_IN_A_CHILD, "--out", str(tmp_path / "a")], env=env, capture_output=True, text=True
    )
    assert first.returncode == 0, first.stderr
    files = sorted((tmp_path / "cache").rglob("*.nbi"))
    assert files
    for path in files[:3]:
        path.write_bytes(b"garbage")
    second = subprocess.run(
        [*RUN_IN_A_CHILD, "--out", str(tmp_path / "b")], env=env, capture_output=True, text=True
    )
    assert second.returncode == 0, second.stderr
    assert "Traceback" not in second.stderr
    notes = [line for line in second.stderr.splitlines() if "note:" in line]
    assert len(notes) == 1 and "cache could not be read" in notes[0]
    third = subprocess.run(
        [*RUN_IN_A_CHILD, "--out", str(tmp_path / "c")], env=env, capture_output=True, text=True
    )
    assert third.returncode == 0 and "note:" not in third.stderr


@pytest.mark.slow
def test_first_compile_says_how_long_and_counts_kernels_on_a_terminal(tmp_path):
    """A cold compile (an empty kernel cache), with standard error on a terminal as a user has."""
    import os
    import pty
    import subprocess
    import sys

    from eventswarm.core.jit import COMPILE_NOTE

    master, slave = pty.openpty()
    argv = ["run", OPEN, "--set", "swarm.n=5", "--set", "run.duration=2", "--no-picture"]
    proc = subprocess.Popen(
        [sys.executable, "-c", "from eventswarm.cli import main; main()", *argv],
        stdout=subprocess.DEVNULL,
        stderr=slave,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")},
        cwd=tmp_path,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal closed: the process ended
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=600) == 0
    err = b"".join(chunks).decode()
    assert "20 s to 3 minutes" in COMPILE_NOTE
    assert f"eventswarm: compiling the simulation kernels {COMPILE_NOTE}" in err
    # Nothing compiles on import; the warm-up counts the kernels out of all, up to all.
    assert not re.findall(r"compiled (\d+) kernels? \(\d+ s\)", err), err
    counts = re.findall(r"compiled (\d+)/(\d+) kernels \(\d+ s\)", err)
    assert counts, err
    assert counts[-1][0] == counts[-1][1] == str(len(counts)), err
    # Other lines (the warning) start on a line of their own, not after an open progress line.
    assert not re.search(r"s\)eventswarm:", err), err


@pytest.mark.slow
def test_a_cold_sweep_says_once_that_it_compiles(tmp_path):
    """The sweep's process says it; its worker processes, which compile too, do not repeat it."""
    import os
    import subprocess
    import sys

    argv = ["sweep", OPEN, "--grid", "swarm.n=5,6", "--set", "run.duration=3", "--workers", "2"]
    proc = subprocess.run(
        [sys.executable, "-c", "from eventswarm.cli import main; main()", *argv, "--out", "s"],
        capture_output=True,
        text=True,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")},
        cwd=tmp_path,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("eventswarm: compiling the simulation kernels") == 1, proc.stderr


def test_a_kernel_compiles_one_version_whatever_constants_its_callers_pass() -> None:
    from eventswarm.core import jit

    @jit.kernel()
    def scaled(x: float, k: int) -> float:
        return x * k

    @jit.kernel()
    def twice_scaled(x: float) -> float:
        # Two constants: numba alone would compile `scaled` for Literal[int](2) and (3).
        return scaled(x, 2) + scaled(x, 3)

    if not hasattr(scaled, "signatures"):
        pytest.skip("kernels run as Python")
    assert twice_scaled(1.5) == 7.5
    assert len(scaled.signatures) == 1
    scaled(1.5, 4)  # from Python: the same argument types, no new version
    assert len(scaled.signatures) == 1


def test_a_kernel_with_a_signature_compiles_when_first_needed_not_when_declared() -> None:
    from numba import types as nt

    from eventswarm.core import jit

    @jit.kernel(signature=nt.float64(nt.float64, nt.int64))
    def shifted(x: float, k: int) -> float:
        return x + k

    if not hasattr(shifted, "signatures"):
        pytest.skip("kernels run as Python")
    assert shifted.signatures == []  # declaring it compiled nothing

    @jit.kernel()
    def caller(x: float) -> float:
        return shifted(x, 1)

    assert caller(0.5) == 1.5
    assert [tuple(str(t) for t in sig) for sig in shifted.signatures] == [("float64", "int64")]
    assert shifted(2.0, 2) == 4.0
    with pytest.raises(TypeError):
        shifted("a", 1)  # only its signature
    assert len(shifted.signatures) == 1


def test_a_kernel_with_a_signature_first_called_from_python_returns_its_value() -> None:
    from numba import types as nt

    from eventswarm.core import jit

    @jit.kernel(signature=nt.int64(nt.int64, nt.int64))
    def added(a: int, b: int) -> int:
        return a + b

    if not hasattr(added, "signatures"):
        pytest.skip("kernels run as Python")
    assert added(2, 3) == 5  # compiled by this call, which gets its value
    assert added(4, 5) == 9
    assert len(added.signatures) == 1


WARM_AND_COUNT = """
import json
from eventswarm import run  # noqa: F401
from eventswarm.core import jit
jit.warm_up()
here = [k for k, _ in jit._KERNELS if jit._name(k).startswith(jit._HERE)]
there = [k for k, _ in jit._KERNELS if not jit._name(k).startswith(jit._HERE)]
count = lambda ks, what: sum(sum(getattr(k, what).values()) for k in ks)
print(json.dumps({"here_compiled": count(here, "_cache_misses"), "there_loaded": count(there, "_cache_hits"),
                  "there_compiled": count(there, "_cache_misses"), "here_loaded": count(here, "_cache_hits"),
                  "there": len(there), "cores": jit._cores()}))
"""


@pytest.mark.slow
def test_a_first_compile_shares_the_kernels_with_a_helper_and_fills_the_cache(
    tmp_path: Path,
) -> None:
    """On two cores, a second process compiles the kernels outside the robot event; a later run compiles nothing."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def warm() -> tuple[dict, str]:
        proc = subprocess.run(
            [sys.executable, "-c", WARM_AND_COUNT],
            capture_output=True,
            text=True,
            env=env,
            check=True,
            timeout=600,
        )
        return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr

    first, err = warm()
    if first["cores"] < 2:
        pytest.skip("one core: no helper")
    assert err.count("eventswarm: compiling the simulation kernels") == 1, err
    assert first["here_compiled"] > 0
    # This process loaded every kernel of the helper's share from the cache it wrote.
    assert first["there"] > 0 and first["there_loaded"] == first["there"], first
    assert first["there_compiled"] == 0, first
    second, err = warm()
    assert "compiling" not in err
    assert second["here_compiled"] == second["there_compiled"] == 0, second
