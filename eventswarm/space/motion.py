"""The motion of every body: one SimPy process at a fixed step (the face of the motion step).

Robots only choose a heading and a speed (their control law runs in their
own processes, at their own clocks); this module moves all bodies together
every ``motion.dt`` seconds and enforces the physics the control law does not
see (Assumption 1.3 of the paper: collision avoidance acts independently of
the design dynamics):

* bodies never leave the arena or enter an obstacle;
* ``disc`` bodies (Elisa-3-like, diameter 4 cm) never overlap, and turn away
  from a wall, an obstacle or another robot closer than ``motion.sense``
  (2 cm, the Elisa-3 infrared threshold);
* ``particle`` bodies are points: they turn away from walls and obstacles but
  pass through each other, as in the paper's particle simulator.

The avoidance turn is a specular reflection of the heading about the tangent
of the contact (the mean of the contact normals when there are several), taken
only when the body moves towards the contact. A move that would still break a
constraint is not made: the body stays where it is for that step, so the
constraints hold exactly, at every step, for every body.

The step itself is one compiled kernel (:func:`eventswarm.space.motion_step.motion_step`)
over the run's state, where this class writes the arena's obstacles as edge arrays.

The module also answers range queries (who is within δ of a robot) for the
radio: a compiled scan of every body in small swarms, and above
``_SCAN_MAX`` bodies a cell grid (:mod:`eventswarm.space.cellgrid`) built at most
once per motion step and shared by every query until the next step.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from typing import TYPE_CHECKING

import numpy as np
import simpy
from numpy.typing import NDArray

from eventswarm.config.params import MotionParams
from eventswarm.core.jit import direct
from eventswarm.core.state import PF, PI
from eventswarm.space.cellgrid import NO_GRID, build_grid, neighbours
from eventswarm.space.motion_step import motion_step

if TYPE_CHECKING:
    from eventswarm.core.view import StateView
    from eventswarm.space.arena import Arena

__all__ = ["Motion"]

#: Up to this many bodies a compiled scan of all positions answers range
#: queries; above, a cell grid shared by the queries of one motion step
#: (measured in docs/performance.md).
_SCAN_MAX = 250

#: Cells of the range-query grid per query radius: narrower cells than the
#: radius make a query look at less area outside its disc, for a few more
#: rows of cells (measured in docs/performance.md).
_CELLS_PER_RADIUS = 2


class Motion:
    """Positions, headings and speeds of all bodies, and the process moving them.

    Parameters
    ----------
    env : simpy.Environment
        The environment the motion process runs in.
    params : MotionParams
        Body model, speed and step.
    arena : Arena
        The geometry bodies must respect.
    view : StateView
        The run's state, which holds the bodies' arrays (``pos``, ``heading``,
        ``speed``, ``active``, ``motion_time``; its robots are inactive until
        :meth:`place` is called) and into which the motion writes the arena
        and the body model the compiled step reads. The motion gives the view
        its range-query grid.

    Attributes
    ----------
    pos, heading, speed, active : ndarray
        The state's arrays of positions [m], headings α [rad], speeds [m/s]
        (0 for beacons) and presence in the arena (the same arrays, not copies).
    radius : float
        Body radius (0 for particles).
    """

    def __init__(
        self, env: simpy.Environment, params: MotionParams, arena: Arena, view: StateView
    ) -> None:
        self.env = env
        self.params = params
        self.arena = arena
        self.view = view
        state = self.state = view.state
        self.n = state.pos.shape[0]
        self.disc = params.body == "disc"
        self.radius = params.diameter / 2.0 if self.disc else 0.0
        # The state's arrays, under the names the motion's callers use; the
        # state never replaces them.
        self.pos = state.pos
        self.heading = state.heading
        self.speed = state.speed
        self.active = state.active
        self.steps = 0
        self._write_geometry()
        #: Changes whenever a body moves, arrives or leaves.
        self.version = 0
        # The range-query grid, and the (version, radius) it was built for.
        self._grid: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]] | None = None
        self._grid_key: tuple[int, float] | None = None
        self._kernel: Callable[..., float] | None = None
        view.track(self)
        env.process(self._run())

    def _write_geometry(self) -> None:
        """Write the arena and the body model into the state, where the compiled step reads them."""
        s, p = self.state, self.params
        s.edges, s.edge_starts, s.edge_boxes = self.arena.edge_arrays()
        s.pf[PF.WIDTH], s.pf[PF.HEIGHT] = self.arena.width, self.arena.height
        s.pf[PF.BODY_RADIUS], s.pf[PF.SENSE], s.pf[PF.DIAMETER] = self.radius, p.sense, p.diameter
        s.pi[PI.DISC] = self.disc
        self.view.changed()

    @property
    def t_pos(self) -> float:
        """Time the positions are from: the last motion step [s]."""
        return float(self.state.motion_time[0])

    @t_pos.setter
    def t_pos(self, t: float) -> None:
        self.state.motion_time[0] = t

    # -- bodies ---------------------------------------------------------------

    def place(self, i: int, xy: NDArray[np.float64], heading: float, speed: float) -> None:
        """Put body ``i`` into the arena at ``xy``."""
        self.pos[i] = xy
        self.heading[i] = heading
        self.speed[i] = speed
        self.active[i] = True
        self.version += 1

    def remove(self, i: int) -> None:
        """Take body ``i`` out of the arena (a failed robot)."""
        self.active[i] = False
        self.speed[i] = 0.0
        self.version += 1

    def clear_of_bodies(self, xy: NDArray[np.float64]) -> bool:
        """Whether a new body at ``xy`` would overlap no body in the arena (always, for particles)."""
        if not self.disc:
            return True
        d = self.pos[self.active] - xy
        return bool(np.all(np.einsum("ij,ij->i", d, d) >= self.params.diameter**2))

    # -- range queries ----------------------------------------------------------

    def neighbours(self, i: int, r: float) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Active bodies other than ``i`` within distance ``r`` of body ``i``.

        Returns the ids in increasing order, and their distances. The distance
        test is inclusive (``d ≤ r``), as the paper's region 𝒟_a is a closed disc.
        Cost: O(n) with a compiled scan up to ``_SCAN_MAX`` bodies, O(neighbours)
        above (plus one O(n) grid build per motion step).
        """
        grid = self.grid(r)
        return neighbours(self.pos, self.active, i, float(r), *(NO_GRID if grid is None else grid))

    def grid(
        self, r: float
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]] | None:
        """Return the cell grid of the bodies for queries of radius ``r``, or None when a scan is cheaper."""
        if self.n <= _SCAN_MAX:
            return None
        key = (self.version, float(r))
        if self._grid is None or self._grid_key != key:
            # Positions change only at motion steps: one grid serves every
            # query made between two steps.
            self._grid = build_grid(
                self.pos, np.flatnonzero(self.active), float(r) / _CELLS_PER_RADIUS
            )
            self._grid_key = key
        return self._grid

    # -- the process ------------------------------------------------------------

    def _run(self) -> Generator[simpy.Event, None, None]:
        dt = self.params.dt
        k = 0
        while True:
            k += 1
            # The k-th step happens at k·dt exactly, not at an accumulated sum.
            yield self.env.timeout(k * dt - self.env.now)
            self.step(dt)
            self.t_pos = k * dt

    def step(self, dt: float) -> None:
        """Advance every moving body by one step of ``dt`` seconds (see :mod:`eventswarm.space.motion_step`)."""
        self.steps += 1
        # The step reads only arrays the state never replaces: any build
        # of the compiled structure will do (and the positions it would take
        # a grid of are still those of the last version).
        compiled = self.view.compiled
        kernel = self._kernel
        if kernel is None:
            # Bound at the first step, after the warm-up compiled the kernel:
            # a call past numba's dispatch (the state's type is fixed).
            kernel = self._kernel = direct(motion_step)
        kernel(self.view.ready() if compiled is None else compiled, float(dt))
        self.version += 1
