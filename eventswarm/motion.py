"""Kinematics of every body: one vectorised SimPy process at a fixed step.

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

The module also answers range queries (who is within δ of a robot) for the
radio.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import TYPE_CHECKING

import numpy as np
import simpy
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .params import MotionParams

if TYPE_CHECKING:
    from .arena import Arena

__all__ = ["Motion"]

#: Above this many bodies a k-d tree answers range queries; below, a
#: vectorised scan of all positions is faster.
_TREE_THRESHOLD = 400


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
    n : int
        Number of bodies (robots), inactive until :meth:`place` is called.

    Attributes
    ----------
    pos : ndarray, shape (n, 2)
        Positions [m].
    heading : ndarray, shape (n,)
        Headings α [rad].
    speed : ndarray, shape (n,)
        Speeds [m/s]; 0 for beacons.
    active : ndarray of bool, shape (n,)
        Bodies present in the arena.
    radius : float
        Body radius (0 for particles).
    """

    def __init__(self, env: simpy.Environment, params: MotionParams, arena: Arena, n: int) -> None:
        self.env = env
        self.params = params
        self.arena = arena
        self.n = n
        self.disc = params.body == "disc"
        self.radius = params.diameter / 2.0 if self.disc else 0.0
        self.pos = np.zeros((n, 2))
        self.heading = np.zeros(n)
        self.speed = np.zeros(n)
        self.active = np.zeros(n, dtype=bool)
        self.steps = 0
        #: Time the positions are from: the last motion step.
        self.t_pos = 0.0
        self._tree: cKDTree | None = None
        self._tree_ids: NDArray[np.intp] | None = None
        self._tree_step = -1
        self._verlet: tuple[NDArray[np.intp], NDArray[np.intp]] | None = None
        self._travel = 0.0
        self._pending = 0.0
        # Skin of the Verlet list: eight steps of travel at v₀. Each body may
        # use up half of it, so at v₀ the list holds for four steps.
        self._skin = 8.0 * params.v0 * params.dt
        self._scratch = np.empty(n, dtype=np.complex128)
        # pos seen as complex numbers x + iy (a view: pos is never rebound).
        self._z = self.pos.view(np.complex128).ravel()
        self._scratch_d = np.empty(n)
        self._scratch_mask = np.empty(n, dtype=bool)
        env.process(self._run())

    # -- bodies ---------------------------------------------------------------

    def place(self, i: int, xy: NDArray[np.float64], heading: float, speed: float) -> None:
        """Put body ``i`` into the arena at ``xy``."""
        self.pos[i] = xy
        self.heading[i] = heading
        self.speed[i] = speed
        self.active[i] = True
        self._tree_step = -1
        self._verlet = None

    def remove(self, i: int) -> None:
        """Take body ``i`` out of the arena (a failed robot)."""
        self.active[i] = False
        self.speed[i] = 0.0
        self._tree_step = -1
        self._verlet = None

    def fits(self, xy: NDArray[np.float64]) -> bool:
        """Whether a new body at ``xy`` respects walls, obstacles and other bodies."""
        if not bool(self.arena.contains(xy[None, :], self.radius)[0]):
            return False
        if not self.disc:
            return True
        d = self.pos[self.active] - xy
        return bool(np.all(np.einsum("ij,ij->i", d, d) >= self.params.diameter**2))

    # -- range queries ----------------------------------------------------------

    def neighbours(self, i: int, r: float) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Active bodies other than ``i`` within distance ``r`` of body ``i``.

        Returns the ids in increasing order, and their distances. The distance
        test is inclusive (``d ≤ r``), as the paper's region 𝒟_a is a closed disc.
        """
        p = self.pos[i]
        if self.n <= _TREE_THRESHOLD:
            # Positions seen as complex numbers: |z − z_i| is one ufunc call.
            z = self._z
            dist = np.abs(np.subtract(z, z[i], out=self._scratch), out=self._scratch_d)
            mask = np.less_equal(dist, r, out=self._scratch_mask)
            mask &= self.active
            mask[i] = False
            ids = mask.nonzero()[0]
            return ids, dist[ids]
        tree, tree_ids = self._index()
        hits = tree_ids[tree.query_ball_point(p, r, return_sorted=True)]
        hits = hits[hits != i]
        d = self.pos[hits] - p
        return hits, np.sqrt(np.einsum("ij,ij->i", d, d))

    def _index(self) -> tuple[cKDTree, NDArray[np.intp]]:
        # Positions change only at motion steps: one tree serves every query
        # made between two steps.
        if self._tree is None or self._tree_step != self.steps or self._tree_ids is None:
            self._tree_ids = np.flatnonzero(self.active)
            self._tree = cKDTree(self.pos[self._tree_ids])
            self._tree_step = self.steps
        return self._tree, self._tree_ids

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
        """Advance every moving body by one step of ``dt`` seconds."""
        self.steps += 1
        movers = np.flatnonzero(self.active & (self.speed > 0.0))
        if movers.size == 0:
            return
        self._pending = float(self.speed[movers].max()) * dt
        self._travel += self._pending
        self._avoid(movers)
        old = self.pos[movers]
        z = old.view(np.complex128).ravel()
        new = z + (self.speed[movers] * dt) * np.exp(1j * self.heading[movers])
        new_xy = new.view(np.float64).reshape(-1, 2)
        inside = self.arena.contains(new_xy, self.radius)
        if not self.disc:
            # A point can step over an obstacle thinner than its step; a disc
            # cannot (its step is shorter than its diameter).
            inside &= ~self.arena.blocked_moves(old, new_xy)
        self.pos.view(np.complex128).ravel()[movers] = np.where(inside, new, z)
        self._pending = 0.0
        if self.disc:
            self._resolve_overlaps(movers, old)

    def _contacts(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
        """Pairs of disc bodies that may be in contact, and their current distances.

        A Verlet list: the pairs closer than a diameter plus the sensing gap
        plus a skin, found with a k-d tree, hold every pair closer than a
        diameter plus the gap for as long as no body has moved more than half
        the skin since; only then is the tree rebuilt. Between rebuilds only
        the distances of the listed pairs are computed.
        """
        skin = self._skin
        # The list holds until some body may have moved half the skin: the
        # step adds up the largest distance any body could travel (an undone
        # move only goes back to where the body was).
        if self._verlet is not None and self._travel > 0.5 * skin:
            self._verlet = None
        if self._verlet is None:
            ids = np.flatnonzero(self.active)
            # An unbalanced, non-compact tree builds several times faster.
            tree = cKDTree(self.pos[ids], balanced_tree=False, compact_nodes=False)
            pairs = tree.query_pairs(self.params.diameter + self.params.sense + skin, output_type="ndarray")
            self._verlet = (ids[pairs[:, 0]], ids[pairs[:, 1]])
            # Built before this step's move: that move still counts.
            self._travel = self._pending
        a, b = self._verlet
        d = self.pos[a] - self.pos[b]
        return a, b, np.hypot(d[:, 0], d[:, 1])

    def _avoid(self, movers: NDArray[np.intp]) -> None:
        """Turn bodies away from contacts closer than the sensing gap.

        Vectors are complex numbers here (x + iy): the step is a few dozen
        array operations on small arrays, so fewer, fused operations matter.
        """
        z = self.pos.view(np.complex128).ravel()
        sense = self.params.sense
        normal = np.zeros(self.n, dtype=np.complex128)

        near_wall = ~self.arena.contains(self.pos[movers], self.radius + sense)
        if near_wall.any():
            idx = movers[near_wall]
            q = self.arena.nearest_boundary(self.pos[idx])
            nz = z[idx] - q.view(np.complex128).ravel()
            length = np.abs(nz)
            ok = length > 0.0
            normal[idx[ok]] += nz[ok] / length[ok]

        if self.disc:
            a, b, length = self._contacts()
            ok = (length > 0.0) & (length <= self.params.diameter + sense)
            if ok.any():
                a, b, length = a[ok], b[ok], length[ok]
                u = (z[a] - z[b]) / length
                # Sum the unit normals of every contact of each body.
                normal += np.bincount(a, u.real, self.n) - np.bincount(b, u.real, self.n)
                normal += 1j * (np.bincount(a, u.imag, self.n) - np.bincount(b, u.imag, self.n))

        nz = normal[movers]
        length = np.abs(nz)
        touch = length > 0.0
        if not touch.any():
            return
        idx, nz = movers[touch], nz[touch] / length[touch]
        e = np.exp(1j * self.heading[idx])
        dot = (e * nz.conj()).real
        towards = dot < 0.0
        if towards.any():
            e = e[towards] - 2.0 * dot[towards] * nz[towards]
            self.heading[idx[towards]] = np.angle(e)

    def _moving_mask(self, movers: NDArray[np.intp]) -> NDArray[np.bool_]:
        mask = np.zeros(self.n, dtype=bool)
        mask[movers] = True
        return mask

    def _resolve_overlaps(self, movers: NDArray[np.intp], old: NDArray[np.float64]) -> None:
        """Undo the moves that made two disc bodies overlap, until none do.

        Every undone body goes back to where it was before the step, where it
        overlapped nobody's old position; each round undoes at least one move,
        so this ends, with no two bodies closer than a diameter.
        """
        a, b, dist = self._contacts()
        # A hair under the diameter: bodies exactly touching do not overlap,
        # and this keeps rounding from undoing a touching move forever.
        limit = self.params.diameter * (1.0 - 1e-9)
        moved: NDArray[np.bool_] | None = None
        while True:
            close = dist < limit
            if not close.any():
                return
            if moved is None:
                moved = self._moving_mask(movers)
                start = np.zeros((self.n, 2))
                start[movers] = old
            mark = np.zeros(self.n, dtype=bool)
            mark[a[close]] = True
            mark[b[close]] = True
            undo = np.flatnonzero(mark & moved)
            if undo.size == 0:
                return
            self.pos[undo] = start[undo]
            moved[undo] = False
            a, b, dist = self._contacts()
