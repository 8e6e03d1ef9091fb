"""The extensions of the paper's Section VI: beacons that retire and beacons that move.

Both act at a beacon's own cycle: :meth:`Extensions.beacon_cycle` tells the
environment that a beacon retires (the environment then records its change of
role), and a moving beacon sets its body's heading and speed and lets
:mod:`eventswarm.space.motion` move it, so walls, obstacles and the avoidance
of disc bodies apply to it unchanged.

Retirement (``extensions.retire_after``, ``extensions.retire_rule``)
    A beacon that has met the rule's condition for ``retire_after`` seconds
    turns back into a forager at its first cycle at or after that instant:
    state F₁, a heading drawn uniformly in (−π, π] from the ``extensions``
    random stream, speed v₀. Under ``"idle"`` the condition is that its
    weights received no update from any forager (no forager packet was
    handed to it at a cycle), counted from its last update or from the time
    it became a beacon; under ``"weight"`` (the prototype's wording: "weights
    lower than a specific threshold for too long") it is
    max(ω^{F₁}, ω^{F₂}) < ``retire_weight``, counted from the cycle at which
    that began (or from the time it became a beacon). It forgets ω and u (a
    forager holds none), stays silent in that cycle and, like any forager,
    may become a beacon again by the rule of ``eq:statetrans`` — but not
    before ``retire_hold`` seconds have passed
    (:func:`eventswarm.model.equations.may_become_beacon`).
Moving beacons (``extensions.move_gain``, ``extensions.move_rule``)
    At each of its cycles a beacon sets its velocity to
    ``k (û^{F₁} + û^{F₂})`` (``"bisector"``,
    :func:`eventswarm.model.equations.beacon_velocity`, as the authors'
    prototype did) or ``k (u^{F₁} + u^{F₂})`` (``"sum"``,
    :func:`~eventswarm.model.equations.beacon_velocity_sum`), with its speed
    capped at ``extensions.move_speed_max``. The gain k may decay with the
    beacon's age (``move_decay``, :func:`~eventswarm.model.equations.decayed_gain`);
    the beacon stands still while one of its guide vectors is zero
    (``move_both``), while it has had no forager update for ``move_stale``
    seconds, or while its velocity is below ``move_dead_band``
    (:func:`~eventswarm.model.equations.dead_band`). It keeps broadcasting
    while it moves.
"""

from __future__ import annotations

import math

from eventswarm.config.params import ExtensionParams
from eventswarm.core.numeric import SLACK
from eventswarm.core.state import RunState
from eventswarm.core.streams import BufferedStream
from eventswarm.model import equations
from eventswarm.space.motion import Motion
from eventswarm.swarm.recorder import Recorder
from eventswarm.swarm.robot import Robot

__all__ = ["Extensions"]


def retire_due(t: float, since: float, after: float) -> bool:
    """Whether a beacon whose retirement condition has held since ``since`` retires at ``t``.

    It retires once the condition has held for ``after`` seconds
    (``extensions.retire_after``); clocks are sums of floats, hence the slack.
    """
    return t - since >= after - SLACK


def weights_low(w1: float, w2: float, threshold: float) -> bool:
    """Whether the ``"weight"`` retirement condition holds: max(ω^{F₁}, ω^{F₂}) < ``threshold``."""
    return max(w1, w2) < threshold


class Extensions:
    """Retirement and motion of the beacons of one run.

    Parameters
    ----------
    params : ExtensionParams
        ``extensions.*`` of the scenario.
    v0 : float
        The foragers' speed v₀ [m/s] (a retired beacon moves at it).
    state : RunState
        The run's arrays (a retired beacon's hold is written into them).
    motion : Motion
        The bodies (a moving beacon sets its heading and speed).
    recorder : Recorder
        Where moves and retirements are logged.
    rng : BufferedStream
        The ``extensions`` stream (a retired beacon's new heading).

    Attributes
    ----------
    retired : int
        Beacons that turned back into foragers (``beacons.retired``).
    rebeaconed : int
        Retirements after which the same robot became a beacon again
        (``beacons.rebeaconed``).
    moved_distance : float
        Total length [m] of the polylines through the positions of every
        moving beacon at its cycles (``beacons.moved_distance``).
    """

    def __init__(
        self,
        params: ExtensionParams,
        v0: float,
        state: RunState,
        motion: Motion,
        recorder: Recorder,
        rng: BufferedStream,
    ) -> None:
        self.motion = motion
        self.recorder = recorder
        self.state = state
        self.v0 = v0
        self.params = params
        self.velocity_rule = (
            equations.beacon_velocity_sum
            if params.move_rule == "sum"
            else equations.beacon_velocity
        )
        n = state.role.shape[0]
        #: Time of each beacon's last forager update, or of its becoming a beacon.
        self.since = [0.0] * n
        #: Time each beacon became one (the age of ``move_decay``).
        self.born = [0.0] * n
        #: Since when each beacon's weights have been below ``retire_weight`` (None: they are not).
        self.low_since: list[float | None] = [None] * n
        self._at: list[tuple[float, float] | None] = [None] * n
        self._was_retired = [False] * n
        self.retired = 0
        self.rebeaconed = 0
        self.moved_distance = 0.0
        self._rng = rng

    @staticmethod
    def wanted(p: ExtensionParams) -> bool:
        """Whether any extension is switched on in ``p``."""
        return p.retire_after < math.inf or p.move_gain > 0.0

    def became_beacon(self, i: int, t: float) -> None:
        """Start the clocks of robot ``i``, a beacon from time ``t``."""
        self.since[i] = self.born[i] = t
        # A new beacon holds ω = 0: below any threshold from the start.
        self.low_since[i] = t
        if self._was_retired[i]:
            self._was_retired[i] = False
            self.rebeaconed += 1
        x, y = self.motion.pos[i].tolist()
        self._at[i] = (x, y)

    def beacon_cycle(self, robot: Robot, t: float, updated: bool) -> bool:
        """Apply the extensions at a cycle of a beacon; return whether it retires.

        A beacon that retires has forgotten ω and u and has the heading and
        speed of a forager; the caller changes its role to F₁.

        Parameters
        ----------
        robot : Robot
            A beacon, at its cycle.
        t : float
            The time of the cycle [s].
        updated : bool
            Whether a forager's packet updated its weights at this cycle.
        """
        i = robot.i
        p = self.params
        self._record_move(i, t)
        if updated:
            self.since[i] = t
        if p.retire_rule == "weight":
            w1, w2 = robot.w
            if not weights_low(w1, w2, p.retire_weight):
                self.low_since[i] = None
            elif self.low_since[i] is None:
                self.low_since[i] = t
            low = self.low_since[i]
            due = low is not None and retire_due(t, low, p.retire_after)
        else:
            due = not updated and retire_due(t, self.since[i], p.retire_after)
        if due:
            self._retire(robot, t)
            return True
        if p.move_gain > 0.0:
            motion = self.motion
            vx, vy = self.velocity(robot, t)
            speed = math.hypot(vx, vy)
            motion.speed[i] = speed
            if speed > 0.0:
                motion.heading[i] = math.atan2(vy, vx)
        return False

    def velocity(self, robot: Robot, t: float) -> tuple[float, float]:
        """Return the velocity v_b [m/s] beacon ``robot`` takes at its cycle at ``t``."""
        i = robot.i
        p = self.params
        u1, u2 = robot.u
        if p.move_both and (u1 == (0.0, 0.0) or u2 == (0.0, 0.0)):
            return 0.0, 0.0
        if t - self.since[i] >= p.move_stale - SLACK:
            return 0.0, 0.0
        k = equations.decayed_gain(p.move_gain, t - self.born[i], p.move_decay)
        v = self.velocity_rule(u1, u2, k, p.move_speed_max)
        return equations.dead_band(v, p.move_dead_band)

    def finish(self, t: float, beacons: list[int]) -> None:
        """Log, at the end of the run, the last moves of the working ``beacons``."""
        for i in beacons:
            self._record_move(i, t)

    def _record_move(self, i: int, t: float) -> None:
        x, y = self.motion.pos[i].tolist()
        last = self._at[i]
        if last is not None and (x, y) != last:
            self.moved_distance += math.hypot(x - last[0], y - last[1])
            self.recorder.beacon_event(t, i, "moved", x, y)
        self._at[i] = (x, y)

    def _retire(self, robot: Robot, t: float) -> None:
        i = robot.i
        motion = self.motion
        x, y = motion.pos[i].tolist()
        self.recorder.beacon_event(t, i, "retired", x, y)
        self.retired += 1
        self._was_retired[i] = True
        self._at[i] = None
        self.low_since[i] = None
        if self.params.retire_hold > 0.0:
            # The cycle at t + hold, a sum of floats, must count as the end of the hold.
            self.state.hold_until[i] = t + self.params.retire_hold - SLACK
        robot.w = [0.0, 0.0]
        robot.u = [(0.0, 0.0), (0.0, 0.0)]
        # Its first velocity signal as a forager covers its motion as one.
        robot.last_xy = (x, y)
        robot.last_t = motion.t_pos
        motion.heading[i] = math.pi - 2.0 * math.pi * self._rng.uniform()
        motion.speed[i] = self.v0
