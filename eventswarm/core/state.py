"""The state of one run: the arrays every robot cycle and every reception works on.

Everything a robot's cycle reads or writes (its role, ω and u, its clock,
its radio state, the receptions in its buffer, the counters of the channel,
the pre-drawn random numbers) lives in a few numpy arrays, gathered in one
:class:`RunState`. The environment of a run
(:class:`~eventswarm.swarm.env.SwarmEnv`) creates it and hands it to the
subsystems that read or write it: the medium
(:class:`~eventswarm.radio.medium.Medium`), the robots, the recorder. The
kernels of :mod:`eventswarm.radio.rules` and :mod:`eventswarm.swarm.cycle`
take it as their first argument.

Per-robot values are named arrays indexed by robot id (``s.w[i, st - 1]`` is
ω^{st} of robot i, ``s.role[i]`` its state s_i). Receptions are rows of a pool
(floats ``qf`` and integers ``qi``, columns named by the ``Q_*`` constants
below), linked into one list per receiver in the order they arrived; the
scenario's parameters and the run's counters are two small vectors (``pf``,
``pi``) with named slots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numba.core import types
from numba.experimental import structref

from eventswarm.core.jit import jitable, kernel

__all__ = ["FIELDS", "STATE_TYPE", "RunState", "compiled", "new_state", "set_role"]

# -- per reception (RunState.qf, RunState.qi) ---------------------------------------------
Q_T0, Q_END, Q_MU, Q_DIST, Q_PAYLOAD = 0, 1, 2, 3, 4  #: payload: six columns from Q_PAYLOAD
QF_COLUMNS = 10
Q_SENDER, Q_KIND, Q_FLAGS, Q_NEXT, Q_RECEIVER, Q_LEN = (
    0,
    1,
    2,
    3,
    4,
    5,
)  #: Q_LEN: scalars in the payload
QI_COLUMNS = 6

# -- parameters, floats (RunState.pf) ---------------------------------------------------
RANGE = 0  #: δ [m]
AIRTIME = 1  #: airtime of a beacon packet; of a forager packet at AIRTIME + 1 [s]
CAPTURE_RATIO = 3  #: d_far / d_near at which the nearer sender captures the receiver
LOSS = 4  #: Bernoulli loss probability
LOSS_ONSET = 5  #: distance loss: where it starts [m]
LOSS_SPAN = 6  #: distance loss: over how long it rises to 1 [m]
RHO, LAM, REWARD, EPSILON, V0, W_MIN, TURN_STD = 7, 8, 9, 10, 11, 12, 13
NEST = 14  #: x, y, radius² of 𝒮 at NEST .. NEST + 2
TARGET = 17  #: x, y, radius² of 𝒯 at TARGET .. TARGET + 2
LISTEN = 20  #: clock.listen, the share of a period spent listening
SIGMA = 21  #: σ of μ ~ N(1, σ²)
PF_SIZE = 22

# -- parameters and counters, integers (RunState.pi) --------------------------------------
HALF_DUPLEX = 0
COLLISIONS = 1
DUTY_CYCLED = 2  #: some robot listens for less than a period
LOSS_MODEL = 3  #: LOSS_NONE, LOSS_BERNOULLI, LOSS_DISTANCE, or LOSS_EXTERNAL (decided in Python)
LOG_LINKS = 4
MAX_SIGNALS = 5  #: cap of a beacon's drain (0: none)
CAP_FIRST = 6  #: 1: the cap keeps the earliest signals; 0: a uniform random subset
HEADING_SIGNAL = 7  #: 1: foragers send v₀(cos α, sin α); 0: their displacement
BEACON_HOOK = 8  #: 1: a beacon's event stops before its broadcast (extensions)
SEND_IN_PYTHON = 9  #: 1: every event stops before its broadcast (CSMA, external loss)
READS = 10  #: packet kind read in state s at READS + s + 1 (s = −1 … 2)
MUTABLE = 14  #: 1 at MUTABLE + s + 1 if state s may still change role
COUNTS = 18  #: six counters, receptions by outcome
SENT, IN_RANGE = 24, 25
FREE = 26  #: head of the list of free reception rows
LINKS_USED = 27
SPURIOUS = 28  #: three counters: channel, motion, other
POOL_AT = 31  #: read position of each random pool (POOLS of them)
RECEPTIONS = 36  #: reception rows in use
ARRIVALS = 37  #: foragers' arrivals: F₁ → F₂ in 𝒯 and F₂ → F₁ in 𝒮
PAID = 38  #: arrivals whose next forager packet carried γ = r
TURN_UNIFORM = 39  #: 1: the exploration turn α_u is uniform on (−π, π]; 0: N(0, turn_std²)
ARRIVAL_VELOCITY = 40  #: ṽ of an arrival packet: ARRIVAL_INBOUND, ARRIVAL_NONE or ARRIVAL_OUTBOUND
PROCESSED = 41  #: arrivals whose packet with γ = r a beacon processed (at least one)
PI_SIZE = 42

ARRIVAL_INBOUND, ARRIVAL_NONE, ARRIVAL_OUTBOUND = 0, 1, 2

LOSS_NONE, LOSS_BERNOULLI, LOSS_DISTANCE, LOSS_EXTERNAL = 0, 1, 2, 3

# -- random pools (RunState.rand rows) -------------------------------------------------------
POOL_UNIFORM = 0  #: policy: U[0, 1)
POOL_NORMAL = 1  #: policy: N(0, 1)
POOL_MU = 2  #: noise: μ ~ N(1, σ²)
POOL_CAP = 3  #: radio: U[0, 1) for the cap's subsets
POOL_LOSS = 4  #: radio: U[0, 1) for loss
POOLS = 5

# -- event outcomes (what Python must do after a compiled event) ---------------------------
#: Bits of the code an event returns.
DONE = 0
SWITCHED = 1  #: the robot changed foraging state (F₁ ↔ F₂)
BECAME_BEACON = 2  #: a forager became a beacon
BEACON_HOOK_DUE = 4  #: a beacon stopped before its broadcast: run the extensions
SEND_DUE = 8  #: the packet in RunState.out is to be sent from Python
NOT_RUN = 32  #: the event did not run, as a pool could run out: top the pools up and run it
UPDATED = 64  #: (with BEACON_HOOK_DUE) a forager's packet updated the beacon's weights
#: The bits of a code from this one on carry the state before the event, plus one.
OLD_STATE_SHIFT = 8


@dataclass(slots=True, eq=False)
class RunState:
    """The arrays of one run (see the module docstring for the columns).

    One object for the whole run: when the medium grows an array (more
    reception rows, more link rows) or the motion builds a new range-query
    grid, the new array replaces the old one here, so that every holder of
    the state sees it.

    Attributes
    ----------
    Per robot (index i = robot id), shape (n,) unless said:

    role
        S_i, the robot's state (:mod:`eventswarm.model.states`; −1: not released or stopped).
    wants
        The packet kind it reads (−1: none).
    keep_all
        1 if its role may still change to one that reads other packets.
    w
        (ω^{F₁}, ω^{F₂}), the weights it holds as a beacon, shape (n, 2).
    u
        (u^{F₁}, u^{F₂}), the guide vectors it holds as a beacon, shape (n, 2, 2).
    period
        Τ_i, the period of its clock [s].
    next_cycle
        The time of its next cycle [s].
    last_xy
        Its position at its previous cycle (the start of its velocity signal), shape (n, 2).
    last_t
        The time last_xy is from [s].
    tx_until
        The end of its latest transmission [s].
    rx_busy
        The end of the latest reception on the air at it [s].
    listen_until
        The end of its listen window [s].
    listen_len
        The length of its listen window [s].
    beacon_heard_at
        The last two distinct send times of beacon packets it was in range of, latest first.
    beacon_sent_at
        The last two distinct send times of the beacon packets it sent, latest first.
    head
        The first reception of its buffer (−1: empty).
    tail
        The last reception of its buffer (−1: empty).
    live
        The first reception of its buffer that may still be on the air (−1: none).
    sent_by
        Packets it sent.
    heard
        Receptions at it by outcome, shape (n, 6), columns in radio.medium.CAUSES order.
    arrived
        1 from a forager's arrival (a switch F₁ → F₂ in 𝒯 or F₂ → F₁ in 𝒮)
        until its next forager packet.
    hold_until
        The time before which it does not become a beacon although it hears
        none (a retired beacon's hold, ``extensions.retire_hold``; −∞ for
        every other robot) [s].
    reward_sent
        The send time of its last arrival's packet with γ = r, until a beacon
        processes it (NaN: none waiting; +∞: prepared, not yet sent) [s].

    The reception pool, parameters and shared arrays:

    qf, qi : ndarray, shape (rows, QF_COLUMNS) and (rows, QI_COLUMNS)
        The reception pool.
    pf, pi : ndarray
        Parameters (floats), parameters and counters (integers).
    rand : ndarray, shape (POOLS, block)
        Pre-drawn random numbers, read forward from ``pi[POOL_AT + k]``.
    links : ndarray, shape (rows, 4)
        Settled receptions (t0, sender, receiver, cause) when links are logged.
    out : ndarray, shape (8,)
        The packet of an event that stopped before its broadcast: kind, then the payload.
    found, dist : ndarray, shape (2 n,)
        Scratch space of range queries: ids and distances (the second half
        for sorting them).
    pos, heading, speed, active
        The motion's arrays (shared, not copies).
    motion_time : ndarray, shape (1,)
        The time the positions are from (the last motion step) [s], shared with the motion.
    grid_start, grid_order, grid_frame
        The range-query grid of the current motion step (empty: scan every body).
    """

    role: np.ndarray
    wants: np.ndarray
    keep_all: np.ndarray
    w: np.ndarray
    u: np.ndarray
    period: np.ndarray
    next_cycle: np.ndarray
    last_xy: np.ndarray
    last_t: np.ndarray
    tx_until: np.ndarray
    rx_busy: np.ndarray
    listen_until: np.ndarray
    listen_len: np.ndarray
    beacon_heard_at: np.ndarray
    beacon_sent_at: np.ndarray
    head: np.ndarray
    tail: np.ndarray
    live: np.ndarray
    sent_by: np.ndarray
    heard: np.ndarray
    arrived: np.ndarray
    hold_until: np.ndarray
    reward_sent: np.ndarray
    qf: np.ndarray
    qi: np.ndarray
    pf: np.ndarray
    pi: np.ndarray
    rand: np.ndarray
    links: np.ndarray
    out: np.ndarray
    found: np.ndarray
    dist: np.ndarray
    pos: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    active: np.ndarray
    motion_time: np.ndarray
    grid_start: np.ndarray
    grid_order: np.ndarray
    grid_frame: np.ndarray

    def states(self) -> np.ndarray:
        """Return the current state code of every robot (:mod:`eventswarm.model.states`)."""
        return self.role.astype(np.int8)

    def weights(self) -> np.ndarray:
        """Return (ω^{F₁}, ω^{F₂}) of every robot, shape (n, 2)."""
        return self.w.copy()

    def guides(self) -> np.ndarray:
        """Return (u^{F₁}, u^{F₂}) of every robot, shape (n, 2, 2)."""
        return self.u.copy()

    def spurious(self) -> tuple[int, int, int]:
        """Return the spurious beacons so far by cause: (channel, motion, other)."""
        a, b, c = self.pi[SPURIOUS : SPURIOUS + 3].tolist()
        return int(a), int(b), int(c)

    def rewards(self) -> tuple[int, int, int]:
        """Return (arrivals, paid, processed) so far.

        Foragers' arrivals, those whose next packet carried γ = r, and those
        whose packet with γ = r at least one beacon processed.
        """
        return int(self.pi[ARRIVALS]), int(self.pi[PAID]), int(self.pi[PROCESSED])


#: The fields of :class:`RunState`, in the order kernels store them.
FIELDS = tuple(RunState.__dataclass_fields__)


@jitable
def set_role(s: RunState, i: int, state: int) -> None:
    """Give robot ``i`` the state ``state``, and the packet kind it reads in it.

    The one rule of a change of role, called by the compiled cycle and by
    Python alike.
    """
    s.role[i] = state
    s.wants[i] = s.pi[READS + state + 1]
    s.keep_all[i] = s.pi[MUTABLE + state + 1]


#: Random numbers per pool, at least.
BLOCK = 8192


def pool_width(n: int) -> int:
    """Random numbers held per pool: room for several events of the busiest kind."""
    return max(BLOCK, 4 * n)


def new_state(
    n: int,
    pos: np.ndarray,
    heading: np.ndarray,
    speed: np.ndarray,
    active: np.ndarray,
    motion_time: np.ndarray,
) -> RunState:
    """Return the state of a run of ``n`` robots over the motion's arrays, with nothing in it yet."""
    never, always = np.full(n, -np.inf), np.full(n, np.inf)
    none = np.full(n, -1, dtype=np.int64)
    rows = max(64, 8 * n)
    qf = np.zeros((rows, QF_COLUMNS))
    qi = np.zeros((rows, QI_COLUMNS), dtype=np.int64)
    qi[:, Q_NEXT] = np.arange(1, rows + 1)
    qi[-1, Q_NEXT] = -1
    pi = np.zeros(PI_SIZE, dtype=np.int64)
    pi[FREE] = 0
    # Pools not attached are never read: they count as full.
    return RunState(
        role=none.copy(),
        wants=none.copy(),
        keep_all=np.zeros(n, dtype=np.int64),
        w=np.zeros((n, 2)),
        u=np.zeros((n, 2, 2)),
        period=np.zeros(n),
        next_cycle=always.copy(),
        last_xy=np.zeros((n, 2)),
        last_t=np.zeros(n),
        tx_until=never.copy(),
        rx_busy=never.copy(),
        listen_until=always.copy(),
        listen_len=always.copy(),
        beacon_heard_at=np.full((n, 2), -np.inf),
        beacon_sent_at=np.full((n, 2), -np.inf),
        head=none.copy(),
        tail=none.copy(),
        live=none.copy(),
        sent_by=np.zeros(n, dtype=np.int64),
        heard=np.zeros((n, 6), dtype=np.int64),
        arrived=np.zeros(n, dtype=np.int64),
        hold_until=never.copy(),
        reward_sent=np.full(n, np.nan),
        qf=qf,
        qi=qi,
        pf=np.zeros(PF_SIZE),
        pi=pi,
        rand=np.zeros((POOLS, pool_width(n))),
        links=np.zeros((0, 4)),
        out=np.zeros(8),
        found=np.zeros(2 * n, dtype=np.int64),
        dist=np.zeros(2 * n),
        pos=pos,
        heading=heading,
        speed=speed,
        active=active,
        motion_time=motion_time,
        grid_start=np.zeros(0, dtype=np.int64),
        grid_order=np.zeros(0, dtype=np.int64),
        grid_frame=np.zeros(5),
    )


# -- the store as kernels see it -----------------------------------------------------
# A numba structure holding the same arrays: a kernel call then passes one
# pointer, where a tuple of arrays costs microseconds to type and copy.


@structref.register
class _StoreType(types.StructRef):
    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class _CompiledStore(structref.StructRefProxy):
    """The store as kernels see it (built by :func:`compiled`)."""


structref.define_proxy(_CompiledStore, _StoreType, list(FIELDS))

_F1, _F2, _F3 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1]
_I1, _I2 = types.int64[::1], types.int64[:, ::1]
_B1 = types.bool_[::1]
#: The numba type of the state as kernels take it (for kernels' signatures).
STATE_TYPE = _StoreType(
    fields=[
        ("role", _I1),
        ("wants", _I1),
        ("keep_all", _I1),
        ("w", _F2),
        ("u", _F3),
        ("period", _F1),
        ("next_cycle", _F1),
        ("last_xy", _F2),
        ("last_t", _F1),
        ("tx_until", _F1),
        ("rx_busy", _F1),
        ("listen_until", _F1),
        ("listen_len", _F1),
        ("beacon_heard_at", _F2),
        ("beacon_sent_at", _F2),
        ("head", _I1),
        ("tail", _I1),
        ("live", _I1),
        ("sent_by", _I1),
        ("heard", _I2),
        ("arrived", _I1),
        ("hold_until", _F1),
        ("reward_sent", _F1),
        ("qf", _F2),
        ("qi", _I2),
        ("pf", _F1),
        ("pi", _I1),
        ("rand", _F2),
        ("links", _F2),
        ("out", _F1),
        ("found", _I1),
        ("dist", _F1),
        ("pos", _F2),
        ("heading", _F1),
        ("speed", _F1),
        ("active", _B1),
        ("motion_time", _F1),
        ("grid_start", _I1),
        ("grid_order", _I1),
        ("grid_frame", _F1),
    ]
)


@kernel()
def _make(
    role: np.ndarray,
    wants: np.ndarray,
    keep_all: np.ndarray,
    w: np.ndarray,
    u: np.ndarray,
    period: np.ndarray,
    next_cycle: np.ndarray,
    last_xy: np.ndarray,
    last_t: np.ndarray,
    tx_until: np.ndarray,
    rx_busy: np.ndarray,
    listen_until: np.ndarray,
    listen_len: np.ndarray,
    beacon_heard_at: np.ndarray,
    beacon_sent_at: np.ndarray,
    head: np.ndarray,
    tail: np.ndarray,
    live: np.ndarray,
    sent_by: np.ndarray,
    heard: np.ndarray,
    arrived: np.ndarray,
    hold_until: np.ndarray,
    reward_sent: np.ndarray,
    qf: np.ndarray,
    qi: np.ndarray,
    pf: np.ndarray,
    pi: np.ndarray,
    rand: np.ndarray,
    links: np.ndarray,
    out: np.ndarray,
    found: np.ndarray,
    dist: np.ndarray,
    pos: np.ndarray,
    heading: np.ndarray,
    speed: np.ndarray,
    active: np.ndarray,
    motion_time: np.ndarray,
    grid_start: np.ndarray,
    grid_order: np.ndarray,
    grid_frame: np.ndarray,
) -> Any:
    s: Any = structref.new(STATE_TYPE)  # type: ignore[call-arg]
    s.role = role
    s.wants = wants
    s.keep_all = keep_all
    s.w = w
    s.u = u
    s.period = period
    s.next_cycle = next_cycle
    s.last_xy = last_xy
    s.last_t = last_t
    s.tx_until = tx_until
    s.rx_busy = rx_busy
    s.listen_until = listen_until
    s.listen_len = listen_len
    s.beacon_heard_at = beacon_heard_at
    s.beacon_sent_at = beacon_sent_at
    s.head = head
    s.tail = tail
    s.live = live
    s.sent_by = sent_by
    s.heard = heard
    s.arrived = arrived
    s.hold_until = hold_until
    s.reward_sent = reward_sent
    s.qf = qf
    s.qi = qi
    s.pf = pf
    s.pi = pi
    s.rand = rand
    s.links = links
    s.out = out
    s.found = found
    s.dist = dist
    s.pos = pos
    s.heading = heading
    s.speed = speed
    s.active = active
    s.motion_time = motion_time
    s.grid_start = grid_start
    s.grid_order = grid_order
    s.grid_frame = grid_frame
    return s


def compiled(s: RunState) -> Any:
    """Return the state as the kernels take it: the same arrays, in one numba structure.

    With ``NUMBA_DISABLE_JIT=1`` the kernels are plain Python and take the
    state itself.
    """
    if getattr(numba.config, "DISABLE_JIT", False):
        return s
    return _make(*(getattr(s, name) for name in FIELDS))
