"""The radio medium's rules, compiled: who hears a packet, and how each reception ends.

These kernels work on a :class:`~eventswarm.core.state.RunState`. They are the one
implementation of the rules that :mod:`eventswarm.radio.medium` documents
(outcomes, their order of precedence, airtime, half-duplex, listen windows,
collisions with capture, loss, the cap, one packet per sender and window);
:class:`~eventswarm.radio.medium.Medium` is their Python face, and the compiled
robot event (:mod:`eventswarm.swarm.cycle`) calls them directly.

Receptions are rows of the state's pool, linked into one list per receiver
in the order they arrived. A reception's ``flags`` collect what went wrong
with it; it is *settled* (counted under one outcome) when its receiver
drains it, or at once when nothing later can change it and its receiver
will never read it.
"""

from __future__ import annotations

import numpy as np
from numba import types as nt

from eventswarm.core.jit import jitable, kernel
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import (
    PF,
    PI,
    POOL,
    QF,
    QI,
    STATE_TYPE,
    LossModel,
    RunState,
    warm_state,
)
from eventswarm.space.cellgrid import query

__all__ = [
    "drain",
    "flush",
    "neighbours",
    "open_listen_window",
    "receive",
    "release",
    "retire",
    "send",
]

#: Flags of a reception, one per outcome other than ``delivered``.
HD, NL, COLL, LOST, CAP = 1, 2, 4, 8, 16
#: Outcome codes, in ``medium.CAUSES`` order.
DELIVERED, CAPPED = 0, 5


@jitable
def open_listen_window(s: RunState, i: int, t: float) -> None:
    """Open robot ``i``'s listen window of the cycle at ``t``: it closes after ``clock.listen`` · τ_i.

    Only with duty cycling (``clock.listen`` < 1); otherwise a robot listens
    all the time and its window is never closed.
    """
    listen = s.pf[PF.LISTEN]
    if listen < 1.0:
        length = listen * s.period[i]
        s.listen_until[i] = t + length
        s.listen_len[i] = length
        s.pi[PI.DUTY_CYCLED] = 1


@kernel(inline=True)
def cause_of(flags: int) -> int:
    """Outcome of a reception with ``flags``: the first that applies, in ``CAUSES`` order."""
    for k in range(5):
        if flags & (1 << k):
            return k + 1
    return DELIVERED


@kernel(inline=True)
def draw(s: RunState, pool: int) -> float:
    """Next number of random pool ``pool`` (topped up by Python before it can run out)."""
    at = s.pi[PI.POOL_AT + pool]
    s.pi[PI.POOL_AT + pool] = at + 1
    return s.rand[pool, at]


@kernel(signature=nt.int64(STATE_TYPE, nt.int64))
def neighbours(s: RunState, i: int) -> int:
    """Put the active robots within δ of robot ``i`` into ``s.found`` / ``s.dist`` (by id); return how many."""
    return query(
        s.pos,
        s.active,
        i,
        s.pf[PF.RANGE],
        s.grid_start,
        s.grid_order,
        s.grid_frame,
        s.found,
        s.dist,
    )


# -- the reception pool -------------------------------------------------------------


@kernel()
def _settle(s: RunState, j: int, cause: int, t0: float, sender: int) -> None:
    """Count one reception at ``j`` under ``cause``."""
    s.pi[PI.COUNTS + cause] += 1
    s.heard[j, cause] += 1
    if s.pi[PI.LOG_LINKS]:
        k = s.pi[PI.LINKS_USED]
        s.links[k, 0] = t0
        s.links[k, 1] = sender
        s.links[k, 2] = j
        s.links[k, 3] = cause
        s.pi[PI.LINKS_USED] = k + 1


@kernel()
def _settle_row(s: RunState, q: int, cause: int) -> None:
    _settle(s, s.qi[q, QI.RECEIVER], cause, s.qf[q, QF.T0], s.qi[q, QI.SENDER])


@kernel(warm=lambda: (warm_state(), 0), inline=True)
def release(s: RunState, q: int) -> None:
    """Give reception row ``q`` back to the pool."""
    s.qi[q, QI.NEXT] = s.pi[PI.FREE]
    s.pi[PI.FREE] = q
    s.pi[PI.RECEPTIONS] -= 1


def _warm_receive() -> tuple[object, ...]:
    return (warm_state(), 0, 1, 0.0, 0.0, 0, np.zeros(6), 1.0, 0.1, 0)


@kernel(warm=_warm_receive)
def receive(
    s: RunState,
    j: int,
    sender: int,
    t0: float,
    end: float,
    kind: int,
    payload: np.ndarray,
    mu: float,
    dist: float,
    flags: int,
) -> int:
    """Append a reception to the buffer of robot ``j``; return its row."""
    q = s.pi[PI.FREE]
    s.pi[PI.FREE] = s.qi[q, QI.NEXT]
    s.pi[PI.RECEPTIONS] += 1
    s.qf[q, QF.T0] = t0
    s.qf[q, QF.END] = end
    s.qf[q, QF.MU] = mu
    s.qf[q, QF.DIST] = dist
    for k in range(payload.size):
        s.qf[q, QF.PAYLOAD + k] = payload[k]
    s.qi[q, QI.SENDER] = sender
    s.qi[q, QI.KIND] = kind
    s.qi[q, QI.FLAGS] = flags
    s.qi[q, QI.RECEIVER] = j
    s.qi[q, QI.LEN] = payload.size
    s.qi[q, QI.NEXT] = -1
    tail = s.tail[j]
    if tail < 0:
        s.head[j] = q
    else:
        s.qi[tail, QI.NEXT] = q
    s.tail[j] = q
    if s.live[j] < 0:
        s.live[j] = q
    return q


@kernel(inline=True)
def _on_air_from(s: RunState, j: int, t0: float) -> int:
    """Return the first reception of robot ``j``'s buffer that may be on the air at ``t0`` or later.

    Receptions before it ended by ``t0`` whatever their kind, as they started
    more than the longest airtime before it: a buffer that is not drained
    (a radio that only listens) is not walked again from its start.
    """
    longest = max(s.pf[PF.AIRTIME], s.pf[PF.AIRTIME + 1])
    q = s.live[j]
    while q >= 0 and s.qf[q, QF.T0] + longest <= t0:
        q = s.qi[q, QI.NEXT]
    s.live[j] = q
    return q


# -- sending ----------------------------------------------------------------------


@kernel(inline=True)
def _stamp(times: np.ndarray, j: int, t0: float) -> None:
    """Record ``t0`` as the latest of robot ``j``'s two times in ``times``, keeping the previous distinct one."""
    if times[j, 0] != t0:
        times[j, 1] = times[j, 0]
        times[j, 0] = t0


@kernel(inline=True)
def _reads(s: RunState, j: int, kind: int, end: float) -> bool:
    """Whether receiver ``j`` may read a packet of ``kind`` that ends at ``end``.

    It does if it reads that kind now, or if its role may still change
    (``keep_all``) before the reception ends: in sync mode, a forager that
    becomes a beacon at the very instant a forager packet is sent reads it in
    its first window as a beacon, whichever of the two robots runs first.
    """
    return s.wants[j] == kind or (s.keep_all[j] != 0 and s.next_cycle[j] <= end + SLACK)


@kernel()
def _collide(s: RunState, current: int, new: int) -> None:
    """Two receptions overlap at one receiver: both are lost, unless one is stronger by the capture margin."""
    ratio = s.pf[PF.CAPTURE_RATIO]
    # Power ∝ d^−n: the nearer sender is the stronger one.
    if s.qf[new, QF.DIST] * ratio <= s.qf[current, QF.DIST]:
        s.qi[current, QI.FLAGS] |= COLL
    elif s.qf[current, QF.DIST] * ratio <= s.qf[new, QF.DIST]:
        s.qi[new, QI.FLAGS] |= COLL
    else:
        s.qi[current, QI.FLAGS] |= COLL
        s.qi[new, QI.FLAGS] |= COLL


@kernel(
    signature=nt.void(
        STATE_TYPE, nt.int64, nt.float64, nt.int64, nt.float64[::1], nt.int64, nt.boolean[::1]
    )
)
def send(
    s: RunState, sender: int, t0: float, kind: int, payload: np.ndarray, m: int, lost: np.ndarray
) -> None:
    """Put a packet of ``sender`` on the air at ``t0``; its receivers are the first ``m`` of ``s.found``.

    Works out every in-range reception: which start already doomed (receiver
    transmitting, not listening, busy with another reception, lost), and
    what this transmission does to receptions in progress (at the sender,
    half-duplex; at the receivers, collisions). ``lost`` marks receptions a
    loss model run in Python has dropped (empty: none).
    """
    air = s.pf[PF.AIRTIME + kind]
    end = t0 + air
    s.pi[PI.SENT] += 1
    s.sent_by[sender] += 1
    half_duplex = s.pi[PI.HALF_DUPLEX] != 0
    collisions = s.pi[PI.COLLISIONS] != 0
    if end > t0:
        if half_duplex:
            # The sender cannot go on receiving what is on the air now.
            q = _on_air_from(s, sender, t0)
            while q >= 0:
                if s.qf[q, QF.END] > t0:
                    s.qi[q, QI.FLAGS] |= HD
                q = s.qi[q, QI.NEXT]
        s.tx_until[sender] = max(s.tx_until[sender], end)
    if kind == 0:
        _stamp(s.beacon_sent_at, sender, t0)
        for k in range(m):
            _stamp(s.beacon_heard_at, s.found[k], t0)
    elif s.reward_sent[sender] == np.inf:
        # The forager's packet with γ = r after an arrival: when it left is what identifies
        # its receptions (rewards.processed).
        s.reward_sent[sender] = t0
    if m == 0:
        return
    s.pi[PI.IN_RANGE] += m
    any_air = s.pf[PF.AIRTIME] > 0.0 or s.pf[PF.AIRTIME + 1] > 0.0
    # Nothing later can change a reception without airtime, or without
    # collisions and half-duplex.
    sealed = air == 0.0 or not (collisions or half_duplex)
    loss_model = s.pi[PI.LOSS_MODEL]
    duty = s.pi[PI.DUTY_CYCLED] != 0
    for k in range(m):
        j = s.found[k]
        d = s.dist[k]
        busy = False
        if end > t0:
            busy = s.rx_busy[j] > t0
            s.rx_busy[j] = max(s.rx_busy[j], end)
        flags = 0
        if half_duplex and any_air and s.tx_until[j] > t0:
            flags |= HD
        if duty:
            # A receiver whose next cycle is due now has not opened its new
            # window yet when SimPy runs this sender first: judge the
            # reception against that window, so that the order of robots at
            # one instant does not matter.
            until = s.listen_until[j]
            if s.next_cycle[j] <= t0 + SLACK:
                until = s.next_cycle[j] + s.listen_len[j]
            if end > until:
                flags |= NL
        if loss_model == LossModel.BERNOULLI:
            if draw(s, POOL.LOSS) < s.pf[PF.LOSS]:
                flags |= LOST
        elif loss_model == LossModel.DISTANCE:
            # Loss rises linearly from 0 at onset·δ to 1 at δ.
            p = min(1.0, max(0.0, (d - s.pf[PF.LOSS_ONSET]) / s.pf[PF.LOSS_SPAN]))
            if draw(s, POOL.LOSS) < p:
                flags |= LOST
        if lost.size and lost[k]:
            flags |= LOST
        # μ is drawn for every reception, read or not, so that the noise
        # stream does not depend on what becomes of a packet.
        mu = draw(s, POOL.MU)
        if sealed:
            # Settle at once all but the successful receptions the receiver will read.
            if flags == 0 and _reads(s, j, kind, end):
                receive(s, j, sender, t0, end, kind, payload, mu, d, 0)
            else:
                _settle(s, j, cause_of(flags), t0, sender)
            continue
        new = receive(s, j, sender, t0, end, kind, payload, mu, d, flags)
        if collisions and busy:
            # Every reception still on the air at j overlaps this one.
            q = _on_air_from(s, j, t0)
            while q >= 0:
                if q != new and s.qf[q, QF.END] > t0:
                    _collide(s, q, new)
                q = s.qi[q, QI.NEXT]


# -- receiving --------------------------------------------------------------------


@kernel(signature=nt.int64[::1](STATE_TYPE, nt.int64, nt.float64, nt.int64, nt.int64, nt.boolean))
def drain(
    s: RunState, i: int, t: float, kind: int, max_signals: int, cap_first: bool
) -> np.ndarray:
    """Hand robot ``i`` the receptions of ``kind`` of the window ending at ``t``; return their rows.

    Every reception that ended before ``t`` is settled: failures under their
    cause, successful ones of another kind as delivered, and successful ones
    of ``kind`` as delivered up to ``max_signals`` (0: no cap) and capped
    beyond. Of several packets from one sender only the latest is handed
    over (the others count as delivered); the cap then applies to senders,
    keeping a uniform random subset, or the earliest with ``cap_first``.
    Receptions still on the air stay in the buffer. The rows returned are
    counted as delivered but still hold their values: the caller reads them,
    then gives them back with :func:`release`.
    """
    limit = t - SLACK
    count = 0
    q = s.head[i]
    while q >= 0:
        count += 1
        q = s.qi[q, QI.NEXT]
    wanted = np.empty(count, dtype=np.int64)
    nw = 0
    head = tail = -1
    q = s.head[i]
    while q >= 0:
        nxt = s.qi[q, QI.NEXT]
        if s.qf[q, QF.END] > limit:
            # Still on the air: it stays, in its order.
            if tail < 0:
                head = q
            else:
                s.qi[tail, QI.NEXT] = q
            tail = q
            s.qi[q, QI.NEXT] = -1
        elif s.qi[q, QI.FLAGS] == 0 and s.qi[q, QI.KIND] == kind:
            wanted[nw] = q
            nw += 1
        else:
            _settle_row(s, q, cause_of(s.qi[q, QI.FLAGS]))
            release(s, q)
        q = nxt
    s.head[i] = head
    s.live[i] = head
    s.tail[i] = tail
    if nw > 1:
        # 𝓑_f(k) and 𝓕_b(k) are sets of robots: a robot heard twice in one
        # window (drifting clocks) counts once, with its latest values.
        kept = 0
        for a in range(nw):
            q = wanted[a]
            later = False
            for b in range(a + 1, nw):
                if s.qi[wanted[b], QI.SENDER] == s.qi[q, QI.SENDER]:
                    later = True
                    break
            if later:
                _settle_row(s, q, DELIVERED)
                release(s, q)
            else:
                wanted[kept] = q
                kept += 1
        nw = kept
    if 0 < max_signals < nw:
        chosen = np.zeros(nw, dtype=np.bool_)
        if cap_first:
            chosen[:max_signals] = True
        else:
            # A partial Fisher–Yates shuffle: a uniform random subset.
            slots = np.arange(nw)
            for k in range(max_signals):
                r = k + int(draw(s, POOL.CAP) * (nw - k))
                slots[k], slots[r] = slots[r], slots[k]
            for k in range(max_signals):
                chosen[slots[k]] = True
        kept = 0
        for a in range(nw):
            q = wanted[a]
            if chosen[a]:
                wanted[kept] = q
                kept += 1
            else:
                s.qi[q, QI.FLAGS] = CAP
                _settle_row(s, q, CAPPED)
                release(s, q)
        nw = kept
    for a in range(nw):
        _settle_row(s, wanted[a], DELIVERED)
    return wanted[:nw]


@kernel(warm=lambda: (warm_state(), 0))
def retire(s: RunState, i: int) -> None:
    """Robot ``i`` leaves: what it was receiving is counted as not received."""
    q = s.head[i]
    while q >= 0:
        nxt = s.qi[q, QI.NEXT]
        _settle_row(s, q, cause_of(s.qi[q, QI.FLAGS] | NL))
        release(s, q)
        q = nxt
    s.head[i] = -1
    s.tail[i] = -1
    s.live[i] = -1


@kernel(warm=lambda: (warm_state(),))
def flush(s: RunState) -> None:
    """Count what is left in every buffer by its state now, and empty the buffers."""
    for i in range(s.role.shape[0]):
        q = s.head[i]
        while q >= 0:
            nxt = s.qi[q, QI.NEXT]
            _settle_row(s, q, cause_of(s.qi[q, QI.FLAGS]))
            release(s, q)
            q = nxt
        s.head[i] = -1
        s.tail[i] = -1
        s.live[i] = -1
