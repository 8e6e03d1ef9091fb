"""Drawing points in the arena's free space: rejection sampling in vectorised rounds.

:class:`FreeSampling` is the arena's sampling (:class:`~eventswarm.space.arena.Arena`
inherits it): :meth:`~FreeSampling.sample_free` and
:meth:`~FreeSampling.sample_disc` propose points in batches sized by the
expected acceptance rate (:func:`rejection_sample`) and keep those that are
accepted, so that a round usually suffices and the draws of a stream do not
depend on how the batches fall.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from shapely.geometry import Point

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

__all__ = ["QUAD_SEGS", "FreeSampling", "proposals", "rejection_sample"]

#: Segments per quarter circle when eroding free space. GEOS places the arc
#: vertices on the true circle, so the chords let through points up to
#: ``clearance * (1 - cos(pi / 128)) ≈ 3e-4 * clearance`` closer to an
#: obstacle corner than asked; 32 keeps that far below any body size.
QUAD_SEGS = 32

#: Safety cap on rejection-sampling rounds; only hit if the acceptance region
#: is a sliver far smaller than its computed area suggests.
_MAX_ROUNDS = 10_000


def proposals(wanted: int, rate: float) -> int:
    """Return how many proposals one rejection round draws for ``wanted`` points.

    Parameters
    ----------
    wanted : int
        Points still wanted.
    rate : float
        Expected acceptance probability.

    Returns
    -------
    int
        A little more than ``wanted / rate``, so that one round usually suffices.
    """
    return int(math.ceil(wanted / rate * 1.1)) + 16


def rejection_sample(
    n: int,
    propose: Callable[[int], np.ndarray],
    accept: Callable[[np.ndarray], np.ndarray],
    rate: float,
) -> np.ndarray:
    """Draw ``n`` accepted proposals in vectorised batches.

    Parameters
    ----------
    n : int
        Number of points wanted.
    propose : callable
        ``propose(m)`` returns ``m`` candidate points, shape ``(m, 2)``.
    accept : callable
        ``accept(points)`` returns a boolean mask of shape ``(m,)``.
    rate : float
        Expected acceptance probability, used to size the batches.

    Returns
    -------
    numpy.ndarray
        Accepted points in order of proposal, shape ``(n, 2)``.
    """
    out = np.empty((n, 2))
    have = 0
    for _ in range(_MAX_ROUNDS):
        if have >= n:
            return out
        cand = propose(proposals(n - have, rate))
        good = cand[accept(cand)]
        take = min(len(good), n - have)
        out[have : have + take] = good[:take]
        have += take
    if have >= n:
        return out
    raise RuntimeError("rejection sampling did not converge")


class FreeSampling:
    """Uniform draws in the free space of an arena (a part of :class:`~eventswarm.space.arena.Arena`).

    Uses the arena's ``contains`` and its eroded free space; keeps the
    free area of each disc it has sampled (``_disc_area``).
    """

    if TYPE_CHECKING:
        _disc_area: dict[tuple[float, float, float, float], float]

        def contains(self, xy: np.ndarray, clearance: float = 0.0) -> np.ndarray:
            """Test whether points are in free space at ``clearance`` (the arena's)."""

        def _free_eroded(self, clearance: float) -> BaseGeometry:
            """Return free space eroded by ``clearance`` (the arena's)."""

    def sample_free(self, rng: np.random.Generator, n: int, clearance: float = 0.0) -> np.ndarray:
        """Draw points uniformly in free space eroded by ``clearance``.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of randomness.
        n : int
            Number of points.
        clearance : float, optional
            Minimum distance to every wall and obstacle [m], default 0.

        Returns
        -------
        numpy.ndarray
            Points of shape ``(n, 2)``, all satisfying ``contains(., clearance)``.

        Raises
        ------
        ValueError
            If no free space is left at that clearance.
        """
        geom = self._free_eroded(clearance)
        if n <= 0:
            return np.empty((0, 2))
        if geom.is_empty or geom.area <= 0.0:
            raise ValueError(f"no free space with clearance {clearance}")
        x0, y0, x1, y1 = geom.bounds
        lo, hi = np.array([x0, y0]), np.array([x1, y1])
        rate = geom.area / ((x1 - x0) * (y1 - y0))
        return rejection_sample(
            n,
            lambda m: rng.uniform(lo, hi, size=(m, 2)),
            lambda p: self.contains(p, clearance),
            rate,
        )

    def sample_disc(
        self,
        rng: np.random.Generator,
        center: np.ndarray,
        radius: float,
        n: int,
        clearance: float = 0.0,
    ) -> np.ndarray:
        """Draw points uniformly in a disc intersected with eroded free space.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of randomness.
        center : numpy.ndarray
            Disc centre, shape ``(2,)`` [m].
        radius : float
            Disc radius [m].
        n : int
            Number of points.
        clearance : float, optional
            Minimum distance to every wall and obstacle [m], default 0.

        Returns
        -------
        numpy.ndarray
            Points of shape ``(n, 2)``, each within ``radius`` of ``center``
            and satisfying ``contains(., clearance)``.

        Raises
        ------
        ValueError
            If the disc does not meet free space at that clearance.
        """
        c = np.asarray(center, dtype=float).reshape(2)
        if n <= 0:
            return np.empty((0, 2))
        rate = self.disc_rate(c, radius, clearance)

        def propose(m: int) -> np.ndarray:
            u = rng.uniform(0.0, 1.0, m)
            return self.disc_points(c, radius, u, rng.uniform(0.0, 2.0 * math.pi, m))

        return rejection_sample(n, propose, lambda p: self.contains(p, clearance), rate)

    @staticmethod
    def disc_points(
        center: np.ndarray, radius: float, u: np.ndarray, angle: np.ndarray
    ) -> np.ndarray:
        """Map uniform draws to points of a disc, uniform in area.

        Parameters
        ----------
        center : numpy.ndarray
            Disc centre, shape ``(2,)`` [m].
        radius : float
            Disc radius [m].
        u : numpy.ndarray
            Draws from U[0, 1), shape ``(m,)``: the square of the relative distance from the centre.
        angle : numpy.ndarray
            Draws from U[0, 2π), shape ``(m,)`` [rad].

        Returns
        -------
        numpy.ndarray
            Points, shape ``(m, 2)``.
        """
        # sqrt of a uniform radius makes the density uniform in area.
        r = radius * np.sqrt(u)
        # The C library's cos and sin: numpy's take a vectorised path on processors
        # with AVX-512 that may round otherwise, and a release position is a trajectory.
        a = np.asarray(angle, dtype=float).tolist()
        cos = np.fromiter(map(math.cos, a), dtype=float, count=len(a))
        sin = np.fromiter(map(math.sin, a), dtype=float, count=len(a))
        return center + np.column_stack((r * cos, r * sin))

    def disc_rate(self, center: np.ndarray, radius: float, clearance: float = 0.0) -> float:
        """Return the share of a disc's area that is free space at ``clearance``.

        Parameters
        ----------
        center : numpy.ndarray
            Disc centre, shape ``(2,)`` [m].
        radius : float
            Disc radius [m].
        clearance : float, optional
            Minimum distance to every wall and obstacle [m], default 0.

        Returns
        -------
        float
            In ``(0, 1]``; the acceptance rate of :meth:`sample_disc`'s proposals.

        Raises
        ------
        ValueError
            If the radius is not positive or the disc does not meet free space.
        """
        if not radius > 0.0:
            raise ValueError(f"radius must be > 0, got {radius}")
        overlap = self._disc_free_area(center, float(radius), float(clearance))
        if overlap <= 0.0:
            raise ValueError(f"disc at {tuple(center)} of radius {radius} has no free space")
        return min(1.0, overlap / (math.pi * radius**2))

    def _disc_free_area(self, center: np.ndarray, radius: float, clearance: float) -> float:
        """Area of free space at ``clearance`` inside the disc, cached.

        Releases draw one robot at a time from the same nest disc: the GEOS
        buffer and intersection that size the batches are made once per disc.
        """
        key = (float(center[0]), float(center[1]), radius, clearance)
        area = self._disc_area.get(key)
        if area is None:
            geom = self._free_eroded(clearance)
            # The polygonal disc only sizes batches; proposals use the exact disc.
            disc = Point(center).buffer(radius, quad_segs=QUAD_SEGS)
            area = self._disc_area[key] = float(geom.intersection(disc).area)
        return area
