"""The state of one run: the arrays every robot cycle, reception and motion step works on.

Everything a robot's cycle reads or writes (its role, ω and u, its clock,
its radio state, the receptions in its buffer, the counters of the channel,
the pre-drawn random numbers, where the bodies are) lives in numpy arrays,
gathered in one :class:`RunState`. The environment of a run
(:class:`~eventswarm.swarm.env.SwarmEnv`) creates it and hands it to the
subsystems that read or write it: the motion
(:class:`~eventswarm.space.motion.Motion`), the medium
(:class:`~eventswarm.radio.medium.Medium`), the robots, the recorder. The
kernels of :mod:`eventswarm.radio.rules` and :mod:`eventswarm.swarm.cycle`
take it as their first argument.

The class body of :class:`RunState` is the one table of its fields: each
field's name, element type, rank, initial value and meaning. The numba type
the kernels take (:data:`STATE_TYPE`), the constructor of that structure and
:func:`new_state` are generated from it.

Per-robot values are named arrays indexed by robot id (``s.w[i, st - 1]`` is
ω^{st} of robot i, ``s.role[i]`` its state s_i). Receptions are rows of a pool
(floats ``qf`` and integers ``qi``, columns named by :class:`QF` and
:class:`QI`), linked into one list per receiver in the order they arrived; the
scenario's parameters and the run's counters are two small vectors (``pf``,
``pi``) with slots named by :class:`PF` and :class:`PI`. The names are
``IntEnum`` members, which numba compiles as the constants they stand for.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from enum import IntEnum
from typing import Any, NamedTuple

import numba
import numpy as np
from numba.core import types
from numba.experimental import structref

from eventswarm.core.jit import jitable, kernel

__all__ = [
    "POOLS",
    "PF",
    "PI",
    "POOL",
    "QF",
    "QI",
    "STATE_TYPE",
    "ArrivalVelocity",
    "Field",
    "LossModel",
    "OLD_STATE_SHIFT",
    "EventOutcome",
    "Outcome",
    "RunState",
    "compiled",
    "new_state",
    "outcome_of",
    "set_role",
    "warm_state",
]


class QF(IntEnum):
    """Float columns of a reception (``RunState.qf``)."""

    T0 = 0  #: when the packet left [s]
    END = 1  #: when it ends at the receiver [s]
    MU = 2  #: μ, the multiplicative noise of this reception
    DIST = 3  #: sender–receiver distance [m]
    PAYLOAD = 4  #: the payload's scalars, from here (at most six: QF_COLUMNS − PAYLOAD)


QF_COLUMNS = 10


class QI(IntEnum):
    """Integer columns of a reception (``RunState.qi``)."""

    SENDER = 0
    KIND = 1
    FLAGS = 2  #: what went wrong (eventswarm.radio.rules: HD, NL, COLL, LOST, CAP)
    NEXT = 3  #: the next row of the receiver's buffer, or of the free list (−1: none)
    RECEIVER = 4
    LEN = 5  #: scalars in the payload


QI_COLUMNS = len(QI)


class PF(IntEnum):
    """The scenario's parameters, floats (``RunState.pf``)."""

    RANGE = 0  #: δ [m]
    AIRTIME = 1  #: airtime of a beacon packet; of a forager packet at AIRTIME + 1 [s]
    CAPTURE_RATIO = 3  #: d_far / d_near at which the nearer sender captures the receiver
    LOSS = 4  #: Bernoulli loss probability
    LOSS_ONSET = 5  #: distance loss: where it starts [m]
    LOSS_SPAN = 6  #: distance loss: over how long it rises to 1 [m]
    RHO = 7  #: ρ
    LAM = 8  #: λ
    REWARD = 9  #: r
    EPSILON = 10  #: ε
    V0 = 11  #: v₀ [m/s]
    W_MIN = 12  #: ω_min
    TURN_STD = 13  #: σ of a normal exploration turn [rad]
    NEST = 14  #: x, y, radius² of 𝒮 at NEST .. NEST + 2
    TARGET = 17  #: x, y, radius² of 𝒯 at TARGET .. TARGET + 2 (the one record of where 𝒯 is)
    LISTEN = 20  #: clock.listen, the share of a period spent listening
    SIGMA = 21  #: σ of μ ~ N(1, σ²)
    WIDTH = 22  #: the arena's width [m]
    HEIGHT = 23  #: the arena's height [m]
    BODY_RADIUS = 24  #: a body's radius (0 for points) [m]
    SENSE = 25  #: motion.sense, the gap at which a body turns away [m]
    DIAMETER = 26  #: motion.diameter, a disc body's diameter [m]


PF_SIZE = 27


class PI(IntEnum):
    """The scenario's parameters and the run's counters, integers (``RunState.pi``)."""

    HALF_DUPLEX = 0
    COLLISIONS = 1
    DUTY_CYCLED = 2  #: some robot listens for less than a period
    LOSS_MODEL = 3  #: a LossModel (EXTERNAL: decided in Python)
    LOG_LINKS = 4
    MAX_SIGNALS = 5  #: cap of a beacon's drain (0: none)
    CAP_FIRST = 6  #: 1: the cap keeps the earliest signals; 0: a uniform random subset
    HEADING_SIGNAL = 7  #: 1: foragers send v₀(cos α, sin α); 0: their displacement
    BEACON_HOOK = 8  #: 1: a beacon's event stops before its broadcast (extensions)
    SEND_IN_PYTHON = 9  #: 1: every event stops before its broadcast (CSMA, external loss)
    READS = 10  #: packet kind read in state s at READS + s + 1 (s = −1 … 2)
    MUTABLE = 14  #: 1 at MUTABLE + s + 1 if state s may still change role
    COUNTS = 18  #: six counters, receptions by outcome (radio.medium.CAUSES order)
    SENT = 24
    IN_RANGE = 25
    FREE = 26  #: head of the list of free reception rows
    LINKS_USED = 27
    SPURIOUS = 28  #: three counters: channel, motion, other
    POOL_AT = 31  #: read position of each random pool (POOLS of them)
    RECEPTIONS = 36  #: reception rows in use
    ARRIVALS = 37  #: foragers' arrivals: F₁ → F₂ in 𝒯 and F₂ → F₁ in 𝒮
    PAID = 38  #: arrivals whose next forager packet carried γ = r
    TURN_UNIFORM = 39  #: 1: the exploration turn α_u is uniform on (−π, π]; 0: N(0, turn_std²)
    ARRIVAL_VELOCITY = 40  #: ṽ of an arrival packet (an ArrivalVelocity)
    PROCESSED = 41  #: arrivals whose packet with γ = r a beacon processed (at least one)
    DISC = 42  #: 1: disc bodies (they avoid each other and never overlap); 0: points


PI_SIZE = 43


class ArrivalVelocity(IntEnum):
    """What ṽ an arrival packet carries (``algorithm.arrival_velocity``)."""

    INBOUND = 0
    NONE = 1
    OUTBOUND = 2


class LossModel(IntEnum):
    """The loss model as the kernels see it (``PI.LOSS_MODEL``)."""

    NONE = 0
    BERNOULLI = 1
    DISTANCE = 2
    EXTERNAL = 3  #: decided in Python (Gilbert–Elliott, blackouts)


class POOL(IntEnum):
    """The random pools (rows of ``RunState.rand``)."""

    UNIFORM = 0  #: policy: U[0, 1)
    NORMAL = 1  #: policy: N(0, 1)
    MU = 2  #: noise: μ ~ N(1, σ²)
    CAP = 3  #: radio: U[0, 1) for the cap's subsets
    LOSS = 4  #: radio: U[0, 1) for loss


POOLS = len(POOL)


class Outcome(IntEnum):
    """Bits of the code a compiled event returns: what Python must do after it."""

    DONE = 0
    SWITCHED = 1  #: the robot changed foraging state (F₁ ↔ F₂)
    BECAME_BEACON = 2  #: a forager became a beacon
    BEACON_HOOK_DUE = 4  #: a beacon stopped before its broadcast: run the extensions
    SEND_DUE = 8  #: the packet in RunState.out is to be sent from Python
    NOT_RUN = 32  #: the event did not run, as a pool could run out: top the pools up and run it
    UPDATED = 64  #: (with BEACON_HOOK_DUE) a forager's packet updated the beacon's weights


#: The bits of a code from this one on carry the state before the event, plus one.
OLD_STATE_SHIFT = 8


class EventOutcome(NamedTuple):
    """What a compiled event left Python to do: its code (:class:`Outcome` bits), by name."""

    old_state: int  #: the robot's state before the event
    switched: bool  #: it changed foraging state (F₁ ↔ F₂)
    became_beacon: bool  #: a forager became a beacon
    hook_due: bool  #: a beacon stopped before its broadcast: run the extensions
    updated: bool  #: (with hook_due) a forager's packet updated the beacon's weights
    send_due: bool  #: the packet in RunState.out is to be sent from Python


_SWITCHED, _BECAME, _HOOK, _UPDATED, _SEND = (
    int(b)
    for b in (
        Outcome.SWITCHED,
        Outcome.BECAME_BEACON,
        Outcome.BEACON_HOOK_DUE,
        Outcome.UPDATED,
        Outcome.SEND_DUE,
    )
)


@functools.cache
def outcome_of(code: int) -> EventOutcome:
    """Return the outcome of a compiled event from its code (the one decoding of the bits).

    Cached: a run returns few distinct codes, and the outcome is immutable.
    """
    return EventOutcome(
        (code >> OLD_STATE_SHIFT) - 1,
        bool(code & _SWITCHED),
        bool(code & _BECAME),
        bool(code & _HOOK),
        bool(code & _UPDATED),
        bool(code & _SEND),
    )


#: Random numbers per pool, at least.
BLOCK = 8192


def pool_width(n: int) -> int:
    """Random numbers held per pool: room for several events of the busiest kind."""
    return max(BLOCK, 4 * n)


def _free_list(rows: int) -> np.ndarray:
    qi = np.zeros((rows, QI_COLUMNS), dtype=np.int64)
    qi[:, QI.NEXT] = np.arange(1, rows + 1)
    qi[-1, QI.NEXT] = -1
    return qi


def _rows(n: int) -> int:
    """Reception rows a run starts with."""
    return max(64, 8 * n)


@dataclass(frozen=True, slots=True)
class Field:
    """One field of :class:`RunState`: its element type, rank, initial value and meaning."""

    dtype: Any  #: numpy element type
    ndim: int
    init: Callable[[int], np.ndarray]  #: the initial array of a run of n robots
    doc: str

    @property
    def numba_type(self) -> Any:
        """The field's numba type in :data:`STATE_TYPE` (a C-contiguous array)."""
        return types.Array(numba.from_dtype(np.dtype(self.dtype)), self.ndim, "C")


def _f(init: Callable[[int], np.ndarray], doc: str) -> Any:
    """Return a field of :class:`RunState`, its element type and rank read from its initial array."""
    probe = init(2)
    return field(metadata={"field": Field(probe.dtype, probe.ndim, init, doc)})


_F8, _I8, _B1 = np.float64, np.int64, np.bool_


def _full(value: float, dtype: Any = np.float64, *shape: int) -> Callable[[int], np.ndarray]:
    """Return the initial array of a per-robot field: shape (n, *shape), filled with ``value``."""
    return lambda n: np.full((n, *shape), value, dtype=dtype)


@dataclass(slots=True, eq=False)
class RunState:
    """The arrays of one run; the class body is the table of its fields.

    One object for the whole run: when the medium grows an array (more
    reception rows, more link rows) or the motion builds a new range-query
    grid, the new array replaces the old one here, so that every holder of
    the state sees it. The fields are listed, with their meaning, in
    :data:`FIELDS` (and under Attributes below).
    """

    # -- per robot (index i = robot id) --
    role: np.ndarray = _f(
        _full(-1, _I8),
        "S_i, the robot's state (eventswarm.model.states; −1: not released or stopped).",
    )
    wants: np.ndarray = _f(_full(-1, _I8), "The packet kind it reads (−1: none).")
    keep_all: np.ndarray = _f(
        _full(0, _I8), "1 if its role may still change to one that reads other packets."
    )
    w: np.ndarray = _f(_full(0.0, _F8, 2), "(ω^{F₁}, ω^{F₂}), the weights it holds as a beacon.")
    u: np.ndarray = _f(
        _full(0.0, _F8, 2, 2), "(u^{F₁}, u^{F₂}), the guide vectors it holds as a beacon."
    )
    period: np.ndarray = _f(_full(0.0), "Τ_i, the period of its clock [s].")
    next_cycle: np.ndarray = _f(_full(np.inf), "The time of its next cycle [s].")
    last_xy: np.ndarray = _f(
        _full(0.0, _F8, 2), "Its position at its previous cycle (the start of its velocity signal)."
    )
    last_t: np.ndarray = _f(_full(0.0), "The time last_xy is from [s].")
    tx_until: np.ndarray = _f(_full(-np.inf), "The end of its latest transmission [s].")
    rx_busy: np.ndarray = _f(
        _full(-np.inf), "The end of the latest reception on the air at it [s]."
    )
    listen_until: np.ndarray = _f(_full(np.inf), "The end of its listen window [s].")
    listen_len: np.ndarray = _f(_full(np.inf), "The length of its listen window [s].")
    beacon_heard_at: np.ndarray = _f(
        _full(-np.inf, _F8, 2),
        "The last two distinct send times of beacon packets it was in range of, latest first.",
    )
    beacon_sent_at: np.ndarray = _f(
        _full(-np.inf, _F8, 2),
        "The last two distinct send times of the beacon packets it sent, latest first.",
    )
    head: np.ndarray = _f(_full(-1, _I8), "The first reception of its buffer (−1: empty).")
    tail: np.ndarray = _f(_full(-1, _I8), "The last reception of its buffer (−1: empty).")
    live: np.ndarray = _f(
        _full(-1, _I8), "The first reception of its buffer that may still be on the air (−1: none)."
    )
    sent_by: np.ndarray = _f(_full(0, _I8), "Packets it sent.")
    heard: np.ndarray = _f(
        _full(0, _I8, 6), "Receptions at it by outcome, columns in radio.medium.CAUSES order."
    )
    arrived: np.ndarray = _f(
        _full(0, _I8),
        "1 from a forager's arrival (F₁ → F₂ in 𝒯 or F₂ → F₁ in 𝒮) until its next forager packet.",
    )
    hold_until: np.ndarray = _f(
        _full(-np.inf),
        "The time before which it does not become a beacon although it hears none "
        "(a retired beacon's hold, extensions.retire_hold; −∞ for every other robot) [s].",
    )
    reward_sent: np.ndarray = _f(
        _full(np.nan),
        "The send time of its last arrival's packet with γ = r, until a beacon processes it "
        "(NaN: none waiting; +∞: prepared, not yet sent) [s].",
    )
    # -- the reception pool, parameters, counters, random pools --
    qf: np.ndarray = _f(
        lambda n: np.zeros((_rows(n), QF_COLUMNS)), "The reception pool, floats (columns QF)."
    )
    qi: np.ndarray = _f(
        lambda n: _free_list(_rows(n)),
        "The reception pool, integers (columns QI); every row starts in the free list.",
    )
    pf: np.ndarray = _f(lambda n: np.zeros(PF_SIZE), "Parameters, floats (slots PF).")
    pi: np.ndarray = _f(
        lambda n: np.zeros(PI_SIZE, dtype=np.int64), "Parameters and counters, integers (slots PI)."
    )
    rand: np.ndarray = _f(
        lambda n: np.zeros((POOLS, pool_width(n))),
        "Pre-drawn random numbers, pool k read forward from pi[PI.POOL_AT + k] "
        "(a pool not attached is never read).",
    )
    links: np.ndarray = _f(
        lambda n: np.zeros((0, 4)),
        "Settled receptions (t0, sender, receiver, cause) when links are logged.",
    )
    out: np.ndarray = _f(
        lambda n: np.zeros(8),
        "The packet of an event that stopped before its broadcast: kind, then the payload.",
    )
    found: np.ndarray = _f(
        lambda n: np.zeros(2 * n, dtype=np.int64),
        "Scratch space of range queries: ids (the second half for sorting them).",
    )
    dist: np.ndarray = _f(lambda n: np.zeros(2 * n), "Scratch space of range queries: distances.")
    # -- where the bodies are (written by the motion step) --
    pos: np.ndarray = _f(_full(0.0, _F8, 2), "Positions [m].")
    heading: np.ndarray = _f(_full(0.0), "Headings α [rad].")
    speed: np.ndarray = _f(_full(0.0), "Speeds [m/s]; 0 for beacons.")
    active: np.ndarray = _f(_full(False, _B1), "Bodies present in the arena.")
    motion_time: np.ndarray = _f(
        lambda n: np.zeros(1), "The time the positions are from (the last motion step) [s]."
    )
    grid_start: np.ndarray = _f(
        lambda n: np.zeros(0, dtype=np.int64),
        "The range-query grid of the current motion step: first body of each cell (empty: scan every body).",
    )
    grid_order: np.ndarray = _f(
        lambda n: np.zeros(0, dtype=np.int64), "The range-query grid: bodies by cell."
    )
    grid_frame: np.ndarray = _f(
        lambda n: np.zeros(5),
        "The range-query grid: origin, cell width and cells per row and column.",
    )
    # -- the arena's obstacles (eventswarm.space.geometry; the rectangle is in pf) --
    edges: np.ndarray = _f(
        lambda n: np.zeros((0, 4)),
        "Every obstacle edge as (x0, y0, x1, y1), polygon after polygon.",
    )
    edge_starts: np.ndarray = _f(
        lambda n: np.zeros(1, dtype=np.int64),
        "Polygon p owns edges[edge_starts[p] : edge_starts[p + 1]].",
    )
    edge_boxes: np.ndarray = _f(
        lambda n: np.zeros((0, 4)), "The bounding box (xmin, ymin, xmax, ymax) of each polygon."
    )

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
        a, b, c = self.pi[PI.SPURIOUS : PI.SPURIOUS + 3].tolist()
        return int(a), int(b), int(c)

    def rewards(self) -> tuple[int, int, int]:
        """Return (arrivals, paid, processed) so far.

        Foragers' arrivals, those whose next packet carried γ = r, and those
        whose packet with γ = r at least one beacon processed.
        """
        return int(self.pi[PI.ARRIVALS]), int(self.pi[PI.PAID]), int(self.pi[PI.PROCESSED])


#: The fields of :class:`RunState`, in the order kernels store them: name → :class:`Field`.
FIELDS: dict[str, Field] = {f.name: f.metadata["field"] for f in fields(RunState)}

RunState.__doc__ = (RunState.__doc__ or "") + (
    "\n    Attributes\n    ----------\n"
    + "".join(f"    {name}\n        {f.doc}\n" for name, f in FIELDS.items())
)


def new_state(n: int) -> RunState:
    """Return the state of a run of ``n`` robots, with nothing in it yet (the fields' initial values)."""
    return RunState(**{name: f.init(n) for name, f in FIELDS.items()})


def warm_state() -> Any:
    """Return the compiled state of two robots, for the kernels' warm-up calls."""
    return compiled(new_state(2))


@jitable
def set_role(s: RunState, i: int, state: int) -> None:
    """Give robot ``i`` the state ``state``, and the packet kind it reads in it.

    The one rule of a change of role, called by the compiled cycle and by
    Python alike.
    """
    s.role[i] = state
    s.wants[i] = s.pi[PI.READS + state + 1]
    s.keep_all[i] = s.pi[PI.MUTABLE + state + 1]


# -- the state as kernels see it -----------------------------------------------------
# A numba structure holding the same arrays: a kernel call then passes one
# pointer, where a tuple of arrays costs microseconds to type and copy.


@structref.register
class _StoreType(types.StructRef):
    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class _CompiledStore(structref.StructRefProxy):
    """The state as kernels see it (built by :func:`compiled`)."""


structref.define_proxy(_CompiledStore, _StoreType, list(FIELDS))

#: The numba type of the state as kernels take it (for kernels' signatures).
STATE_TYPE = _StoreType(fields=[(name, f.numba_type) for name, f in FIELDS.items()])


def _constructor_source(names: list[str], line: int) -> str:
    """Return the source of the kernel that builds the structure from the arrays, one per field.

    Written out from the table rather than by hand. It is compiled as if it
    stood at ``line`` of this file, so that numba caches it with the other
    kernels (its cache is keyed by this file) and a traceback points here.
    """
    body = "".join(f"    s.{name} = {name}\n" for name in names)
    return (
        "\n" * (line - 1)
        + f"def _make({', '.join(names)}):\n"
        + "    s = structref.new(STATE_TYPE)\n"
        + body
        + "    return s\n"
    )


_frame = inspect.currentframe()
# The kernel's globals are this module's: numba, loading it from the cache, looks
# its environment up by the module's name (`__name__`) and reads those globals there.
_namespace: dict[str, Any] = {
    "__name__": __name__,
    "structref": structref,
    "STATE_TYPE": STATE_TYPE,
}
exec(  # noqa: S102 - the source is generated above from the field table, not read from outside
    compile(_constructor_source(list(FIELDS), _frame.f_lineno if _frame else 1), __file__, "exec"),
    _namespace,
)
_make: Callable[..., Any] = kernel()(_namespace["_make"])
del _frame


def compiled(s: RunState) -> Any:
    """Return the state as the kernels take it: the same arrays, in one numba structure.

    With ``NUMBA_DISABLE_JIT=1`` the kernels are plain Python and take the
    state itself.
    """
    if getattr(numba.config, "DISABLE_JIT", False):
        return s
    return _make(*(getattr(s, name) for name in FIELDS))
