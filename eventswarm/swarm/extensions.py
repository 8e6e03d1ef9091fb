"""The extensions of the paper's Section VI: beacons that retire and beacons that move.

Both act at a beacon's own cycle: :meth:`Extensions.beacon_cycle` tells the
environment that a beacon retires (the environment then records its change of
role), and a moving beacon sets its body's heading and speed and lets
:mod:`eventswarm.space.motion` move it, so walls, obstacles and the avoidance
of disc bodies apply to it unchanged.

Retirement (``extensions.retire_after``)
    A beacon whose weights received no update from any forager (no forager
    packet was handed to it at a cycle) for ``retire_after`` seconds, counted
    from its last update or from the time it became a beacon, turns back into
    a forager at its first cycle at or after that instant: state F₁, a heading
    drawn uniformly in (−π, π] from the ``extensions`` random stream, speed
    v₀. It forgets ω and u (a forager holds none), stays silent in that cycle
    and, like any forager, may become a beacon again by the rule of
    ``eq:statetrans``.
Moving beacons (``extensions.move_gain``)
    At each of its cycles a beacon sets its velocity to
    ``k (û^{F₁} + û^{F₂})`` (:func:`eventswarm.model.equations.beacon_velocity`),
    the bisector of its two normalised guide vectors, as the authors'
    prototype did, with its speed capped at ``extensions.move_speed_max``. It
    keeps broadcasting while it moves.
"""

from __future__ import annotations

import math

from eventswarm.config.params import ExtensionParams
from eventswarm.core.state import RunState
from eventswarm.core.streams import BufferedStream
from eventswarm.model import equations as alg
from eventswarm.space.motion import Motion
from eventswarm.swarm.recorder import Recorder
from eventswarm.swarm.robot import Robot

__all__ = ["Extensions"]

#: Slack on the retirement instant: clocks are sums of floats.
_EPS = 1e-9


class Extensions:
    """Retirement and motion of the beacons of one run.

    Parameters
    ----------
    params : ExtensionParams
        ``extensions.*`` of the scenario.
    v0 : float
        The foragers' speed v₀ [m/s] (a retired beacon moves at it).
    state : RunState
        The run's arrays.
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
        self.v0 = v0
        p = params
        self.retire_after = p.retire_after
        self.gain = p.move_gain
        self.speed_max = p.move_speed_max
        n = state.role.shape[0]
        #: Time of each beacon's last forager update, or of its becoming a beacon.
        self.since = [0.0] * n
        self._at: list[tuple[float, float] | None] = [None] * n
        self.retired = 0
        self.moved_distance = 0.0
        self._rng = rng

    @staticmethod
    def wanted(p: ExtensionParams) -> bool:
        """Whether any extension is switched on in ``p``."""
        return p.retire_after < math.inf or p.move_gain > 0.0

    def became_beacon(self, i: int, t: float) -> None:
        """Start the clocks of robot ``i``, a beacon from time ``t``."""
        self.since[i] = t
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
        self._record_move(i, t)
        if updated:
            self.since[i] = t
        elif t - self.since[i] >= self.retire_after - _EPS:
            self._retire(robot, t)
            return True
        if self.gain > 0.0:
            motion = self.motion
            vx, vy = alg.beacon_velocity(robot.u[0], robot.u[1], self.gain, self.speed_max)
            speed = math.hypot(vx, vy)
            motion.speed[i] = speed
            if speed > 0.0:
                motion.heading[i] = math.atan2(vy, vx)
        return False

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
        self._at[i] = None
        robot.w = [0.0, 0.0]
        robot.u = [(0.0, 0.0), (0.0, 0.0)]
        # Its first velocity signal as a forager covers its motion as one.
        robot.last_xy = (x, y)
        robot.last_t = motion.t_pos
        motion.heading[i] = math.pi - 2.0 * math.pi * self._rng.uniform()
        motion.speed[i] = self.v0
