"""Parameters of a simulation, one frozen dataclass per subsystem.

Defaults are the paper's Table I (Adams, Jarne Ornia & Mazo) where the paper
gives a value, and the documented choice of ``docs/model.md`` where it does
not. Each field's comment names the paper symbol (if any) and the unit. The
scenario key of a field is ``<section>.<field>``, e.g. ``algorithm.rho``;
:class:`Scenario` lists the sections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "AlgorithmParams",
    "ArenaParams",
    "ClockParams",
    "ExtensionParams",
    "FAULT_KINDS",
    "FaultParams",
    "MotionParams",
    "Obstacle",
    "POLICIES",
    "RadioParams",
    "RegionParams",
    "RunParams",
    "Scenario",
    "SwarmParams",
]

#: The built-in policies (scenario key ``policy``); a policy may also be a
#: controller's import path (see :mod:`eventswarm.config.policy`).
POLICIES = ("self-guided", "random-walk", "static")

#: What a fault can do (key ``kind`` of a ``[[faults]]`` table).
FAULT_KINDS = ("kill-beacons", "failures", "blackout", "move-target")


@dataclass(frozen=True)
class RunParams:
    """What to simulate for how long and what to record."""

    duration: float = 400.0  # T, horizon [s]
    sample_every: float = 5.0  # time-series sampling period [s]
    snapshot_every: float = 10.0  # swarm-state snapshot period [s]
    entropy_samples: int = 8  # random layouts averaged for the entropy normaliser
    log_links: bool = False  # keep a per-link table of receptions
    fault_twin: bool = True  # with faults: also run the fault-free twin they are measured against
    idle_window: float = 30.0  # W of beacons.idle_share: no forager within δ in [T − W, T) [s]
    rate_window: float = 100.0  # W of trips.rate_final and trips.rate_peak: windows ending at T [s]
    stall_window: float = 100.0  # W of foragers.stalled: no arrival in 𝒮 or 𝒯 in (T − W, T] [s]


@dataclass(frozen=True)
class SwarmParams:
    """Size of the swarm and how it leaves the nest."""

    n: int = 100  # N, number of robots
    release_batch: int = 5  # robots released together; 0 releases all at t = 0
    release_every: float = 1.0  # time between two batches [s]


@dataclass(frozen=True)
class AlgorithmParams:
    """The self-guided control law (paper Section III)."""

    rho: float = 0.01  # ρ, learning rate of the weight and guide updates
    lam: float = 0.8  # λ, discount factor of the reward
    r: float = 1.0  # r, reward for being in the region sought
    eps: float = 0.05  # ε, exploration probability per cycle
    sigma2: float = 0.01  # σ², variance of the multiplicative noise μ ~ N(1, σ²)
    max_signals: int = 5  # signals a beacon processes per window (0 = no cap)
    cap_policy: str = "random"  # which signals survive the cap: "random" | "first"
    turn_std: float = 0.25  # std of the exploration turn α_u ~ N(0, turn_std²) [rad]
    turn: str = "normal"  # density of α_u: "normal" N(0, turn_std²) | "uniform" on (−π, π]
    w_min: float = 1e-6  # guidance is undefined (→ random move) if no weight heard reaches this
    velocity_signal: str = "displacement"  # v_f sent by foragers: "displacement" | "heading"
    arrival_velocity: str = "inbound"  # ṽ of an arrival packet: "inbound" | "none" | "outbound"


@dataclass(frozen=True)
class ClockParams:
    """Per-robot clocks and listen windows."""

    tau: float = 1.0  # τ, nominal cycle period [s]
    mode: str = "async"  # "sync": aligned clocks; "async": random phase and drift
    drift: float = 0.001  # relative period drift, τ_i = τ(1 + d_i), d_i ~ U(−drift, drift)
    jitter: float = 0.0  # std of a per-cycle perturbation of the period [s]
    listen: float = 1.0  # fraction of the cycle spent listening after broadcasting


@dataclass(frozen=True)
class RadioParams:
    """The broadcast medium (see ``docs/communication.md``)."""

    range: float = 0.4  # δ, communication range [m]
    loss: float = 0.0  # independent loss probability per reception (bernoulli)
    loss_model: str = "bernoulli"  # "bernoulli" | "distance" | "gilbert-elliott"
    distance_loss_onset: float = 0.5  # "distance": loss starts at this fraction of δ
    ge_p_good_bad: float = 0.01  # Gilbert–Elliott: P(good → bad) per reception on a link
    ge_p_bad_good: float = 0.2  # Gilbert–Elliott: P(bad → good) per reception on a link
    ge_loss_good: float = 0.0  # Gilbert–Elliott: loss probability in the good state
    ge_loss_bad: float = 1.0  # Gilbert–Elliott: loss probability in the bad state
    airtime: float = 0.0  # time a packet occupies the air [s]; 0 = instantaneous
    preamble: float = 0.0  # with bitrate > 0: airtime = preamble + bits / bitrate [s]
    bitrate: float = 0.0  # [bit/s]; 0 = use ``airtime``
    header_bits: int = 64  # header size of every packet [bit]
    scalar_bits: int = 32  # size of one transmitted scalar [bit]
    collisions: bool = False  # overlapping receptions at a receiver destroy each other
    half_duplex: bool = True  # a transmitting robot cannot receive
    capture: float = math.inf  # capture margin [dB]; inf = no capture
    path_loss_exponent: float = 2.0  # received power ∝ distance^−exponent
    csma: bool = False  # listen before talk
    backoff: float = 0.01  # maximum random backoff before a retry [s]
    max_retries: int = 3  # retries before the fallback
    csma_fallback: str = "send"  # after max_retries: "send" anyway | "drop"


@dataclass(frozen=True)
class MotionParams:
    """Kinematics and bodies (Assumption 1.3: avoidance independent of control)."""

    v0: float = 0.25  # v₀, forager speed [m/s]
    body: str = "disc"  # "disc" (Elisa-3-like) | "particle" (point mass)
    dt: float = 0.05  # integration step of the motion process [s]
    diameter: float = 0.04  # robot diameter, disc bodies [m]
    sense: float = 0.02  # avoidance starts at this gap to a wall or robot [m]


@dataclass(frozen=True)
class Obstacle:
    """A simple polygon (convex or not) that bodies cannot enter."""

    polygon: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class ArenaParams:
    """The bounded domain 𝒟: a rectangle [0, width] × [0, height] with obstacles."""

    width: float = 3.0  # [m]
    height: float = 2.5  # [m]
    obstacles: tuple[Obstacle, ...] = ()


@dataclass(frozen=True)
class RegionParams:
    """A disc region: the nest 𝒮 or the target 𝒯."""

    center: tuple[float, float] = (0.5, 1.25)  # [m]
    radius: float = 0.3  # [m]


@dataclass(frozen=True)
class ExtensionParams:
    """The extensions of the paper's Section VI (see ``docs/extensions.md``)."""

    retire_after: float = math.inf  # retire after meeting retire_rule this long [s]; inf = never
    retire_rule: str = "idle"  # "idle": no forager update | "weight": max ω < retire_weight
    retire_weight: float = 0.1  # "weight" rule: threshold on max(ω^{F₁}, ω^{F₂})
    retire_hold: float = 0.0  # a retired robot may not become a beacon again for this long [s]
    move_gain: float = 0.0  # k: [m/s] for "bisector", [1] for "sum"; 0 = static beacons
    move_rule: str = "bisector"  # "bisector": v_b = k(û^{F₁} + û^{F₂}) | "sum": k(u^{F₁} + u^{F₂})
    move_speed_max: float = 0.05  # cap on the speed of a moving beacon [m/s]
    move_both: bool = False  # move only once both guide vectors u^{F₁}, u^{F₂} are non-zero
    move_dead_band: float = 0.0  # a beacon whose v_b is slower than this stands still [m/s]
    move_decay: float = math.inf  # k decays as k·exp(−age/move_decay), age as a beacon [s]
    move_stale: float = math.inf  # a beacon without a forager update this long stands still [s]


@dataclass(frozen=True)
class FaultParams:
    """One fault, a ``[[faults]]`` table: what happens, from when (see ``docs/extensions.md``)."""

    kind: str  # "kill-beacons" | "failures" | "blackout" | "move-target"
    at: float  # time the fault strikes [s]
    until: float = math.inf  # failures, blackout: end of the fault [s]; inf = end of the run
    share: float = 0.0  # kill-beacons: share of the beacons killed, in (0, 1]; 0 = use polygon
    polygon: tuple[
        tuple[float, float], ...
    ] = ()  # kill-beacons, blackout: region [m]; empty = everywhere
    rate: float = 0.0  # failures: failure rate per robot [1/s]
    center: tuple[float, ...] = ()  # move-target: new centre [x, y] of 𝒯 [m]
    radius: float = 0.0  # move-target: new radius of 𝒯 [m]; 0 = unchanged
    window: float = 30.0  # W, sliding window of the trip rate, and how long a recovery lasts [s]
    recover: float = 0.8  # share of the twin's trip rate that counts as recovered


@dataclass(frozen=True)
class Scenario:
    """Everything that defines a run, apart from the seed."""

    name: str = "scenario"
    description: str = ""
    policy: str = "self-guided"
    #: The controller's own parameters (``[policy_params]``), checked against
    #: what it declares (:func:`eventswarm.config.policy.policy_values`).
    policy_params: dict[str, Any] = field(default_factory=dict)
    run: RunParams = field(default_factory=RunParams)
    swarm: SwarmParams = field(default_factory=SwarmParams)
    algorithm: AlgorithmParams = field(default_factory=AlgorithmParams)
    clock: ClockParams = field(default_factory=ClockParams)
    radio: RadioParams = field(default_factory=RadioParams)
    motion: MotionParams = field(default_factory=MotionParams)
    arena: ArenaParams = field(default_factory=ArenaParams)
    nest: RegionParams = field(default_factory=RegionParams)
    target: RegionParams = field(
        default_factory=lambda: RegionParams(center=(2.5, 1.25), radius=0.3)
    )
    extensions: ExtensionParams = field(default_factory=ExtensionParams)
    faults: tuple[FaultParams, ...] = ()
