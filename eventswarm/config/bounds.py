"""Bounds of a scenario from what the model means, and its cost before anything is allocated.

:func:`check_bounds` is called by :func:`eventswarm.config.scenario.validate_scenario`
after the ranges of single keys: it refuses, with one line naming the keys,
values that are valid one by one but meaningless together (a sampling
interval below the motion step, retries without a backoff, a failure rate at
which a robot does not live one cycle), and scenarios whose work or memory
would be out of reach (:func:`estimate`), before a run allocates them. So
``eventswarm validate`` finds them, and a sweep before its first run.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "MAX_ARENA_CELLS",
    "MAX_CYCLES",
    "MAX_ENTROPY_SAMPLES",
    "MAX_MOTION_STEPS",
    "MAX_OBSTACLE_VERTICES",
    "MAX_RETRIES",
    "Estimate",
    "check_bounds",
    "crowding",
    "estimate",
    "memory_limit",
    "memory_limits",
]

#: Cells of the range-query grid (δ/2 wide) over the arena; one int64 each, allocated up front.
MAX_ARENA_CELLS = 10_000_000
#: Robot cycles of a run (N·T/τ): about 10⁹ take hours.
MAX_CYCLES = 2_000_000_000
#: Motion steps of a run (T/dt), each moving every robot.
MAX_MOTION_STEPS = 200_000_000
#: Random layouts averaged for the entropy normaliser.
MAX_ENTROPY_SAMPLES = 10_000
#: Vertices of all obstacles together: the shortest path's visibility graph grows as V³.
MAX_OBSTACLE_VERTICES = 1_000
#: CSMA retries of one packet.
MAX_RETRIES = 1_000

#: Bytes per robot allocated up front (state, medium, motion buffers), measured: N = 10⁷ takes
#: over 14 GB.
_BYTES_PER_ROBOT = 1_500
#: Bytes per robot per snapshot: positions, heading, state, weights (2), guides (2×2), float64.
_BYTES_PER_ROBOT_SNAPSHOT = 8 * (2 + 1 + 1 + 2 + 4)
#: Bytes per row of the time series (about 30 columns).
_BYTES_PER_SAMPLE = 400


@dataclass(frozen=True)
class Estimate:
    """The size of a run, before it runs.

    Attributes
    ----------
    cycles : float
        Robot cycles, N·T/τ.
    motion_steps : float
        Steps of the motion process, T/dt.
    memory : float
        Bytes held by the end of the run: up front per robot, snapshots and samples.
    """

    cycles: float
    motion_steps: float
    memory: float


def estimate(scenario: Any) -> Estimate:
    """Estimate the work and memory of a run of ``scenario``."""
    n, horizon = scenario.swarm.n, scenario.run.duration
    snapshots = horizon / scenario.run.snapshot_every + 2
    samples = horizon / scenario.run.sample_every + 2
    memory = (
        n * _BYTES_PER_ROBOT
        + snapshots * n * _BYTES_PER_ROBOT_SNAPSHOT
        + samples * _BYTES_PER_SAMPLE
    )
    return Estimate(n * horizon / scenario.clock.tau, horizon / scenario.motion.dt, memory)


def memory_limit() -> float:
    """Return the memory a run of this process may take [bytes] (infinite when unknown).

    The least of :func:`memory_limits`.
    """
    return min(limit for _, limit in memory_limits())


def memory_limits(cgroup_root: str | Path = "/sys/fs/cgroup") -> list[tuple[str, float]]:
    """Every known limit on this process's memory [bytes], each with what sets it.

    Physical memory; the address-space limit (``RLIMIT_AS``, ``ulimit -v``),
    less what the process maps already; the memory limit of its control group
    (cgroup v2 ``memory.max``, v1 ``memory.limit_in_bytes``) under ``cgroup_root``.
    Limits that are not set are infinite.
    """
    limits: list[tuple[str, float]] = []
    try:
        limits.append(
            (
                "this machine's memory",
                float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")),
            )
        )
    except (ValueError, OSError, AttributeError):
        limits.append(("this machine's memory", math.inf))
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            limits.append(("the address-space limit (ulimit -v) left", float(soft) - _mapped()))
    except (ImportError, OSError, ValueError):
        pass
    cgroup = _cgroup_limit(Path(cgroup_root))
    if cgroup < math.inf:
        limits.append(("the control group's memory limit", cgroup))
    return limits


def _mapped() -> float:
    """Bytes of address space this process maps now (0 when unknown)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[0])
        return float(pages * os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, IndexError):
        return 0.0


#: A cgroup v1 limit at or above this (2**62) is the kernel's "no limit".
_CGROUP_UNLIMITED = 2**62


def _cgroup_limit(root: Path) -> float:
    """Return the least memory limit of this process's cgroup (v2 or v1) and its mount's root."""
    paths: list[Path] = [root / "memory.max", root / "memory" / "memory.limit_in_bytes"]
    try:
        for line in Path("/proc/self/cgroup").read_text().splitlines():
            _, controllers, where = line.split(":", 2)
            rel = where.lstrip("/")
            if controllers == "":
                paths += [root / rel / "memory.max", root / "unified" / rel / "memory.max"]
            elif "memory" in controllers.split(","):
                paths.append(root / "memory" / rel / "memory.limit_in_bytes")
    except (OSError, ValueError):
        pass
    best = math.inf
    for path in paths:
        try:
            text = path.read_text().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < _CGROUP_UNLIMITED:
            best = min(best, float(text))
    return best


def _cells(width: float, height: float, radio_range: float) -> float:
    """Cells of the range-query grid, ``ceil(w / (δ/2)) * ceil(h / (δ/2))``, as a float.

    Computed in logarithms first: with extreme sizes (an arena of 1e300 m, a range
    of 5e-324 m, whose half is 0.0) the ratios overflow or divide by zero, and
    the count is then only said to be out of reach (``inf``).
    """
    if not (width > 0 and height > 0 and radio_range > 0):
        return math.inf
    log_cells = (
        math.log10(width) + math.log10(height) - 2 * (math.log10(radio_range) - math.log10(2))
    )
    if not log_cells <= math.log10(MAX_ARENA_CELLS) + 1:  # far out of reach (or nan)
        return 10.0**log_cells if log_cells < 300 else math.inf
    cell = radio_range / 2
    return float(math.ceil(width / cell) * math.ceil(height / cell))


def _count(x: float) -> str:
    return f"{x:.3g}" if math.isfinite(x) else "more than 1e+300"


def _gib(x: float) -> str:
    return f"{x / 2**30:.1f} GiB"


def check_bounds(scenario: Any, error: type[Exception] = ValueError) -> None:
    """Refuse a scenario that is meaningless, or out of reach, with one line.

    Parameters
    ----------
    scenario : Scenario
        A scenario whose keys are each in range.
    error : type
        The exception to raise (:class:`eventswarm.config.scenario.ScenarioError`).

    Raises
    ------
    error
        On the first bound broken, naming the keys, the values and the bound.
    """
    sc = scenario
    dt = sc.motion.dt
    for key, value in (
        ("run.sample_every", sc.run.sample_every),
        ("run.snapshot_every", sc.run.snapshot_every),
    ):
        if value < dt:
            raise error(
                f"{key}: must be >= motion.dt = {dt:g} s (nothing changes between two motion "
                f"steps), got {value:g}"
            )
    cell = sc.radio.range / 2
    cells = _cells(sc.arena.width, sc.arena.height, sc.radio.range)
    if not cells <= MAX_ARENA_CELLS:
        raise error(
            f"arena.width, arena.height: {sc.arena.width:g} m x {sc.arena.height:g} m is "
            f"{_count(cells)} cells of radio.range/2 = {cell:g} m; at most {MAX_ARENA_CELLS:,}"
        )
    if sc.run.entropy_samples > MAX_ENTROPY_SAMPLES:
        raise error(
            f"run.entropy_samples: at most {MAX_ENTROPY_SAMPLES:,}, got {sc.run.entropy_samples}"
        )
    if sc.radio.max_retries > MAX_RETRIES:
        raise error(f"radio.max_retries: at most {MAX_RETRIES:,}, got {sc.radio.max_retries}")
    if sc.radio.csma and sc.radio.max_retries > 0 and sc.radio.backoff <= 0:
        raise error(
            "radio.backoff: must be > 0 when radio.csma retries (radio.max_retries = "
            f"{sc.radio.max_retries}): a retry without a backoff finds the channel busy again"
        )
    vertices = sum(len(o.polygon) for o in sc.arena.obstacles)
    if vertices > MAX_OBSTACLE_VERTICES:
        raise error(
            f"arena.obstacles: {vertices:,} vertices in all; at most {MAX_OBSTACLE_VERTICES:,} "
            "(the shortest path's cost grows as the cube of the vertices)"
        )
    for i, fault in enumerate(sc.faults):
        if fault.kind == "failures" and fault.rate * sc.clock.tau > 1:
            raise error(
                f"faults[{i}].rate: must be <= 1/clock.tau = {1 / sc.clock.tau:g} per s "
                f"(a robot lives at least one cycle on average), got {fault.rate:g}"
            )
    est = estimate(sc)
    if est.cycles > MAX_CYCLES:
        raise error(
            f"swarm.n, run.duration, clock.tau: N*T/tau = {est.cycles:.3g} robot cycles; "
            f"at most {MAX_CYCLES:.3g} (days of simulation)"
        )
    if est.motion_steps > MAX_MOTION_STEPS:
        raise error(
            f"run.duration, motion.dt: T/dt = {est.motion_steps:.3g} motion steps; "
            f"at most {MAX_MOTION_STEPS:.3g}"
        )
    what, limit = min(memory_limits(), key=lambda item: item[1])
    if est.memory > limit:
        raise error(
            f"swarm.n, run.duration, run.snapshot_every: the run needs about {_gib(est.memory)} "
            f"of memory, more than {what} ({_gib(limit)})"
        )


#: Share of a plane that discs can cover at most (hexagonal packing, π/√12).
_PACKING = math.pi / math.sqrt(12)


def crowding(scenario: Any) -> list[str]:
    """Warn when the disc bodies of the swarm cannot all fit in the arena's free space.

    Robots are placed without overlap: past this, most of them are never released.
    """
    sc = scenario
    if sc.motion.body != "disc":
        return []
    free = sc.arena.width * sc.arena.height
    for obstacle in sc.arena.obstacles:
        xs, ys = zip(*obstacle.polygon, strict=True)
        free -= abs(sum(xs[i - 1] * ys[i] - xs[i] * ys[i - 1] for i in range(len(xs)))) / 2
    discs = sc.swarm.n * math.pi * (sc.motion.diameter / 2) ** 2
    if discs <= _PACKING * free:
        return []
    return [
        f"swarm.n = {sc.swarm.n} discs of motion.diameter = {sc.motion.diameter:g} m cover "
        f"{discs:.3g} m², more than the {_PACKING * free:.3g} m² that fit in the arena's free "
        "space: most robots will never be released"
    ]
