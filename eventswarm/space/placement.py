"""Where released robots go: spots in the nest, drawn for a whole batch at once.

A released robot is put at a uniform random spot of the nest where it fits (in
free space at its body's clearance and, for discs, clear of every body in the
arena) and given a uniform random heading. One robot at a time, a spot costs a
rejection round of :meth:`Arena.sample_disc <eventswarm.space.arena.Arena.sample_disc>`
(a few numpy calls on a handful of proposals), and a large swarm releases
thousands of robots. :class:`NestSpots` computes the proposals of a batch of
robots in one pass, from the same uniform draws taken in the same order, so
that every spot and heading is exactly what the one-robot-at-a-time draw gives.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from eventswarm.space.sampling import proposals

if TYPE_CHECKING:
    from eventswarm.space.arena import Arena
    from eventswarm.space.motion import Motion

__all__ = ["NestSpots", "PlacementError"]

#: Rejection rounds of one spot before giving up, as :meth:`Arena.sample_disc`.
_MAX_ROUNDS = 10_000
#: Uniform draws taken from the generator at a time.
_BLOCK = 65_536


class PlacementError(ValueError):
    """The robots of a scenario do not fit where they must be placed."""


class NestSpots:
    """Spots and headings for robots released into the nest, one robot after another.

    Each robot takes, from the stream, rounds of ``m`` radius and ``m`` angle
    draws (the proposals of :meth:`Arena.sample_disc` for one point) until a
    round has a proposal in free space, whose first such proposal is its spot;
    if a disc there would overlap another body it starts again, up to
    ``tries`` times; then one draw gives its heading. Most robots need one
    round and one try, so the rounds of the next ``lookahead`` robots are
    computed together on that assumption; a robot that needs more is drawn
    alone, and the look-ahead starts again after it.

    Parameters
    ----------
    arena : Arena
        Where the nest is.
    motion : Motion
        The bodies a disc must keep clear of, and the body radius (clearance).
    rng : numpy.random.Generator
        The placement stream; nothing else may draw from it.
    tries : int
        Spots tried per robot before its release is put off.
    """

    def __init__(self, arena: Arena, motion: Motion, rng: np.random.Generator, tries: int) -> None:
        self.arena = arena
        self.motion = motion
        self.tries = tries
        self._rng = rng
        self._center = arena.nest_center
        self._radius = arena.nest_radius
        self._m = proposals(1, arena.disc_rate(self._center, self._radius, motion.radius))
        self._u = np.empty(0)
        self._p = 0
        # The look-ahead: per robot, whether its first round found a spot, that spot and its heading.
        self._found = np.empty(0, dtype=bool)
        self._spots = np.empty((0, 2))
        self._headings: list[float] = []
        self._row = 0

    def _take(self, k: int) -> np.ndarray:
        """Return the next ``k`` uniform draws of the stream."""
        self._ensure(k)
        out = self._u[self._p : self._p + k]
        self._p += k
        return out

    def _ensure(self, k: int) -> None:
        if self._p + k > self._u.size:
            self._u = np.concatenate((self._u[self._p :], self._rng.random(max(_BLOCK, k))))
            self._p = 0

    def _points(self, u: np.ndarray, t: np.ndarray) -> np.ndarray:
        # 2π·t is what Generator.uniform(0, 2π) makes of the same draw.
        return self.arena.disc_points(self._center, self._radius, u, (2.0 * math.pi) * t)

    def _look_ahead(self, robots: int) -> None:
        """Compute the first round and the heading of the next ``robots`` robots."""
        m, width = self._m, 2 * self._m + 1
        self._ensure(robots * width)
        block = self._u[self._p : self._p + robots * width].reshape(robots, width)
        cand = self._points(block[:, :m].ravel(), block[:, m : 2 * m].ravel())
        ok = self.arena.contains(cand, self.motion.radius).reshape(robots, m)
        first = np.argmax(ok, axis=1)
        self._found = np.asarray(ok.any(axis=1))
        self._spots = cand.reshape(robots, m, 2)[np.arange(robots), first]
        self._headings = (-math.pi + (2.0 * math.pi) * block[:, 2 * m]).tolist()
        self._row = 0

    def draw(self, lookahead: int = 1) -> tuple[np.ndarray, float] | None:
        """Return the spot and heading of the next robot, or None if it finds no spot.

        Parameters
        ----------
        lookahead : int
            Robots expected to be drawn before the next release (at least this one).

        Returns
        -------
        (numpy.ndarray, float) or None
            Its position, shape ``(2,)`` [m], and heading [rad]; None (and no
            heading drawn) when ``tries`` spots all overlapped other bodies.
        """
        if self._row >= self._found.size:
            self._look_ahead(max(1, lookahead))
        k = self._row
        if self._found[k] and self.motion.clear_of_bodies(self._spots[k]):
            self._p += 2 * self._m + 1
            self._row += 1
            return self._spots[k].copy(), self._headings[k]
        # Off the assumption: draw this robot alone, and look ahead afresh after it.
        self._found = np.empty(0, dtype=bool)
        for _ in range(self.tries):
            xy = self._spot()
            if self.motion.clear_of_bodies(xy):
                return xy, -math.pi + (2.0 * math.pi) * float(self._take(1)[0])
        return None

    def _spot(self) -> np.ndarray:
        """Draw rounds of proposals until one lies in free space; return the first that does."""
        m = self._m
        for _ in range(_MAX_ROUNDS):
            u = self._take(2 * m)
            cand = self._points(u[:m], u[m:])
            ok = self.arena.contains(cand, self.motion.radius)
            if ok.any():
                return cand[int(np.argmax(ok))].copy()
        raise RuntimeError("rejection sampling did not converge")
