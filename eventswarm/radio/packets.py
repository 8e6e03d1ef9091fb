"""The two packet kinds of the swarm's protocol: their sizes and the layout of their payloads.

A beacon broadcasts (ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂}): six scalars. A forager
broadcasts (s, Δ^s, ṽ): its state, its reward and its velocity signal, four
scalars. The kinds index the arrays of the run (airtime per kind, the kind a
robot reads) and are what the compiled cycle writes into a packet.

The layout of each payload is written here once (:class:`BeaconSlot`,
:class:`ForagerSlot`); the compiled cycle, the Python laws and the
environment write and read packets through the functions below, which are
the named views of a payload: ``beacon_u(qf, q, k)`` is u^{s} of the beacon
packet in reception row ``q`` for the state s = k + 1.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike

from eventswarm.core.jit import jitable
from eventswarm.core.state import QF

__all__ = [
    "KIND_BEACON",
    "KIND_FORAGER",
    "SCALARS",
    "BeaconSlot",
    "ForagerSlot",
    "beacon_payload",
    "beacon_u",
    "beacon_w",
    "forager_delta",
    "forager_state",
    "forager_velocity",
    "scalars",
    "write_beacon",
    "write_forager",
]

KIND_BEACON = 0
KIND_FORAGER = 1
#: Scalars in the payload of each kind, indexed by kind.
SCALARS = (6, 4)


class BeaconSlot(IntEnum):
    """Where each value sits in a beacon packet's payload (state s at index s − 1)."""

    W = 0  #: ω^{F₁}, ω^{F₂} at W, W + 1
    U = 2  #: u^{F₁} at U, U + 1; u^{F₂} at U + 2, U + 3


class ForagerSlot(IntEnum):
    """Where each value sits in a forager packet's payload."""

    STATE = 0  #: s, the sender's state
    DELTA = 1  #: Δ^s, its reward
    V = 2  #: ṽ, its velocity signal, at V, V + 1


@jitable
def scalars(kind: int) -> int:
    """Return how many scalars a packet of ``kind`` carries (Python and kernels alike)."""
    return SCALARS[kind]


# -- writing (into a packet's kind and payload: out[0] the kind, out[1:] the payload) -----


@jitable
def write_beacon(out: np.ndarray, w: np.ndarray, u: np.ndarray) -> None:
    """Write a beacon packet of weights ``w`` (2,) and guides ``u`` (2, 2) into ``out``."""
    out[0] = KIND_BEACON
    out[1 + BeaconSlot.W] = w[0]
    out[2 + BeaconSlot.W] = w[1]
    out[1 + BeaconSlot.U] = u[0, 0]
    out[2 + BeaconSlot.U] = u[0, 1]
    out[3 + BeaconSlot.U] = u[1, 0]
    out[4 + BeaconSlot.U] = u[1, 1]


@jitable
def write_forager(out: np.ndarray, state: int, delta: float, vx: float, vy: float) -> None:
    """Write a forager packet (s, Δ^s, ṽ) into ``out``."""
    out[0] = KIND_FORAGER
    out[1 + ForagerSlot.STATE] = state
    out[1 + ForagerSlot.DELTA] = delta
    out[1 + ForagerSlot.V] = vx
    out[2 + ForagerSlot.V] = vy


def beacon_payload(w: ArrayLike, u: ArrayLike) -> tuple[float, ...]:
    """Return the payload of a beacon packet of weights ``w`` and guides ``u``, as Python floats."""
    out = np.zeros(1 + SCALARS[KIND_BEACON])
    write_beacon(out, np.asarray(w, dtype=float), np.asarray(u, dtype=float))
    return tuple(out[1:].tolist())


# -- reading (a reception row of the pool, RunState.qf) ------------------------------------


@jitable
def beacon_w(qf: np.ndarray, q: int, k: int) -> float:
    """ω^{s} of the beacon packet in reception row ``q``, s = k + 1 (before noise)."""
    return qf[q, QF.PAYLOAD + BeaconSlot.W + k]


@jitable
def beacon_u(qf: np.ndarray, q: int, k: int) -> tuple[float, float]:
    """u^{s} of the beacon packet in reception row ``q``, s = k + 1."""
    at = QF.PAYLOAD + BeaconSlot.U + 2 * k
    return qf[q, at], qf[q, at + 1]


@jitable
def forager_state(qf: np.ndarray, q: int) -> float:
    """s, the sender's state, of the forager packet in reception row ``q``."""
    return qf[q, QF.PAYLOAD + ForagerSlot.STATE]


@jitable
def forager_delta(qf: np.ndarray, q: int) -> float:
    """Δ^s of the forager packet in reception row ``q`` (before noise)."""
    return qf[q, QF.PAYLOAD + ForagerSlot.DELTA]


@jitable
def forager_velocity(qf: np.ndarray, q: int) -> tuple[float, float]:
    """ṽ of the forager packet in reception row ``q`` (before noise)."""
    at = QF.PAYLOAD + ForagerSlot.V
    return qf[q, at], qf[q, at + 1]
