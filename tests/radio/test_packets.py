"""Tests of the packets' payload layout and its named views (eventswarm.radio.packets)."""

from __future__ import annotations

import numpy as np

from eventswarm.core.state import QF, QF_COLUMNS
from eventswarm.radio.packets import (
    KIND_BEACON,
    KIND_FORAGER,
    SCALARS,
    beacon_payload,
    beacon_u,
    beacon_w,
    forager_delta,
    forager_state,
    forager_velocity,
    write_beacon,
    write_forager,
)


def test_a_beacon_packet_carries_its_weights_then_its_guides() -> None:
    w = np.array([0.25, 0.75])
    u = np.array([[1.0, 2.0], [3.0, 4.0]])
    # The protocol's order: ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂}.
    assert beacon_payload(w, u) == (0.25, 0.75, 1.0, 2.0, 3.0, 4.0)
    out = np.zeros(8)
    write_beacon(out, w, u)
    assert out[0] == KIND_BEACON and len(beacon_payload(w, u)) == SCALARS[KIND_BEACON]
    # A reception row holding that payload reads back through the views.
    qf = np.zeros((2, QF_COLUMNS))
    qf[1, QF.PAYLOAD : QF.PAYLOAD + 6] = out[1:7]
    assert [beacon_w(qf, 1, k) for k in (0, 1)] == [0.25, 0.75]
    assert beacon_u(qf, 1, 0) == (1.0, 2.0) and beacon_u(qf, 1, 1) == (3.0, 4.0)


def test_a_forager_packet_carries_its_state_reward_and_velocity() -> None:
    out = np.zeros(8)
    write_forager(out, 2, 0.5, -1.0, 3.0)
    assert out[0] == KIND_FORAGER
    assert out[1:5].tolist() == [2.0, 0.5, -1.0, 3.0]
    qf = np.zeros((1, QF_COLUMNS))
    qf[0, QF.PAYLOAD : QF.PAYLOAD + SCALARS[KIND_FORAGER]] = out[1:5]
    assert forager_state(qf, 0) == 2.0
    assert forager_delta(qf, 0) == 0.5
    assert forager_velocity(qf, 0) == (-1.0, 3.0)
