"""The radio medium: one-hop broadcast within range δ, and what can go wrong.

A broadcast from robot ``s`` at time ``t0`` is heard by the active robots
within range δ of ``s`` at ``t0`` (positions as of the last motion step).
Each such *reception* occupies the receiver from ``t0`` to ``t0 + airtime``
and ends in exactly one outcome, counted in :attr:`Medium.counts`:

``delivered``
    received, and handed to the robot at its next cycle;
``half_duplex``
    the receiver was transmitting at some point of the reception
    (``radio.half_duplex``);
``not_listening``
    the reception did not fall wholly inside the receiver's listen window
    (``clock.listen`` < 1);
``collided``
    it overlapped in time with another reception at the same receiver
    (``radio.collisions``); both are lost unless one is stronger by the
    capture margin ``radio.capture`` [dB], received power ∝ d^−n;
``lost``
    dropped by the loss model (``radio.loss_model``);
``capped``
    received, but beyond the number of signals the robot processes per
    window (``algorithm.max_signals``, applied by the control law).

When several causes apply, the first in that order is counted. Receptions
are settled when their receiver drains its buffer, and the rest at the end of
the run (:meth:`Medium.flush`), so that afterwards
``in_range = delivered + half_duplex + not_listening + collided + lost + capped``.

The multiplicative noise of the paper, μ ~ N(1, σ²), is drawn once per
reception here and applied by the receiver to what it reads.

Radio state (transmitting-until, busy-until) lives in numpy arrays and the
receivers of a packet are handled vectorised; only the bookkeeping of each
reception in its receiver's buffer is per receiver.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .channel import sort_sealed
from .params import RadioParams
from .randomness import BufferedStream

if TYPE_CHECKING:
    from .motion import Motion

__all__ = ["CAUSES", "KIND_BEACON", "KIND_FORAGER", "Medium", "Packet", "Reception"]

#: Outcomes of a reception, in the order used to pick one cause.
CAUSES = ("delivered", "half_duplex", "not_listening", "collided", "lost", "capped")
_HD, _NL, _COLL, _LOST, _CAP = 1, 2, 4, 8, 16
_FLAG_CAUSE = {0: 0}
for _flags in range(1, 32):
    _FLAG_CAUSE[_flags] = next(
        c for c, bit in enumerate((_HD, _NL, _COLL, _LOST, _CAP), 1) if _flags & bit
    )
_CAUSE_OF = np.array([_FLAG_CAUSE[f] for f in range(32)], dtype=np.intp)

#: Packet kinds: a beacon sends (ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂}), six scalars;
#: a forager sends (s, Δ^s, ṽ), four scalars.
KIND_BEACON = 0
KIND_FORAGER = 1
_SCALARS = {KIND_BEACON: 6, KIND_FORAGER: 4}

#: A drain takes the receptions that ended at least this long before it:
#: in ``sync`` mode a packet sent at the very instant of a cycle belongs to
#: the next cycle (the paper's lock-step), whatever the rounding of clocks.
_EPS = 1e-9


@dataclass(slots=True, eq=False)
class Packet:
    """One broadcast: who sent what, when, for how long."""

    sender: int
    t0: float
    end: float
    kind: int
    payload: tuple[float, ...]


@dataclass(slots=True, eq=False)
class Reception:
    """One packet at one receiver; ``flags`` collects what went wrong."""

    packet: Packet
    receiver: int
    mu: float
    dist: float
    flags: int


class Medium:
    """The shared channel of one run.

    Parameters
    ----------
    params : RadioParams
        Range, airtime, reception rules and loss model.
    motion : Motion
        Where the bodies are (range queries).
    n : int
        Number of robots.
    rng : numpy.random.Generator
        The ``radio`` stream (loss draws, cap subsets).
    noise_rng : numpy.random.Generator
        The ``noise`` stream (μ per reception).
    sigma2 : float
        σ², the variance of μ.
    log_links : bool
        Keep one row per ended reception in :attr:`links`.
    """

    def __init__(
        self,
        params: RadioParams,
        motion: Motion,
        n: int,
        rng: np.random.Generator,
        noise_rng: np.random.Generator,
        sigma2: float,
        log_links: bool = False,
    ) -> None:
        self.params = params
        self.motion = motion
        self.n = n
        self.rng = rng
        self.noise_rng = noise_rng
        self.sigma = math.sqrt(sigma2)
        self.tx_until = np.full(n, -math.inf)
        self.rx_busy_until = np.full(n, -math.inf)
        self.listen_until = np.full(n, math.inf)
        self.listen_len = np.full(n, math.inf)
        #: Time of each robot's next cycle, kept up to date by the robots.
        self.next_cycle = np.full(n, math.inf)
        #: Receptions that may still be on the air at each robot (collisions only).
        self.on_air: list[list[Reception]] = [[] for _ in range(n)]
        self.buffers: list[list[Reception]] = [[] for _ in range(n)]
        self.sent = 0
        self.in_range = 0
        self.backoffs = 0
        self.csma_dropped = 0
        # Counters are kept where they are cheapest to bump from the hot
        # paths (Python ints and lists, arrays of received ids); the public
        # ``counts``, ``heard_by`` and ``sent_by`` add them up.
        self._counts = np.zeros(len(CAUSES), dtype=np.int64)
        self._delivered = 0
        self._sent_by = [0] * n
        self._delivered_by = [0] * n
        self._unread_chunks: list[NDArray[np.intp]] = []
        self._heard_by = np.zeros((n, len(CAUSES)), dtype=np.int64)
        # Deliveries settled at once, kept apart: a 1-D scatter is cheaper.
        self._unread = np.zeros(n, dtype=np.int64)
        self.log_links = log_links
        self.links: list[tuple[float, int, int, int]] = []
        self._link_chunks: list[NDArray[np.float64]] = []
        #: The packet kind each robot reads (−1: none); kept up to date by the
        #: world as robots change role.
        self.wants = np.full(n, -1, dtype=np.int64)
        #: Robots whose role can still change: a reception that ends after
        #: their next cycle is kept, whatever its kind, as they may read it
        #: in a new role.
        self.keep_all = np.zeros(n, dtype=bool)
        self._airtime = {kind: self.airtime(kind) for kind in _SCALARS}
        # Capture needs d_far / d_near ≥ 10^(margin / (10 n)); a ratio beyond
        # any float is no capture at all (inf never satisfies the test).
        exponent = params.capture / (10.0 * params.path_loss_exponent)
        self._capture_ratio = 10.0**exponent if exponent < 300.0 else math.inf
        #: Faults that stop deliveries: called with (t0, sender, receivers),
        #: returns which receptions are lost (see :mod:`eventswarm.faults`).
        self.blackout: Callable[[float, int, NDArray[np.intp]], NDArray[np.bool_]] | None = None
        self._ge_bad: dict[tuple[int, int], bool] = {}
        self._pool = np.empty(0)
        self._cap_stream = BufferedStream(np.random.default_rng(rng.integers(2**63)))
        self._pool_at = 0
        self._any_airtime = any(air > 0.0 for air in self._airtime.values())
        self._duty_cycled = False
        self._lossy = params.loss_model != "bernoulli" or params.loss > 0.0
        self._sealed = {
            kind: air == 0.0 or not (params.collisions or params.half_duplex)
            for kind, air in self._airtime.items()
        }
        # The last two distinct send times of a beacon packet that each robot
        # was within range of, whatever became of the reception ([latest, the
        # one before]), and of those it sent: they tell a beacon missed on the
        # channel from one that was out of range (beacon_near_before). Plain
        # lists: a few receivers per packet cost less in Python than in numpy.
        self._beacon_near = [[-math.inf, -math.inf] for _ in range(n)]
        self._beacon_sent = [[-math.inf, -math.inf] for _ in range(n)]

    # -- physics ----------------------------------------------------------------

    def _mu(self, m: int) -> NDArray[np.float64]:
        """Return ``m`` draws of the noise μ ~ N(1, σ²), taken from a pre-drawn pool."""
        if self.sigma == 0.0:
            return np.ones(m)
        if self._pool_at + m > self._pool.size:
            self._pool = 1.0 + self.sigma * self.noise_rng.standard_normal(max(8192, m))
            self._pool_at = 0
        out = self._pool[self._pool_at : self._pool_at + m]
        self._pool_at += m
        return out

    def airtime(self, kind: int) -> float:
        """Time a packet of ``kind`` occupies the air [s].

        ``radio.preamble + bits / radio.bitrate`` when a bitrate is given, with
        ``bits = radio.header_bits + scalars · radio.scalar_bits``; otherwise
        ``radio.airtime``.
        """
        p = self.params
        if p.bitrate > 0.0:
            bits = p.header_bits + _SCALARS[kind] * p.scalar_bits
            return p.preamble + bits / p.bitrate
        return p.airtime

    def channel_busy(self, i: int, t: float) -> bool:
        """Carrier sense: whether robot ``i`` hears a transmission on the air at ``t``."""
        return bool(self.rx_busy_until[i] > t)

    def _loss(
        self, sender: int, receivers: NDArray[np.intp], dist: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        p = self.params
        m = receivers.size
        if p.loss_model == "bernoulli":
            if p.loss <= 0.0:
                return np.zeros(m, dtype=bool)
            return self.rng.random(m) < p.loss
        if p.loss_model == "distance":
            # Loss rises linearly from 0 at onset·δ to 1 at δ.
            onset = p.distance_loss_onset * p.range
            span = max(p.range - onset, 1e-12)
            prob = np.clip((dist - onset) / span, 0.0, 1.0)
            return self.rng.random(m) < prob
        # Gilbert–Elliott: each directed link steps its two-state chain once
        # per packet on it, then loses the packet with its state's probability.
        u = self.rng.random((m, 2))
        lost = np.zeros(m, dtype=bool)
        for k, j in enumerate(receivers.tolist()):
            key = (sender, j)
            bad = self._ge_bad.get(key, False)
            bad = (u[k, 0] >= p.ge_p_bad_good) if bad else (u[k, 0] < p.ge_p_good_bad)
            self._ge_bad[key] = bool(bad)
            lost[k] = u[k, 1] < (p.ge_loss_bad if bad else p.ge_loss_good)
        return lost

    # -- sending ------------------------------------------------------------------

    def broadcast(self, sender: int, t0: float, kind: int, payload: tuple[float, ...]) -> Packet:
        """Put a packet of ``sender`` on the air at ``t0``.

        Works out every in-range reception: which start already doomed
        (receiver transmitting, not listening, busy with another reception,
        lost), and what this transmission does to receptions in progress (at
        the sender, half-duplex; at the receivers, collisions).
        """
        p = self.params
        end = t0 + self._airtime[kind]
        packet = Packet(sender, t0, end, kind, payload)
        self.sent += 1
        self._sent_by[sender] += 1

        if end > t0:
            if p.half_duplex:
                # The sender cannot go on receiving what is on the air now.
                for rec in self.buffers[sender]:
                    if rec.packet.end > t0:
                        rec.flags |= _HD
            self.tx_until[sender] = max(self.tx_until[sender], end)

        receivers, dist = self.motion.neighbours(sender, p.range)
        m = receivers.size
        if kind == KIND_BEACON:
            _stamp(self._beacon_sent, (sender,), t0)
            if m:
                _stamp(self._beacon_near, receivers.tolist(), t0)
        if m == 0:
            return packet
        self.in_range += m
        airborne = end > t0
        if airborne:
            busy = self.rx_busy_until[receivers] > t0
            # Receivers are distinct, so plain fancy indexing is a safe scatter.
            self.rx_busy_until[receivers] = np.maximum(self.rx_busy_until[receivers], end)
        # Each rule costs a few numpy calls per packet: skip those that
        # cannot fire under this configuration (the ideal channel pays none).
        flagged = (
            (p.half_duplex and self._any_airtime)
            or self._duty_cycled
            or self._lossy
            or self.blackout is not None
        )
        if self._sealed[kind] and not flagged:
            # Every reception succeeds and nothing later can change that:
            # settle at once those that will never be read (a beacon hearing
            # a beacon), buffer the others. μ is drawn for every reception,
            # read or not, so that the noise stream does not depend on which
            # path a packet takes.
            mu = self._mu(m)
            if self.log_links:
                read = self.wants[receivers] == kind
                self._may_switch(receivers, end, read)
                if not read.all():
                    self._settle(t0, sender, receivers[~read], None)
                picked = np.flatnonzero(read)
            else:
                # One compiled pass: who reads it, and the others settled.
                picked = sort_sealed(
                    receivers, kind, end, self.wants, self.next_cycle, self.keep_all, self._unread
                )
                self._delivered += m - picked.size
            if picked.size:
                buffers = self.buffers
                for j, mu_k, d_k in zip(
                    receivers[picked].tolist(),
                    mu[picked].tolist(),
                    dist[picked].tolist(),
                    strict=True,
                ):
                    buffers[j].append(Reception(packet, j, mu_k, d_k, 0))
            return packet

        flags = np.zeros(m, dtype=np.int64)
        if p.half_duplex and self._any_airtime:
            flags[self.tx_until[receivers] > t0] |= _HD
        if self._duty_cycled:
            # A receiver whose next cycle is due now has not opened its new
            # window yet when SimPy runs this sender first: judge the
            # reception against that window, so that the order of robots at
            # one instant does not matter.
            until = self.listen_until[receivers]
            due = self.next_cycle[receivers] <= t0 + _EPS
            if due.any():
                until = np.where(
                    due, self.next_cycle[receivers] + self.listen_len[receivers], until
                )
            flags[end > until] |= _NL
        if self._lossy:
            flags[self._loss(sender, receivers, dist)] |= _LOST
        if self.blackout is not None:
            flags[self.blackout(t0, sender, receivers)] |= _LOST
        mu = self._mu(m)
        if not airborne:
            busy = np.zeros(m, dtype=bool)

        if self._sealed[kind]:
            # Nothing that happens later can change these receptions (no
            # airtime, or neither collisions nor half-duplex): settle now
            # all but the successful ones the receiver will read.
            read = self.wants[receivers] == kind
            self._may_switch(receivers, end, read)
            read &= flags == 0
            settle = ~read
            if settle.any():
                self._settle(t0, sender, receivers[settle], _CAUSE_OF[flags[settle]])
            buffers = self.buffers
            for j, mu_k, d_k in zip(
                receivers[read].tolist(), mu[read].tolist(), dist[read].tolist(), strict=True
            ):
                buffers[j].append(Reception(packet, j, mu_k, d_k, 0))
            return packet

        collisions = p.collisions
        buffers, on_air = self.buffers, self.on_air
        for j, f, b, mu_k, d_k in zip(
            receivers.tolist(),
            flags.tolist(),
            busy.tolist(),
            mu.tolist(),
            dist.tolist(),
            strict=True,
        ):
            rec = Reception(packet, j, mu_k, d_k, f)
            buffers[j].append(rec)
            if not collisions:
                continue
            if b:
                # Every reception still on the air at j overlaps this one.
                live = [o for o in on_air[j] if o.packet.end > t0]
                for o in live:
                    self._collide(o, rec)
                live.append(rec)
                on_air[j] = live
            else:
                on_air[j] = [rec]
        return packet

    def _may_switch(self, receivers: NDArray[np.intp], end: float, read: NDArray[np.bool_]) -> None:
        """Mark in ``read`` the receivers that may change role before this reception is theirs to read.

        A robot whose role can change (``keep_all``) and whose next cycle
        comes before the reception ends may read it in its new role: in sync
        mode, a forager that becomes a beacon at the very instant a forager
        packet is sent reads it in its first window as a beacon, whichever of
        the two robots SimPy runs first.
        """
        due = self.next_cycle[receivers] <= end + _EPS
        if due.any():
            read |= due & self.keep_all[receivers]

    def _settle(
        self, t0: float, sender: int, receivers: NDArray[np.intp], causes: NDArray[np.intp] | None
    ) -> None:
        """Count receptions of one packet with their causes (None: all delivered), vectorised."""
        if causes is None:
            self._delivered += receivers.size
            self._unread_chunks.append(receivers)
            if len(self._unread_chunks) > 4096:
                self._fold_unread()
        else:
            self._counts += np.bincount(causes, minlength=len(CAUSES))
            self._heard_by[receivers, causes] += 1
        if self.log_links:
            if causes is None:
                causes = np.zeros(receivers.size, dtype=np.intp)
            self._link_chunks.append(
                np.column_stack(
                    (
                        np.full(receivers.size, t0),
                        np.full(receivers.size, sender),
                        receivers,
                        causes,
                    )
                )
            )

    def _collide(self, current: Reception, new: Reception) -> None:
        """Two receptions overlap at one receiver: decide who survives.

        Both are lost, unless one is stronger than the other by the capture
        margin; capture is judged pair by pair against every overlapping
        reception.
        """
        ratio = self._capture_ratio
        # Power ∝ d^−n: the nearer sender is the stronger one.
        if new.dist * ratio <= current.dist:
            current.flags |= _COLL
        elif current.dist * ratio <= new.dist:
            new.flags |= _COLL
        else:
            current.flags |= _COLL
            new.flags |= _COLL

    def drain(
        self, i: int, t: float, kind: int, max_signals: int = 0, policy: str = "random"
    ) -> list[Reception]:
        """Hand robot ``i`` the packets of ``kind`` it received in the window ending at ``t``.

        Every reception that ended before ``t`` is settled and counted:
        failures under their cause, successful ones of another kind (a beacon
        hearing a beacon) as delivered, and successful ones of ``kind`` as
        delivered up to ``max_signals`` (0 = no cap) and capped beyond. Of
        several packets from one sender only the latest is handed over (the
        others count as delivered); the cap then applies to senders. The cap
        keeps a uniform random subset when ``policy`` is ``"random"`` (as the
        authors' code did) and the earliest receptions when it is ``"first"``.
        Receptions still on the air stay in the buffer for the next window.
        """
        buf = self.buffers[i]
        if not buf:
            return []
        limit = t - _EPS
        wanted: list[Reception] = []
        keep: list[Reception] = []
        settled: list[Reception] = []
        for rec in buf:
            if rec.packet.end > limit:
                keep.append(rec)
            elif rec.flags == 0 and rec.packet.kind == kind:
                wanted.append(rec)
            else:
                settled.append(rec)
        self.buffers[i] = keep
        if len(wanted) > 1:
            # 𝓑_f(k) and 𝓕_b(k) are sets of robots: a robot heard twice in
            # one window (drifting clocks) counts once, with its latest values.
            latest = {rec.packet.sender: rec for rec in wanted}
            if len(latest) < len(wanted):
                self._delivered += len(wanted) - len(latest)
                self._delivered_by[i] += len(wanted) - len(latest)
                if self.log_links:
                    for rec in wanted:
                        if latest[rec.packet.sender] is not rec:
                            self.links.append((rec.packet.t0, rec.packet.sender, i, 0))
                wanted = [rec for rec in wanted if latest[rec.packet.sender] is rec]
        if 0 < max_signals < len(wanted):
            if policy == "random":
                # A partial Fisher–Yates shuffle on pre-drawn uniforms: a
                # uniform random subset, far cheaper than Generator.choice
                # for the handful of signals of one window.
                slots = list(range(len(wanted)))
                for k in range(max_signals):
                    r = k + int(self._cap_stream.uniform() * (len(slots) - k))
                    slots[k], slots[r] = slots[r], slots[k]
                pick = sorted(slots[:max_signals])
            else:
                pick = list(range(max_signals))
            chosen = set(pick)
            for k, rec in enumerate(wanted):
                if k not in chosen:
                    rec.flags = _CAP
                    settled.append(rec)
            wanted = [wanted[k] for k in pick]
        if settled:
            for rec in settled:
                self._count(rec, _FLAG_CAUSE[rec.flags])
        if wanted:
            self._delivered += len(wanted)
            self._delivered_by[i] += len(wanted)
            if self.log_links:
                for rec in wanted:
                    self.links.append((rec.packet.t0, rec.packet.sender, i, 0))
        return wanted

    def _count(self, rec: Reception, cause: int) -> None:
        if cause:
            self._counts[cause] += 1
            self._heard_by[rec.receiver, cause] += 1
        else:
            self._delivered += 1
            self._delivered_by[rec.receiver] += 1
        if self.log_links:
            self.links.append((rec.packet.t0, rec.packet.sender, rec.receiver, cause))

    def beacon_near_before(self, i: int, t: float) -> float:
        """Send time of the latest beacon packet before ``t`` that robot ``i`` was within range of (−inf: none)."""
        return _before(self._beacon_near[i], t)

    def beacon_sent_before(self, i: int, t: float) -> float:
        """Send time of the latest beacon packet robot ``i`` sent before ``t`` (−inf: none)."""
        return _before(self._beacon_sent[i], t)

    def set_listen_window(self, i: int, start: float, length: float) -> None:
        """Robot ``i`` listens from ``start`` for ``length`` seconds."""
        self.listen_until[i] = start + length
        self.listen_len[i] = length
        self._duty_cycled = True

    def retire(self, i: int) -> None:
        """Robot ``i`` leaves: what it was receiving is counted as not received."""
        for rec in self.buffers[i]:
            self._count(rec, _FLAG_CAUSE[rec.flags | _NL])
        self.buffers[i] = []
        self.on_air[i] = []

    def flush(self) -> None:
        """At the end of a run, count what is left in buffers by its state then."""
        for i in range(self.n):
            for rec in self.buffers[i]:
                self._count(rec, _FLAG_CAUSE[rec.flags])
            self.buffers[i] = []

    # -- results ------------------------------------------------------------------

    def _fold_unread(self) -> None:
        if self._unread_chunks:
            self._unread += np.bincount(np.concatenate(self._unread_chunks), minlength=self.n)
            self._unread_chunks = []

    @property
    def counts(self) -> NDArray[np.int64]:
        """Receptions settled so far by outcome, in CAUSES order."""
        out = self._counts.copy()
        out[0] += self._delivered
        return out

    @property
    def sent_by(self) -> NDArray[np.int64]:
        """Packets sent by each robot."""
        return np.asarray(self._sent_by, dtype=np.int64)

    @property
    def heard_by(self) -> NDArray[np.int64]:
        """Receptions at each robot by outcome, shape (n, len(CAUSES)), columns in CAUSES order."""
        self._fold_unread()
        out = self._heard_by.copy()
        out[:, 0] += self._unread + np.asarray(self._delivered_by, dtype=np.int64)
        return out

    def link_table(self) -> NDArray[np.float64]:
        """Every settled reception as rows (t0, sender, receiver, cause code), sorted."""
        rows = [np.asarray(self.links, dtype=float).reshape(-1, 4), *self._link_chunks]
        table = np.concatenate(rows)
        order = np.lexsort((table[:, 2], table[:, 1], table[:, 0]))
        return table[order]

    def counters(self) -> dict[str, int]:
        """Return the channel counters of ``metrics.json`` (``radio.*``)."""
        out = {"radio.sent": self.sent, "radio.in_range": self.in_range}
        for name, value in zip(CAUSES, self.counts.tolist(), strict=True):
            out[f"radio.{name}"] = int(value)
        out["radio.backoffs"] = self.backoffs
        out["radio.csma_dropped"] = self.csma_dropped
        return out


def _stamp(times: list[list[float]], robots: Iterable[int], t0: float) -> None:
    """Record ``t0`` as the latest time of ``robots``, keeping the previous distinct one."""
    for j in robots:
        pair = times[j]
        if pair[0] != t0:
            pair[1] = pair[0]
            pair[0] = t0


def _before(pair: list[float], t: float) -> float:
    # Packets sent at the instant t itself (in sync mode) belong to the next
    # window; the one before them is then the latest of this window.
    return pair[0] if pair[0] < t - _EPS else pair[1]
