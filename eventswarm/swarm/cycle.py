"""One event of a self-guided robot, compiled: drain, control law, broadcast.

:func:`self_guided_cycle` is what a robot's SimPy process runs at each of its
cycles under the ``self-guided`` policy (Algorithms 1 and 2 of the paper):

1. drain what it heard in the window that just ended (:func:`eventswarm.radio.rules.drain`);
2. as a beacon, update ω^s and u^s from the foragers heard; as a forager,
   become a beacon if it heard none (and is not a retired beacon in its
   hold), otherwise check its transition from
   where it is, then compute its reward Δ and its velocity signal in the
   state it is in now, then its next heading (Algorithm 2's order);
3. broadcast (beacon: ω and u of both states; forager: s, Δ and ṽ).

The equations are those of :mod:`eventswarm.model.equations`, compiled from the
same source. What the event cannot do itself it reports in the bits of its
return code (:mod:`eventswarm.core.state`): a change of state to log, a beacon's
extensions to run, or a packet to send from Python (CSMA, a loss model or
fault decided in Python).
"""

from __future__ import annotations

import math

import numpy as np

from eventswarm.core.jit import kernel
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import (
    OLD_STATE_SHIFT,
    PF,
    PI,
    POOL,
    QF,
    QI,
    Outcome,
    RunState,
    set_role,
    warm_state,
)
from eventswarm.model import equations
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.radio.packets import (
    KIND_BEACON,
    KIND_FORAGER,
    beacon_u,
    beacon_w,
    forager_delta,
    forager_state,
    forager_velocity,
    scalars,
    write_beacon,
    write_forager,
)
from eventswarm.radio.rules import (
    drain,
    draw,
    neighbours,
    open_listen_window,
    release,
    send,
)

__all__ = ["count_spurious", "self_guided_cycle"]


@kernel(inline=True)
def _before(times: np.ndarray, j: int, t: float) -> float:
    """Return the latest of robot ``j``'s two recorded send times (``times``) before ``t``."""
    # Packets sent at the instant t itself (in sync mode) belong to the next
    # window; the one before them is then the latest of this window.
    latest = times[j, 0]
    return latest if latest < t - SLACK else times[j, 1]


@kernel(inline=True)
def _beacon_packet(s: RunState, i: int) -> None:
    """Leave beacon ``i``'s packet in ``s.out``: its kind, then ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂}."""
    write_beacon(s.out, s.w[i], s.u[i])


@kernel(inline=True)
def _finish(s: RunState, i: int, t: float, m: int, code: int) -> int:
    """Broadcast the packet left in ``s.out`` (or leave it to Python); ``m`` < 0: query the receivers."""
    if s.pi[PI.SEND_IN_PYTHON]:
        return code | Outcome.SEND_DUE
    kind = int(s.out[0])
    size = scalars(kind)
    if m < 0:
        m = neighbours(s, i)
    send(s, i, t, kind, s.out[1 : 1 + size], m, np.zeros(0, dtype=np.bool_))
    return code


@kernel(inline=True)
def _short(s: RunState) -> bool:
    """Whether one event could run out of a random pool, of reception rows or of link rows.

    One event draws fewer numbers of each pool than there are robots (plus
    two), and adds fewer receptions and links than that to what is held.
    """
    need = s.role.shape[0] + 2
    width = s.rand.shape[1]
    for k in range(s.rand.shape[0]):
        if width - s.pi[PI.POOL_AT + k] < need:
            return True
    if s.qf.shape[0] - s.pi[PI.RECEPTIONS] < need:
        return True
    return (
        s.pi[PI.LOG_LINKS] != 0
        and s.links.shape[0] - s.pi[PI.LINKS_USED] < s.pi[PI.RECEPTIONS] + need
    )


@kernel(inline=True)
def _count_processed_reward(s: RunState, q: int) -> None:
    """Count reception ``q``, processed by a beacon, if it is an arrival's packet with γ = r not yet counted."""
    j = s.qi[q, QI.SENDER]
    if s.qf[q, QF.T0] == s.reward_sent[j]:
        s.pi[PI.PROCESSED] += 1
        s.reward_sent[j] = math.nan  # one count per arrival, however many beacons process it


@kernel(internal=True)
def _beacon_cycle(s: RunState, i: int, t: float) -> tuple[int, int]:
    """Algorithm 1: update ω^s and u^s from the foragers heard; leave them in ``s.out``.

    Returns the event's code and the receivers found (−1: not queried).
    """
    rows = drain(s, i, t, KIND_FORAGER, s.pi[PI.MAX_SIGNALS], s.pi[PI.CAP_FIRST] != 0)
    m = rows.size
    if m:
        rho = s.pf[PF.RHO]
        deltas = np.empty(m)
        velocities = np.empty((m, 2))
        for st in (F1, F2):
            k = 0
            for a in range(m):
                q = rows[a]
                if forager_state(s.qf, q) == st:
                    mu = s.qf[q, QF.MU]
                    deltas[k] = forager_delta(s.qf, q)
                    vx, vy = equations.noisy_velocity(forager_velocity(s.qf, q), mu)
                    velocities[k, 0] = vx
                    velocities[k, 1] = vy
                    k += 1
            if k:
                # ω^s and u^s of state s live at index s − 1.
                s.w[i, st - 1] = equations.weight_update(s.w[i, st - 1], deltas[:k], rho)
                u = s.u[i, st - 1]
                u[0], u[1] = equations.guide_update((u[0], u[1]), velocities[:k], rho)
        for a in range(m):
            _count_processed_reward(s, rows[a])
            release(s, rows[a])
    if s.pi[PI.BEACON_HOOK]:
        # The extensions decide, in Python, whether it retires or moves before it sends.
        s.out[0] = -1
        return Outcome.BEACON_HOOK_DUE | (Outcome.UPDATED if m else 0), -1
    _beacon_packet(s, i)
    return Outcome.DONE, -1


@kernel(warm=lambda: (warm_state(), 0, 1.0))
def count_spurious(s: RunState, i: int, t: float) -> int:
    """Count forager ``i``, becoming a beacon at ``t``, as spurious if a beacon is within range δ.

    Under its cause: ``channel`` (it was within range of a beacon packet sent
    in the window, and lost it), ``motion`` (a beacon in range now sent in the
    window while the forager was out of its range) or ``other`` (no beacon in
    range now sent in the window). What the simulator measures, whatever
    controller made the robot a beacon (:mod:`eventswarm.swarm.controlled`).
    Returns how many robots are within range (they are in ``s.found``).
    """
    m = neighbours(s, i)
    start = t - s.period[i] - SLACK
    spurious = False
    motion = False
    for k in range(m):
        j = s.found[k]
        if s.role[j] == BEACON:
            spurious = True
            if _before(s.beacon_sent_at, j, t) >= start:
                motion = True
    if spurious:
        if _before(s.beacon_heard_at, i, t) >= start:
            s.pi[PI.SPURIOUS] += 1
        elif motion:
            s.pi[PI.SPURIOUS + 1] += 1
        else:
            s.pi[PI.SPURIOUS + 2] += 1
    return m


@kernel(internal=True)
def _become_beacon(s: RunState, i: int, t: float) -> int:
    """Turn forager ``i`` into a static beacon with ω = 0 and u = 0 (``eq:statetrans``, ``eq:dynbeac``).

    Counted as spurious if a beacon is within range δ although none was heard
    in the last window (:func:`count_spurious`). Returns how many robots are
    within range (they are in ``s.found``).
    """
    m = count_spurious(s, i, t)
    s.speed[i] = 0.0
    s.w[i] = 0.0
    s.u[i] = 0.0
    set_role(s, i, BEACON)
    return m


@kernel(internal=True)
def _forager_cycle(s: RunState, i: int, t: float) -> tuple[int, int]:
    """Algorithm 2: transition, then reward and packet in the state now, then velocity.

    The order is the paper's. Its loop ends with the check of
    ``eq:statetrans`` from the position reached, so the cycle that follows
    broadcasts Δ in the new state, and ``eq:v2`` turns the *next* velocity
    round. Here the check that ends one iteration opens the event of the
    next: a forager that reaches 𝒯 as F₁ becomes F₂ and, in the same event,
    broadcasts Δ^{F₂} with γ = r (it is in 𝒯), then turns round. The packet
    is left in ``s.out``.

    Returns the event's code and the receivers found (−1: not queried).
    """
    rows = drain(s, i, t, KIND_BEACON, 0, False)
    old_state = s.role[i]
    old = (old_state + 1) << OLD_STATE_SHIFT
    m = rows.size
    if m == 0 and equations.may_become_beacon(t, s.hold_until[i]):
        # eq:statetrans, first case: no beacon in 𝒟_a → become a beacon
        # (unless it is a retired beacon still in its hold: it then forages
        # on with nothing heard, and explores).
        near = _become_beacon(s, i, t)
        _beacon_packet(s, i)
        return Outcome.BECAME_BEACON | old, near

    x, y = s.pos[i, 0], s.pos[i, 1]
    in_nest = equations.in_disc(x, y, s.pf[PF.NEST], s.pf[PF.NEST + 1], s.pf[PF.NEST + 2])
    in_target = equations.in_disc(x, y, s.pf[PF.TARGET], s.pf[PF.TARGET + 1], s.pf[PF.TARGET + 2])
    code = Outcome.DONE
    state = equations.transition(old_state, True, in_nest, in_target)
    if state != old_state:
        set_role(s, i, state)
        s.pi[PI.ARRIVALS] += 1
        s.arrived[i] = 1
        code = Outcome.SWITCHED | old

    k_own, k_opp = state - 1, 2 - state  # the indices of s and s̄
    own = np.empty(m)
    opp = np.empty(m)
    guides = np.empty((m, 2))
    qf = s.qf  # read once (giving rows back does not replace it)
    for a in range(m):
        q = rows[a]
        mu = qf[q, QF.MU]
        own[a] = equations.noisy_weight(beacon_w(qf, q, k_own), mu)
        opp[a] = equations.noisy_weight(beacon_w(qf, q, k_opp), mu)
        guides[a, 0], guides[a, 1] = beacon_u(qf, q, k_opp)
        release(s, q)
    delta = equations.reward(state, in_nest, in_target, own, s.pf[PF.LAM], s.pf[PF.REWARD])
    if s.arrived[i]:
        # The first packet after an arrival: did it carry γ = r?
        s.arrived[i] = 0
        if equations.reward_gamma(state, in_nest, in_target, s.pf[PF.REWARD]) > 0.0:
            s.pi[PI.PAID] += 1
            s.reward_sent[i] = math.inf  # the packet prepared now; send() stamps its time
    elif s.reward_sent[i] == math.inf:
        s.reward_sent[i] = math.nan  # the packet with γ = r was never sent (carrier sense)

    alpha = s.heading[i]
    if s.pi[PI.HEADING_SIGNAL]:
        speed = s.speed[i]
        vx, vy = speed * math.cos(alpha), speed * math.sin(alpha)
    else:
        # The average velocity since the previous cycle (or the release),
        # over the time between the motion steps the two positions come from.
        elapsed = s.motion_time[0] - s.last_t[i]
        if elapsed > 0.0:
            vx, vy = (x - s.last_xy[i, 0]) / elapsed, (y - s.last_xy[i, 1]) / elapsed
        else:
            vx = vy = 0.0
    s.last_xy[i, 0] = x
    s.last_xy[i, 1] = y
    s.last_t[i] = s.motion_time[0]

    if state != old_state:
        # eq:v2: the state has just changed, so the next velocity is the reverse.
        s.heading[i] = equations.turnaround(alpha)
        vx, vy = equations.arrival_velocity(vx, vy, s.pi[PI.ARRIVAL_VELOCITY])
    else:
        gx = gy = math.nan
        if draw(s, POOL.UNIFORM) >= s.pf[PF.EPSILON]:
            gx, gy = equations.guidance_vector(opp, guides, s.pf[PF.V0], s.pf[PF.W_MIN])
        if math.isnan(gx):
            # Exploration (probability ε), or no guidance to follow.
            if s.pi[PI.TURN_UNIFORM]:
                alpha_u = equations.uniform_turn(draw(s, POOL.UNIFORM))
            else:
                alpha_u = s.pf[PF.TURN_STD] * draw(s, POOL.NORMAL)
            s.heading[i] = equations.exploration_heading(alpha, alpha_u)
        else:
            s.heading[i] = math.atan2(gy, gx)
    write_forager(s.out, state, delta, vx, vy)
    return code, -1


@kernel(warm=lambda: (warm_state(), 0, 1.0, 2.0))
def self_guided_cycle(s: RunState, i: int, t: float, nxt: float) -> int:
    """Run the cycle of robot ``i`` at time ``t``; its next cycle is at ``nxt``. Returns the event's code.

    An event that could run out of pre-drawn numbers or of rows does not run
    and returns ``Outcome.NOT_RUN``: Python tops the state up (``StateView.ready``) and
    runs it again.
    """
    if _short(s):
        return Outcome.NOT_RUN
    s.next_cycle[i] = nxt
    open_listen_window(s, i, t)
    if s.role[i] == BEACON:
        code, m = _beacon_cycle(s, i, t)
    else:
        code, m = _forager_cycle(s, i, t)
    if code & Outcome.BEACON_HOOK_DUE:
        return code
    return _finish(s, i, t, m, code)
