"""The controller API: what a robot's behaviour is given in one cycle, and what it may set.

A controller is a subclass of :class:`Controller` with one method,
:meth:`Controller.cycle`: it takes the robot's :class:`Inputs` of one cycle
(the packets it heard, its role and memory, its position-free sensors, its
random draws) and returns an :class:`Action` (heading or turn, speed, role,
the packet to broadcast). The simulator runs it at every cycle of every robot,
each a SimPy process with its own clock; the radio, the motion and the
recording are the simulator's.

Packets are declared by the controller as :class:`PacketKind` rows: named
float fields and a size in bytes, from which the radio computes the airtime of
each packet as it does for the paper's. Parameters are declared as
:class:`~eventswarm.config.policy.Param` rows and given in the scenario's
``[policy_params]`` table.

See ``docs/controllers.md``.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping
from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np

from eventswarm.config.params import Scenario
from eventswarm.config.policy import Param
from eventswarm.model.states import BEACON, F1, F2

__all__ = [
    "COMPILED",
    "MAX_FIELDS",
    "MAX_KINDS",
    "PLACEMENTS",
    "ROLES",
    "Action",
    "Controller",
    "ControllerError",
    "Draws",
    "Heard",
    "Inputs",
    "PacketKind",
    "Param",
    "one_cycle",
]

#: The roles a controller may give a robot: a beacon (it stays where it is) and the two
#: foraging states (outbound F₁, inbound F₂), which the trip metrics count.
ROLES = (BEACON, F1, F2)
#: Packet kinds a controller may declare (the radio keeps an airtime per kind, two of them).
MAX_KINDS = 2
#: Fields a packet may carry (the width of a reception's payload in the run's state).
MAX_FIELDS = 6
#: Where robots start: released from the nest in batches, or scattered over the free space.
PLACEMENTS = ("nest", "scattered")
#: The compiled kernels a controller may name (``Controller.compiled``): the one fast path.
COMPILED = (None, "self-guided")


class ControllerError(RuntimeError):
    """A controller failed in a run: it raised, or returned what a robot cannot do (one line)."""


class Draws(Protocol):
    """A robot's random draws: from the run's streams, so that a seed gives one run."""

    def uniform(self) -> float:
        """Return a draw from U[0, 1)."""
        ...

    def normal(self) -> float:
        """Return a draw from N(0, 1)."""
        ...


class PacketKind:
    """One kind of packet a controller broadcasts: named float fields and a size on the air.

    Calling it makes a packet: ``Hop = PacketKind("hop", ("nest", "target"), size_bytes=4)``,
    then ``Hop(nest=2, target=5)`` (or ``Hop(2, 5)``) is a packet to put in
    :attr:`Action.send`; a received one is read by name, ``heard.payload.nest``.

    Parameters
    ----------
    name : str
        The kind's name (an identifier), unique among the controller's kinds.
    fields : tuple of str
        The payload's field names, at most :data:`MAX_FIELDS`; every value is
        a float on the air.
    size_bytes : int, optional
        The payload's size [bytes]. With ``radio.bitrate`` > 0 a packet lasts
        ``radio.preamble + (radio.header_bits + 8 · size_bytes) / radio.bitrate``;
        without a size, each field counts ``radio.scalar_bits``, as the
        paper's packets do. With ``radio.bitrate = 0`` every packet lasts
        ``radio.airtime``.
    """

    __slots__ = ("fields", "name", "size_bytes", "type")

    def __init__(self, name: str, fields: tuple[str, ...], size_bytes: int | None = None) -> None:
        fields = tuple(fields)
        if not name.isidentifier():
            raise ValueError(f"PacketKind {name!r}: the name must be a Python identifier")
        if not 1 <= len(fields) <= MAX_FIELDS:
            raise ValueError(
                f"PacketKind {name!r}: from 1 to {MAX_FIELDS} fields, got {len(fields)}"
            )
        if size_bytes is not None and (isinstance(size_bytes, bool) or size_bytes < 1):
            raise ValueError(f"PacketKind {name!r}: size_bytes must be an integer >= 1")
        self.name = name
        self.fields = fields
        self.size_bytes = size_bytes
        #: The payload's type: a named tuple of the fields (raises ValueError on bad names).
        self.type: Any = collections.namedtuple(name, fields)  # type: ignore[misc]
        # Field names cannot start with "_": this one never clashes with a field.
        self.type._packet_kind = self  # type: ignore[attr-defined]

    def __call__(self, *values: float, **named: float) -> Any:
        """Return a packet of this kind (a named tuple of its fields)."""
        return self.type(*values, **named)

    def payload_bits(self, scalar_bits: int) -> int:
        """Bits of the payload on the air: 8 · ``size_bytes``, or ``scalar_bits`` per field."""
        if self.size_bytes is not None:
            return 8 * self.size_bytes
        return scalar_bits * len(self.fields)

    def __repr__(self) -> str:
        return f"PacketKind({self.name!r}, {self.fields!r}, size_bytes={self.size_bytes!r})"


class Heard(NamedTuple):
    """One packet a robot received in its last window, and what the radio attaches to it.

    A named tuple (made once per packet heard: it must be cheap).

    Attributes
    ----------
    payload
        The packet (a named tuple of its kind's fields, as sent).
    sender : int
        The id of the robot that sent it.
    sent_at : float
        When it left the sender [s].
    noise : float
        μ, the multiplicative noise of this reception, μ ~ N(1, ``algorithm.sigma2``):
        the paper's receivers scale what they read by it; a controller
        applies it to the fields it chooses (1.0 when σ² = 0).
    """

    payload: Any
    sender: int = 0
    sent_at: float = 0.0
    noise: float = 1.0

    @property
    def kind(self) -> str:
        """The name of the packet's kind."""
        return str(self.payload._packet_kind.name)


class Inputs(NamedTuple):
    """What a robot knows at one cycle: what it heard, its own state, its sensors, its draws.

    A named tuple, made once per cycle. No position: a robot knows whether it is in 𝒮 or 𝒯,
    whether it touches a
    wall or an obstacle, its heading and speed, and its average velocity since
    its previous cycle (odometry), as the paper's robots do.

    Attributes
    ----------
    robot : int
        The robot's id.
    t : float
        The time of the cycle [s].
    role : int
        Its role: ``BEACON``, ``F1`` or ``F2``.
    heard : tuple of Heard
        The packets of the kind it reads in its role (:attr:`Controller.reads`)
        received in the window that just ended, one per sender (the latest),
        at most ``algorithm.max_signals`` in the roles of :attr:`Controller.capped`.
    in_nest, in_target : bool
        Whether it is in the nest 𝒮 / the target 𝒯 (where 𝒯 is now).
    bumped : bool
        Whether it is within ``motion.sense`` of a wall or an obstacle.
    heading : float
        Its heading α [rad].
    speed : float
        Its speed [m/s].
    velocity : (float, float)
        Its average velocity since its previous cycle (or its release) [m/s].
    memory
        Its own memory (:meth:`Controller.memory`), kept from cycle to cycle.
    draws : Draws
        Its random draws (``uniform()``, ``normal()``), from the run's streams.
    """

    robot: int
    t: float
    role: int
    heard: tuple[Heard, ...]
    in_nest: bool
    in_target: bool
    bumped: bool
    heading: float
    speed: float
    velocity: tuple[float, float]
    memory: Any
    draws: Draws


class Action(NamedTuple):
    """What a robot does after a cycle; every field left None keeps what it was.

    A named tuple, made once per cycle (``Action(turn=0.1, send=packet)``).

    Attributes
    ----------
    heading : float, optional
        Its new heading [rad].
    turn : float, optional
        A turn added to its heading [rad] (the result wrapped to [−π, π));
        not together with ``heading``.
    speed : float, optional
        Its new speed [m/s], from 0 to ``motion.v0`` (a beacon does not move,
        whatever its speed).
    role : int, optional
        Its new role: ``BEACON``, ``F1`` or ``F2``. A change is recorded in the
        trip log (``F1`` → ``F2`` in 𝒯 and ``F2`` → ``F1`` in 𝒮 are the
        arrivals that t_conv, round trips and the delays count).
    send : packet, optional
        The packet to broadcast now (made by one of the controller's
        :class:`PacketKind`), or None to stay silent.
    weights : (float, float), optional
        (ω^{F₁}, ω^{F₂}) the robot shows as a beacon: what the ``weights.*``
        metrics, the snapshots and the view read (for a controller with
        :attr:`Controller.shows_weights`).
    guides : ((float, float), (float, float)), optional
        (u^{F₁}, u^{F₂}) it shows as a beacon, likewise.
    """

    heading: float | None = None
    turn: float | None = None
    speed: float | None = None
    role: int | None = None
    send: Any = None
    weights: tuple[float, float] | None = None
    guides: tuple[tuple[float, float], tuple[float, float]] | None = None


def _declaration_problem(cls: type) -> str | None:
    """Return what is wrong with a controller class's declarations, or None."""
    kinds = cls.packets  # type: ignore[attr-defined]
    if len(kinds) > MAX_KINDS or not all(isinstance(k, PacketKind) for k in kinds):
        return f"packets: at most {MAX_KINDS} PacketKind, got {kinds!r}"
    names = [k.name for k in kinds]
    if len(set(names)) != len(names):
        return f"packets: two kinds of one name in {names}"
    for role, kind in cls.reads.items():  # type: ignore[attr-defined]
        if role not in ROLES:
            return f"reads: {role!r} is not a role (BEACON, F1, F2)"
        if kind is not None and kind not in names:
            return f"reads: {kind!r} is not one of its packet kinds {names}"
    for what in ("capped", "mutable"):
        roles = getattr(cls, what)
        if roles is not None and not set(roles) <= set(ROLES):
            return f"{what}: roles must be among BEACON, F1, F2, got {sorted(roles)}"
    if cls.placement not in PLACEMENTS:  # type: ignore[attr-defined]
        return f"placement: must be one of {PLACEMENTS}, got {cls.placement!r}"  # type: ignore[attr-defined]
    if cls.initial_role not in ROLES:  # type: ignore[attr-defined]
        return f"initial_role: must be BEACON, F1 or F2, got {cls.initial_role!r}"  # type: ignore[attr-defined]
    if cls.compiled not in COMPILED:  # type: ignore[attr-defined]
        return f"compiled: must be one of {COMPILED}, got {cls.compiled!r}"  # type: ignore[attr-defined]
    params = cls.params  # type: ignore[attr-defined]
    if not all(isinstance(p, Param) for p in params):
        return "params: every one must be a Param"
    if len({p.name for p in params}) != len(params):
        return "params: two parameters of one name"
    return None


class Controller:
    """A robot controller: subclass it, declare what it uses, write :meth:`cycle`.

    One instance runs every robot of a run (per-robot values belong in the
    robot's memory). The class attributes are its declarations; they are
    checked when the class is defined.

    Parameters
    ----------
    policy_params : mapping
        Its parameters, checked against :attr:`params` (defaults filled in).
    scenario : Scenario
        The scenario it runs in (its other keys, e.g. ``motion.v0``,
        ``algorithm.*``).

    Attributes
    ----------
    packets : tuple of PacketKind
        The kinds of packet it sends, at most two. The first is the radio's
        kind 0: the one whose senders count as beacons in the
        ``beacons.spurious*`` metrics.
    params : tuple of Param
        Its parameters (``[policy_params]`` keys).
    reads : mapping of role to str
        The kind of packet a robot reads in each role (a role not listed reads
        nothing; what it receives is still counted by the radio).
    capped : frozenset of int
        Roles in which a robot reads at most ``algorithm.max_signals`` packets
        per window (chosen by ``algorithm.cap_policy``; the rest are counted
        as ``capped``).
    mutable : frozenset of int or None
        Roles a robot may leave for one that reads another kind (None: every
        role); a reception that ends after its next cycle starts is then kept
        for the role it has then.
    placement : str
        ``"nest"`` (released from the nest by ``swarm.release_batch``) or
        ``"scattered"`` (placed at random over the free space at t = 0).
    initial_role : int
        The role robots start in (a beacon starts still).
    initial_beacon : bool
        With ``"nest"``: robot 0 starts as a beacon at the centre of the nest.
    shows_weights : bool
        Its beacons show ω and u (:attr:`Action.weights`): the ``weights.*``
        metrics are measured (null otherwise).
    compiled : str or None
        The name of a compiled kernel that runs this controller instead of
        :meth:`cycle` (the built-in ``self-guided`` only: the one fast path,
        tested to give the same results as its Python :meth:`cycle`).
    """

    __eventswarm_controller__: ClassVar[bool] = True
    packets: ClassVar[tuple[PacketKind, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    reads: ClassVar[Mapping[int, str | None]] = {}
    capped: ClassVar[frozenset[int]] = frozenset()
    mutable: ClassVar[frozenset[int] | None] = None
    placement: ClassVar[str] = "nest"
    initial_role: ClassVar[int] = F1
    initial_beacon: ClassVar[bool] = False
    shows_weights: ClassVar[bool] = False
    compiled: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        problem = _declaration_problem(cls)
        if problem is not None:
            raise TypeError(f"controller {cls.__qualname__}: {problem}")

    def __init__(self, policy_params: Mapping[str, Any], scenario: Scenario) -> None:
        self.policy_params = dict(policy_params)
        self.scenario = scenario

    def memory(self, robot: int) -> Any:
        """Return the memory of robot ``robot`` at its release (default: an empty dict)."""
        return {}

    def cycle(self, inputs: Inputs) -> Action:
        """Return what the robot does after this cycle, from what it knows now."""
        raise NotImplementedError(f"{type(self).__qualname__}.cycle")

    def metrics(self) -> Mapping[str, float | int | None]:
        """Return the controller's own measures at the end of a run: ``policy.<name>`` keys of ``metrics.json``."""
        return {}

    def series(self) -> Mapping[str, float]:
        """Return the controller's own values at a sample time: ``policy.<name>`` columns of the time series."""
        return {}


class _SeededDraws:
    """Draws from a numpy generator (for :func:`one_cycle`)."""

    def __init__(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)

    def uniform(self) -> float:
        return float(self._rng.random())

    def normal(self) -> float:
        return float(self._rng.standard_normal())


def one_cycle(
    controller: Controller | type[Controller],
    *,
    role: int = F1,
    heard: tuple[Heard, ...] | list[Heard] = (),
    in_nest: bool = False,
    in_target: bool = False,
    bumped: bool = False,
    heading: float = 0.0,
    speed: float = 0.0,
    velocity: tuple[float, float] = (0.0, 0.0),
    memory: Any = None,
    t: float = 0.0,
    robot: int = 0,
    seed: int = 0,
    draws: Draws | None = None,
) -> Action:
    """Run one cycle of ``controller`` on the inputs given, outside any simulation (to test it).

    Parameters
    ----------
    controller : Controller or a Controller class
        A class is made with its default parameters and the default scenario.
    role, heard, in_nest, in_target, bumped, heading, speed, velocity, t, robot
        The :class:`Inputs` of the cycle.
    memory
        The robot's memory (None: ``controller.memory(robot)``); a mutable one
        shows afterwards what the cycle changed.
    seed : int
        Seed of the draws when ``draws`` is not given.
    draws : Draws, optional
        The draws to use.

    Returns
    -------
    Action
        What the controller returned.
    """
    if isinstance(controller, type):
        values = {p.name: p.default for p in controller.params}
        controller = controller(values, Scenario())
    if memory is None:
        memory = controller.memory(robot)
    if not math.isfinite(t):
        raise ValueError(f"one_cycle: t must be finite, got {t!r}")
    inputs = Inputs(
        robot=robot,
        t=float(t),
        role=role,
        heard=tuple(heard),
        in_nest=in_nest,
        in_target=in_target,
        bumped=bumped,
        heading=float(heading),
        speed=float(speed),
        velocity=(float(velocity[0]), float(velocity[1])),
        memory=memory,
        draws=draws if draws is not None else _SeededDraws(seed),
    )
    return controller.cycle(inputs)
