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

The rules are compiled kernels (:mod:`eventswarm.radio.rules`) over the run's
arrays (:mod:`eventswarm.core.state`); :class:`Medium` is their Python face.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass

import numpy as np
import simpy
from numpy.typing import NDArray

from eventswarm.config.params import RadioParams
from eventswarm.core.state import (
    PF,
    PI,
    POOL,
    QF,
    QI,
    LossModel,
)
from eventswarm.core.streams import BufferedStream
from eventswarm.core.view import StateView
from eventswarm.radio import rules
from eventswarm.radio.packets import KIND_BEACON, KIND_FORAGER, SCALARS

__all__ = ["CAUSES", "Medium", "Packet", "Reception"]

#: Outcomes of a reception, in the order used to pick one cause.
CAUSES = ("delivered", "half_duplex", "not_listening", "collided", "lost", "capped")

_NO_LOSS = np.zeros(0, dtype=np.bool_)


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
    """One packet at one receiver, as read from the medium; ``flags`` collect what went wrong."""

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
    view : StateView
        The run's state, kept ready for the kernels (created by the
        environment of the run, shared with the motion and the robots'
        compiled cycle); the medium writes its parameters into the state and
        attaches its random pools.
    rng : numpy.random.Generator
        The ``radio`` stream (loss draws, cap subsets).
    noise_rng : numpy.random.Generator
        The ``noise`` stream (μ per reception).
    sigma2 : float
        σ², the variance of μ.
    log_links : bool
        Keep one row per settled reception (:meth:`link_table`).
    """

    def __init__(
        self,
        params: RadioParams,
        view: StateView,
        rng: np.random.Generator,
        noise_rng: np.random.Generator,
        sigma2: float,
        log_links: bool = False,
    ) -> None:
        self.params = params
        self.view = view
        arrays = self.state = view.state
        self.n = arrays.role.shape[0]
        self.rng = rng
        self.sigma = math.sqrt(sigma2)
        self.backoffs = 0
        self.csma_dropped = 0
        self._airtime = {kind: self.airtime(kind) for kind in (KIND_BEACON, KIND_FORAGER)}
        pf, pi = arrays.pf, arrays.pi
        pf[PF.RANGE] = params.range
        pf[PF.AIRTIME + KIND_BEACON] = self._airtime[KIND_BEACON]
        pf[PF.AIRTIME + KIND_FORAGER] = self._airtime[KIND_FORAGER]
        # Capture needs d_far / d_near ≥ 10^(margin / (10 n)); a ratio beyond
        # any float is no capture at all (inf never satisfies the test).
        exponent = params.capture / (10.0 * params.path_loss_exponent)
        pf[PF.CAPTURE_RATIO] = 10.0**exponent if exponent < 300.0 else math.inf
        pf[PF.LOSS] = params.loss
        onset = params.distance_loss_onset * params.range
        pf[PF.LOSS_ONSET] = onset
        pf[PF.LOSS_SPAN] = max(params.range - onset, 1e-12)
        pf[PF.SIGMA] = self.sigma
        pi[PI.HALF_DUPLEX] = params.half_duplex
        pi[PI.COLLISIONS] = params.collisions
        if params.loss_model == "bernoulli":
            pi[PI.LOSS_MODEL] = LossModel.BERNOULLI if params.loss > 0.0 else LossModel.NONE
        elif params.loss_model == "distance":
            pi[PI.LOSS_MODEL] = LossModel.DISTANCE
        else:
            pi[PI.LOSS_MODEL] = LossModel.EXTERNAL
        pi[PI.LOG_LINKS] = log_links
        #: Faults that stop deliveries: called with (t0, sender, receivers),
        #: returns which receptions are lost (see :mod:`eventswarm.swarm.faults`).
        self._blackout: Callable[[float, int, NDArray[np.intp]], NDArray[np.bool_]] | None = None
        self._ge_bad: dict[tuple[int, int], bool] = {}
        pools = view.pools
        # Each pool its own generator: how much one pool draws never shifts another.
        cap_rng = np.random.default_rng(rng.integers(2**63))
        loss_rng = np.random.default_rng(rng.integers(2**63))
        if self.sigma > 0.0:
            sigma = self.sigma
            pools.attach(POOL.MU, lambda m: 1.0 + sigma * noise_rng.standard_normal(m))
        else:
            arrays.rand[POOL.MU] = 1.0
            pools.attach(POOL.MU, np.ones)
        pools.attach(POOL.CAP, cap_rng.random)
        if pi[PI.LOSS_MODEL] in (LossModel.BERNOULLI, LossModel.DISTANCE):
            pools.attach(POOL.LOSS, loss_rng.random)
        view.ready()

    # -- the channel's parameters -------------------------------------------------

    @property
    def blackout(self) -> Callable[[float, int, NDArray[np.intp]], NDArray[np.bool_]] | None:
        """Faults that stop deliveries (see :mod:`eventswarm.swarm.faults`), or None."""
        return self._blackout

    @blackout.setter
    def blackout(
        self, fn: Callable[[float, int, NDArray[np.intp]], NDArray[np.bool_]] | None
    ) -> None:
        self._blackout = fn
        if self.sends_in_python():
            self.state.pi[PI.SEND_IN_PYTHON] = 1

    def sends_in_python(self) -> bool:
        """Whether packets must go through :meth:`broadcast`: a loss model or fault decided in Python."""
        return self._blackout is not None or self.state.pi[PI.LOSS_MODEL] == LossModel.EXTERNAL

    # -- physics ------------------------------------------------------------------

    def airtime(self, kind: int, payload_bits: int | None = None) -> float:
        """Time a packet of ``kind`` occupies the air [s].

        ``radio.preamble + bits / radio.bitrate`` when a bitrate is given, with
        ``bits = radio.header_bits + payload_bits``; otherwise ``radio.airtime``.
        Without ``payload_bits``, the payload of the paper's kind:
        ``scalars · radio.scalar_bits``.
        """
        p = self.params
        if p.bitrate > 0.0:
            if payload_bits is None:
                payload_bits = SCALARS[kind] * p.scalar_bits
            return p.preamble + (p.header_bits + payload_bits) / p.bitrate
        return p.airtime

    def declare_payloads(self, bits: Sequence[int | None]) -> None:
        """Give each packet kind the payload size of a controller's packets [bits] (None: keep it).

        The airtime of kind k is then :meth:`airtime` of ``bits[k]``, for every
        packet sent from now on.
        """
        for kind, payload in enumerate(bits):
            if payload is not None:
                self._airtime[kind] = air = self.airtime(kind, payload)
                self.state.pf[PF.AIRTIME + kind] = air

    def channel_busy(self, i: int, t: float) -> bool:
        """Carrier sense: whether robot ``i`` hears a transmission on the air at ``t``."""
        return bool(self.state.rx_busy[i] > t)

    def _external_loss(
        self, t0: float, sender: int, receivers: NDArray[np.intp]
    ) -> NDArray[np.bool_]:
        """Receptions lost to what is decided in Python: Gilbert–Elliott links and blackouts."""
        p = self.params
        m = receivers.size
        lost = np.zeros(m, dtype=bool)
        if p.loss_model == "gilbert-elliott" and m:
            # Each directed link steps its two-state chain once per packet on
            # it, then loses the packet with its state's probability.
            u = self.rng.random((m, 2))
            for k, j in enumerate(receivers.tolist()):
                key = (sender, j)
                bad = self._ge_bad.get(key, False)
                bad = (u[k, 0] >= p.ge_p_bad_good) if bad else (u[k, 0] < p.ge_p_good_bad)
                self._ge_bad[key] = bool(bad)
                lost[k] = u[k, 1] < (p.ge_loss_bad if bad else p.ge_loss_good)
        if self._blackout is not None and m:
            lost |= self._blackout(t0, sender, receivers)
        return lost

    # -- sending ------------------------------------------------------------------

    def broadcast(self, sender: int, t0: float, kind: int, payload: tuple[float, ...]) -> Packet:
        """Put a packet of ``sender`` on the air at ``t0`` (see :func:`eventswarm.radio.rules.send`)."""
        s = self.view.ready()
        m = rules.neighbours(s, sender)
        lost = _NO_LOSS
        if self.sends_in_python():
            lost = self._external_loss(t0, sender, self.state.found[:m].copy())
        values = np.asarray(payload, dtype=float)
        rules.send(s, sender, t0, kind, values, m, lost)
        return Packet(sender, t0, t0 + self._airtime[kind], kind, tuple(values.tolist()))

    def send_csma(
        self,
        env: simpy.Environment,
        sender: int,
        packet: tuple[int, tuple[float, ...]],
        rng: BufferedStream,
        params: RadioParams,
        alive: Callable[[], bool],
    ) -> Generator[simpy.Event, None, None]:
        """Listen before talk: back off while the channel is busy, then send or drop.

        Up to ``radio.max_retries`` backoffs of U(0, ``radio.backoff``) seconds
        each; if the channel is still busy, ``radio.csma_fallback`` decides
        between sending anyway and dropping the packet (counted in
        ``radio.csma_dropped``). A sender that stopped meanwhile
        (``alive()`` false) sends nothing.
        """
        for _ in range(params.max_retries):
            if not self.channel_busy(sender, env.now):
                break
            self.backoffs += 1
            yield env.timeout(params.backoff * rng.uniform())
        else:
            if self.channel_busy(sender, env.now) and params.csma_fallback == "drop":
                self.csma_dropped += 1
                return
        if alive():
            self.broadcast(sender, env.now, packet[0], packet[1])

    # -- receiving ----------------------------------------------------------------

    def drain(
        self, i: int, t: float, kind: int, max_signals: int = 0, policy: str = "random"
    ) -> list[Reception]:
        """Hand robot ``i`` the packets of ``kind`` it received in the window ending at ``t``.

        See :func:`eventswarm.radio.rules.drain`: the cap keeps a uniform random
        subset when ``policy`` is ``"random"`` (as the authors' code did) and
        the earliest receptions when it is ``"first"``.
        """
        s = self.view.ready()
        rows = rules.drain(s, i, t, kind, max_signals, policy == "first")
        out = [self._reception(int(q)) for q in rows]
        for q in rows:
            rules.release(s, int(q))
        return out

    def _reception(self, q: int) -> Reception:
        s = self.state
        f, k = s.qf[q], s.qi[q]
        payload = tuple(f[QF.PAYLOAD : QF.PAYLOAD + k[QI.LEN]].tolist())
        packet = Packet(
            int(k[QI.SENDER]),
            float(f[QF.T0]),
            float(f[QF.END]),
            int(k[QI.KIND]),
            payload,
        )
        return Reception(
            packet,
            int(k[QI.RECEIVER]),
            float(f[QF.MU]),
            float(f[QF.DIST]),
            int(k[QI.FLAGS]),
        )

    @property
    def buffers(self) -> list[list[Reception]]:
        """What each robot holds, in the order it arrived (a copy)."""
        s = self.state
        out: list[list[Reception]] = []
        for i in range(self.n):
            recs = []
            q = int(s.head[i])
            while q >= 0:
                recs.append(self._reception(q))
                q = int(s.qi[q, QI.NEXT])
            out.append(recs)
        return out

    def retire(self, i: int) -> None:
        """Robot ``i`` leaves: what it was receiving is counted as not received."""
        rules.retire(self.view.ready(), i)

    def flush(self) -> None:
        """At the end of a run, count what is left in buffers by its state then."""
        rules.flush(self.view.ready())

    # -- results ------------------------------------------------------------------

    @property
    def sent(self) -> int:
        """Packets sent."""
        return int(self.state.pi[PI.SENT])

    @property
    def in_range(self) -> int:
        """Receptions: (packet, receiver in range) pairs."""
        return int(self.state.pi[PI.IN_RANGE])

    @property
    def counts(self) -> NDArray[np.int64]:
        """Receptions settled so far by outcome, in CAUSES order."""
        return self.state.pi[PI.COUNTS : PI.COUNTS + len(CAUSES)].copy()

    @property
    def sent_by(self) -> NDArray[np.int64]:
        """Packets sent by each robot."""
        return self.state.sent_by.copy()

    @property
    def heard_by(self) -> NDArray[np.int64]:
        """Receptions at each robot by outcome, shape (n, len(CAUSES)), columns in CAUSES order."""
        return self.state.heard.copy()

    def link_table(self) -> NDArray[np.float64]:
        """Every settled reception as rows (t0, sender, receiver, cause code), sorted."""
        s = self.state
        table = s.links[: s.pi[PI.LINKS_USED]].copy()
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
