"""A controller of the public API (:mod:`eventswarm.controllers`) run as a robot's cycle.

:class:`ControllerLaw` is the law the environment calls at each cycle of a
robot under a Python controller: it drains the robot's buffer of the kind of
packet its role reads, hands the controller the robot's :class:`Inputs`
(what it heard, its role and memory, its sensors, its draws from the run's
``policy`` pools), and applies the :class:`Action` it returns (heading,
speed, what the robot shows; the role and the packet go back to the
environment, which records the one and the clock sends the other).

:func:`make_controller` builds the controller a scenario names, and
:func:`packet_bits` the payload sizes the medium computes airtimes from.
"""

from __future__ import annotations

import math
from typing import Any

from eventswarm.config.params import Scenario
from eventswarm.config.policy import policy_values, resolve_policy
from eventswarm.controllers.api import (
    MAX_KINDS,
    ROLES,
    Action,
    Controller,
    ControllerError,
    Heard,
    Inputs,
)
from eventswarm.core import jit
from eventswarm.core.state import PF, QF, QI
from eventswarm.model import equations
from eventswarm.model.states import BEACON, F1, F2, INACTIVE
from eventswarm.radio import rules
from eventswarm.space.geometry import nearest_boundary
from eventswarm.swarm.cycle import count_spurious
from eventswarm.swarm.policies import Packet, PolicyContext
from eventswarm.swarm.robot import Robot

__all__ = [
    "ControllerLaw",
    "make_controller",
    "mutable_roles",
    "own_metrics",
    "own_series",
    "packet_bits",
    "reads_table",
]

_NONE = object()  # a robot whose memory is not made yet


#: The prefix of a controller's own keys in metrics.json and columns of the time series.
PREFIX = "policy."


def _own(values: Any, what: str, controller: Controller) -> dict[str, Any]:
    """Return a controller's own values keyed ``policy.<name>``; ControllerError for what cannot be stored."""
    out: dict[str, Any] = {}
    for name, value in dict(values).items():
        if not isinstance(name, str) or not name.replace(".", "_").isidentifier():
            raise ControllerError(
                f"{type(controller).__qualname__}.{what}: {name!r} is not a name (letters, "
                "digits, _ and .)"
            )
        if value is not None and not isinstance(value, bool | int | float):
            raise ControllerError(
                f"{type(controller).__qualname__}.{what}: {name} is a "
                f"{type(value).__name__}, not a number"
            )
        if isinstance(value, float) and not math.isfinite(value):
            value = None  # metrics.json holds null where a measure is undefined
        out[PREFIX + name] = value
    return out


def _call(controller: Controller, what: str, *args: Any, where: str = "") -> Any:
    """Call the controller's method ``what``; what it raises becomes one ControllerError line."""
    try:
        return getattr(controller, what)(*args)
    except ControllerError:
        raise
    except Exception as exc:  # the user's code: whatever it raises, said in one line
        raise ControllerError(
            f"{type(controller).__qualname__}.{what} raised {type(exc).__name__}: {exc}{where}"
        ) from exc


def own_metrics(controller: Controller) -> dict[str, Any]:
    """Return the controller's own measures at the end of a run, as ``policy.<name>`` keys."""
    values = _call(controller, "metrics")
    return _own(values, "metrics", controller) if values else {}


def own_series(controller: Controller) -> dict[str, float]:
    """Return the controller's own values at a sample time, as ``policy.<name>`` columns."""
    values = _call(controller, "series")
    if not values:
        return {}
    out = _own(values, "series", controller)
    return {k: math.nan if v is None else float(v) for k, v in out.items()}


def make_controller(scenario: Scenario) -> Controller:
    """Return the controller of ``scenario.policy``, made with its checked ``[policy_params]``."""
    cls = resolve_policy(scenario.policy)
    return cls(policy_values(scenario, cls), scenario)


def reads_table(controller: Controller) -> dict[int, int]:
    """Return the radio kind a robot reads in each state under ``controller`` (−1: none)."""
    index = {k.name: n for n, k in enumerate(controller.packets)}
    table = {INACTIVE: -1}
    for role in ROLES:
        name = controller.reads.get(role)
        table[role] = -1 if name is None else index[name]
    return table


def mutable_roles(controller: Controller) -> frozenset[int]:
    """States a robot may still leave for one that reads another kind (every role when undeclared)."""
    declared = controller.mutable
    return frozenset(ROLES) if declared is None else frozenset(declared)


def packet_bits(controller: Controller, scalar_bits: int) -> list[int | None]:
    """Payload bits of each radio kind the controller declares (None: a kind it does not use)."""
    bits: list[int | None] = [None] * MAX_KINDS
    for n, kind in enumerate(controller.packets):
        bits[n] = kind.payload_bits(scalar_bits)
    return bits


class ControllerLaw:
    """The law ``law(ctx, robot, t) -> (packet, new_state)`` of a robot run by ``controller``.

    Parameters
    ----------
    controller : Controller
        The run's controller.
    ctx : PolicyContext
        What the laws read and write (the state, the medium, the draws).
    """

    def __init__(self, controller: Controller, ctx: PolicyContext) -> None:
        self.controller = controller
        self._ctx = ctx
        self._reads = reads_table(controller)
        self._types = {k.type: n for n, k in enumerate(controller.packets)}
        self._kinds = [k.type for k in controller.packets]
        self._sizes = [len(k.fields) for k in controller.packets]
        # Called at every cycle: numba's entry points, without its dispatch (jit.direct).
        self._drain = jit.direct(rules.drain)
        self._release = jit.direct(rules.release)
        a = ctx.algorithm
        self._cap = {role: a.max_signals if role in controller.capped else 0 for role in ROLES}
        self._cap_first = a.cap_policy == "first"
        self._v0 = ctx.motion.params.v0
        self._memory: list[Any] = [_NONE] * ctx.state.role.shape[0]

    def _heard(self, i: int, t: float, role: int) -> tuple[Heard, ...]:
        """Drain robot ``i``'s buffer (every reception that ended is settled); return what it reads."""
        s = self._ctx.medium.view.ready()
        kind = self._reads[role]
        rows = self._drain(s, i, t, kind, self._cap[role], self._cap_first)
        if rows.size == 0:
            return ()
        state = self._ctx.state
        make = self._kinds[kind]._make
        # Read every row at once (a robot may hear dozens of packets a window), then give
        # the rows back.
        f = state.qf[rows]
        payloads = f[:, QF.PAYLOAD : QF.PAYLOAD + self._sizes[kind]].tolist()
        senders = state.qi[rows, QI.SENDER].tolist()
        out = tuple(
            map(Heard, map(make, payloads), senders, f[:, QF.T0].tolist(), f[:, QF.MU].tolist())
        )
        release = self._release
        for q in rows.tolist():
            release(s, q)
        return out

    def __call__(self, ctx: PolicyContext, robot: Robot, t: float) -> tuple[Packet, int]:
        """Run one cycle of ``robot`` at ``t``."""
        i = robot.i
        s = ctx.state
        role = int(s.role[i])
        heard = self._heard(i, t, role) if s.head[i] >= 0 else ()
        memory = self._memory[i]
        if memory is _NONE:
            memory = self._memory[i] = _call(self.controller, "memory", i)
        x, y = s.pos[i].tolist()
        pf = s.pf
        now = float(s.motion_time[0])
        elapsed = now - float(s.last_t[i])
        if elapsed > 0.0:
            lx, ly = s.last_xy[i].tolist()
            velocity = ((x - lx) / elapsed, (y - ly) / elapsed)
        else:
            velocity = (0.0, 0.0)
        s.last_xy[i] = (x, y)
        s.last_t[i] = now
        gap = nearest_boundary(x, y, pf[PF.WIDTH], pf[PF.HEIGHT], s.edges)[2] - pf[PF.BODY_RADIUS]
        heading = float(s.heading[i])
        inputs = Inputs(
            robot=i,
            t=t,
            role=role,
            heard=heard,
            in_nest=bool(equations.in_disc(x, y, pf[PF.NEST], pf[PF.NEST + 1], pf[PF.NEST + 2])),
            in_target=bool(
                equations.in_disc(x, y, pf[PF.TARGET], pf[PF.TARGET + 1], pf[PF.TARGET + 2])
            ),
            bumped=bool(gap < pf[PF.SENSE]),
            heading=heading,
            speed=float(s.speed[i]),
            velocity=velocity,
            memory=memory,
            draws=ctx.rng,
        )
        try:
            action = self.controller.cycle(inputs)
        except Exception as exc:  # the user's code: said in one line, the traceback chained
            raise ControllerError(
                f"{type(self.controller).__qualname__}.cycle raised {type(exc).__name__}: "
                f"{exc} (robot {i}, t = {t:g} s)"
            ) from exc
        return self._apply(action, i, t, role, heading)

    def _apply(
        self, action: Action, i: int, t: float, role: int, heading: float
    ) -> tuple[Packet, int]:
        """Do what the controller asked; return the packet to send and the robot's new role."""
        if not isinstance(action, Action):
            raise ControllerError(
                f"{type(self.controller).__qualname__}.cycle returned {type(action).__name__}, "
                "not an Action"
            )
        s = self._ctx.state
        new = role if action.role is None else action.role
        if new != role:
            if new not in (BEACON, F1, F2):
                raise ControllerError(f"role {new!r} is not BEACON, F1 or F2 (robot {i}, t = {t})")
            if new == BEACON:
                # Measured by the simulator, not known to the robot: was a beacon within δ?
                count_spurious(self._ctx.medium.view.ready(), i, t)
        if action.heading is not None:
            if action.turn is not None:
                raise ControllerError("an Action sets heading or turn, not both")
            s.heading[i] = action.heading
        elif action.turn is not None:
            s.heading[i] = equations.exploration_heading(heading, action.turn)
        if new == BEACON:
            s.speed[i] = 0.0
        elif action.speed is not None:
            if not 0.0 <= action.speed <= self._v0 or math.isnan(action.speed):
                raise ControllerError(f"speed {action.speed!r} is not in [0, motion.v0]")
            s.speed[i] = action.speed
        if action.weights is not None:
            s.w[i] = action.weights
        if action.guides is not None:
            s.u[i] = action.guides
        send = action.send
        if send is None:
            return None, new
        kind = self._types.get(type(send))
        if kind is None:
            raise ControllerError(
                f"{type(self.controller).__qualname__}: a packet to send must be made by one of "
                f"its PacketKind (packets), got {type(send).__name__}"
            )
        return (kind, tuple(send)), new
