"""Geometry of the domain 𝒟: free space, sampling and path bounds.

The arena is the rectangle ``[0, width] × [0, height]`` minus the union of the
obstacles. Free space is treated as a *closed* set: a point on a wall or on an
obstacle's boundary is free, a point strictly inside an obstacle is not. All
point queries take an ``(n, 2)`` array and are vectorised through shapely 2.

The shortest obstacle-avoiding path between the nest 𝒮 and the target 𝒯 gives
the paper's lower bound on the duration of one foraging round trip.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np
import shapely
from scipy.ndimage import distance_transform_edt
from shapely.geometry import MultiPolygon, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from eventswarm.config.params import ArenaParams, RegionParams
from eventswarm.space.geometry import contains_points
from eventswarm.space.paths import shortest_route
from eventswarm.space.sampling import QUAD_SEGS, FreeSampling

if TYPE_CHECKING:
    from eventswarm.config.params import Scenario

__all__ = ["Arena"]


def _as_points(xy: np.ndarray) -> np.ndarray:
    """Return ``xy`` as a float array of shape ``(n, 2)``.

    Parameters
    ----------
    xy : numpy.ndarray
        Points, shape ``(n, 2)``, or a single point of shape ``(2,)``.

    Returns
    -------
    numpy.ndarray
        Array of shape ``(n, 2)``; a single point becomes ``(1, 2)``.
    """
    pts = np.asarray(xy, dtype=float)
    if pts.ndim == 1:
        pts = pts.reshape(1, -1)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"expected points of shape (n, 2), got {np.shape(xy)}")
    return pts


class Arena(FreeSampling):
    """The bounded domain 𝒟 with its obstacles, nest 𝒮 and target 𝒯.

    Parameters
    ----------
    arena : ArenaParams
        Size of the rectangle and the obstacle polygons.
    nest : RegionParams
        Centre and radius of the nest disc 𝒮.
    target : RegionParams
        Centre and radius of the target disc 𝒯.

    Attributes
    ----------
    width, height : float
        Size of the rectangle ``[0, width] × [0, height]`` [m].
    nest_center, target_center : numpy.ndarray
        Centres c_S and c_T as the scenario gives them, shape ``(2,)`` [m]:
        where the run starts. Where 𝒮 and 𝒯 are during a run is the run's
        state (``RunState.pf`` at ``PF.NEST`` and ``PF.TARGET``), which a
        ``move-target`` fault changes; the arena answers for the scenario's
        discs only (its sampling and its path bound).
    nest_radius, target_radius : float
        Radii r_S and r_T [m], as the scenario gives them.
    obstacles : list of shapely.geometry.Polygon
        The obstacle polygons, as given (not clipped to the rectangle).
    free : shapely.geometry.Polygon or shapely.geometry.MultiPolygon
        The rectangle minus the union of the obstacles; a MultiPolygon only
        if the obstacles cut the arena into several pieces.
    free_area : float
        Area of ``free`` [m²].

    Drawing points in free space (:meth:`sample_free`, :meth:`sample_disc`)
    is :class:`~eventswarm.space.sampling.FreeSampling`'s.

    Raises
    ------
    ValueError
        If the rectangle is degenerate or an obstacle is not a valid polygon.
    """

    def __init__(self, arena: ArenaParams, nest: RegionParams, target: RegionParams) -> None:
        if not (arena.width > 0.0 and arena.height > 0.0):
            raise ValueError(f"arena must have positive size, got {arena.width} x {arena.height}")
        self.width = float(arena.width)
        self.height = float(arena.height)
        self.nest_center = np.asarray(nest.center, dtype=float).reshape(2)
        self.target_center = np.asarray(target.center, dtype=float).reshape(2)
        self.nest_radius = float(nest.radius)
        self.target_radius = float(target.radius)

        self.obstacles: list[Polygon] = []
        for i, obstacle in enumerate(arena.obstacles):
            poly = Polygon(obstacle.polygon)
            if not poly.is_valid or poly.is_empty:
                reason = shapely.is_valid_reason(poly)
                raise ValueError(f"obstacle {i} is not a simple polygon: {reason}")
            self.obstacles.append(poly)

        self._obstacle_bounds = (
            tuple(shapely.union_all(self.obstacles).bounds)
            if self.obstacles
            else (0.0, 0.0, 0.0, 0.0)
        )
        self._grid: tuple[np.ndarray, float, float, float, float] | None = None
        #: The obstacles as the kernels take them (:meth:`edge_arrays`), built when first needed.
        self._edges: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._obstacle_union = shapely.union_all(self.obstacles) if self.obstacles else None
        if self._obstacle_union is not None:
            shapely.prepare(self._obstacle_union)
        self._box = box(0.0, 0.0, self.width, self.height)
        free: BaseGeometry = self._box
        if self.obstacles:
            free = self._box.difference(shapely.union_all(self.obstacles))
        self.free: Polygon | MultiPolygon = free
        self.free_area = float(self.free.area)
        self._boundary = self.free.boundary
        # Obstacle edges inside the arena (the parts of the free boundary that
        # are not on the walls).
        self._obstacle_boundary = (
            self._boundary.difference(self._box.boundary) if self.obstacles else None
        )
        shapely.prepare(self.free)

        # Spacing of floats at the arena's scale: erosions below it are no-ops.
        self._resolution = float(np.spacing(max(self.width, self.height)))
        self._eroded: dict[float, BaseGeometry] = {0.0: self.free}
        # Area of free space (at a clearance) in a disc, by (x, y, radius, clearance).
        self._disc_area: dict[tuple[float, float, float, float], float] = {}
        self._path: tuple[float, np.ndarray] | None = None

    def edge_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the obstacles as arrays for the compiled kernels (:mod:`eventswarm.space.geometry`).

        Returns
        -------
        edges : numpy.ndarray
            Every obstacle edge as ``(x0, y0, x1, y1)``, shape ``(E, 4)``,
            polygon after polygon.
        starts : numpy.ndarray
            Polygon ``p`` owns ``edges[starts[p] : starts[p + 1]]``, shape ``(P + 1,)``.
        boxes : numpy.ndarray
            Bounding box ``(xmin, ymin, xmax, ymax)`` of each polygon, shape ``(P, 4)``.
        """
        edges = [np.empty((0, 4))]
        starts = [0]
        for poly in self.obstacles:
            c = np.asarray(poly.exterior.coords, dtype=float)[:-1]
            edges.append(np.column_stack((c, np.roll(c, -1, axis=0))))
            starts.append(starts[-1] + len(c))
        boxes = np.array([poly.bounds for poly in self.obstacles], dtype=float).reshape(-1, 4)
        return (
            np.ascontiguousarray(np.concatenate(edges)),
            np.asarray(starts, dtype=np.int64),
            boxes,
        )

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Arena:
        """Build the arena of a scenario.

        Parameters
        ----------
        scenario : Scenario
            Uses its ``arena``, ``nest`` and ``target`` sections.

        Returns
        -------
        Arena
            The arena of the scenario.
        """
        return cls(scenario.arena, scenario.nest, scenario.target)

    # ------------------------------------------------------------------ space

    def _free_eroded(self, clearance: float) -> BaseGeometry:
        """Return free space eroded by ``clearance``, prepared and cached.

        Parameters
        ----------
        clearance : float
            Erosion distance, ``>= 0`` [m].

        Returns
        -------
        shapely.geometry.base.BaseGeometry
            The set of free points at distance ``>= clearance`` from every wall
            and obstacle (possibly empty or a MultiPolygon).
        """
        key = float(clearance)
        geom = self._eroded.get(key)
        if geom is None:
            if not key >= 0.0:
                raise ValueError(f"clearance must be >= 0, got {clearance}")
            if key < self._resolution:
                # Cannot move any representable coordinate, and GEOS returns an
                # empty geometry for subnormal buffer distances.
                geom = self.free
            else:
                # Built once per distinct clearance (typically one per body
                # size): buffering is costly, the prepared point test is not.
                geom = self.free.buffer(-key, quad_segs=QUAD_SEGS)
                shapely.prepare(geom)
            self._eroded[key] = geom
        return geom

    def contains(self, xy: np.ndarray, clearance: float = 0.0) -> np.ndarray:
        """Test whether points lie in free space with a given clearance.

        Parameters
        ----------
        xy : numpy.ndarray
            Points, shape ``(n, 2)`` (a single ``(2,)`` point is accepted).
        clearance : float, optional
            Minimum distance to every wall and obstacle [m], default 0.

        Returns
        -------
        numpy.ndarray
            Boolean array of shape ``(n,)``. The test is closed: a point at
            distance exactly ``clearance`` is accepted. It is the motion's own
            test (:func:`eventswarm.space.geometry.contains`), with exact
            distances to the edges.
        """
        pts = np.ascontiguousarray(_as_points(xy))
        if not clearance >= 0.0:
            raise ValueError(f"clearance must be >= 0, got {clearance}")
        if self._edges is None:
            self._edges = self.edge_arrays()
        return contains_points(
            pts[:, 0].copy(),
            pts[:, 1].copy(),
            float(clearance),
            self.width,
            self.height,
            *self._edges,
        )

    def _obstacle_distance_bound(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Return a lower bound on the distance from each point to the nearest obstacle.

        Read off a distance transform of the obstacles on a grid of spacing h
        around them, built once: cells whose centre lies within h/√2 of an
        obstacle are marked, so every obstacle point is within h/√2 of a
        marked centre and the true distance is at least the grid distance
        minus √2·h. Points off the grid are at least its padding away. The
        motion step asks GEOS only about points whose bound is too small to
        decide.
        """
        if self._grid is None:
            self._grid = self._build_obstacle_grid()
        dist, gx0, gy0, h, pad = self._grid
        ix = np.floor((x - gx0) / h).astype(np.intp)
        iy = np.floor((y - gy0) / h).astype(np.intp)
        on = (ix >= 0) & (ix < dist.shape[1]) & (iy >= 0) & (iy < dist.shape[0])
        bound = np.full(x.shape, pad)
        bound[on] = dist[iy[on], ix[on]]
        return bound

    def _build_obstacle_grid(self) -> tuple[np.ndarray, float, float, float, float]:
        x0, y0, x1, y1 = self._obstacle_bounds
        pad = 0.1
        h = max(0.004, max(x1 - x0 + 2 * pad, y1 - y0 + 2 * pad) / 1000.0)
        gx0, gy0 = x0 - pad, y0 - pad
        nx = int(math.ceil((x1 - x0 + 2 * pad) / h))
        ny = int(math.ceil((y1 - y0 + 2 * pad) / h))
        cx = gx0 + (np.arange(nx) + 0.5) * h
        cy = gy0 + (np.arange(ny) + 0.5) * h
        gx, gy = np.meshgrid(cx, cy)
        grown = shapely.union_all(self.obstacles).buffer(h / math.sqrt(2.0))
        shapely.prepare(grown)
        marked = shapely.intersects_xy(grown, gx.ravel(), gy.ravel()).reshape(ny, nx)
        cells = distance_transform_edt(~marked) * h
        bound = np.clip(cells - math.sqrt(2.0) * h, 0.0, pad)
        return bound, gx0, gy0, h, pad

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Return the distance from each point to the nearest wall or obstacle.

        Parameters
        ----------
        xy : numpy.ndarray
            Points, shape ``(n, 2)``.

        Returns
        -------
        numpy.ndarray
            Distances, shape ``(n,)`` [m]; 0 for points outside free space.
        """
        pts = _as_points(xy)
        dist = np.asarray(shapely.distance(self._boundary, shapely.points(pts)), dtype=float)
        return np.where(self.contains(pts), dist, 0.0)

    def nearest_boundary(self, xy: np.ndarray) -> np.ndarray:
        """Return the nearest point of the free-space boundary to each point.

        Parameters
        ----------
        xy : numpy.ndarray
            Points, shape ``(n, 2)``.

        Returns
        -------
        numpy.ndarray
            Nearest points on a wall or an obstacle boundary, shape ``(n, 2)``.
        """
        pts = _as_points(xy)
        x, y = pts[:, 0], pts[:, 1]
        # The nearest wall point is a projection on the nearest side of the
        # rectangle (numpy, no GEOS call); GEOS is asked only about points
        # that may be nearer to an obstacle than to every wall.
        sides = np.column_stack((x, self.width - x, y, self.height - y))
        side = np.argmin(sides, axis=1)
        wall_dist = sides[np.arange(len(pts)), side]
        out = pts.copy()
        out[side == 0, 0] = 0.0
        out[side == 1, 0] = self.width
        out[side == 2, 1] = 0.0
        out[side == 3, 1] = self.height
        if self.obstacles:
            cand = np.flatnonzero(self._obstacle_distance_bound(x, y) < wall_dist)
            if cand.size:
                lines = shapely.shortest_line(self._obstacle_boundary, shapely.points(pts[cand]))
                # Each shortest line runs from the boundary (first vertex) to the point.
                coords = shapely.get_coordinates(lines).reshape(cand.size, 2, 2)
                q = coords[:, 0, :]
                dq = np.hypot(q[:, 0] - x[cand], q[:, 1] - y[cand])
                nearer = dq < wall_dist[cand]
                out[cand[nearer]] = q[nearer]
        return out

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Test whether a straight segment stays in free space.

        Parameters
        ----------
        a, b : numpy.ndarray
            End points, shape ``(2,)``.

        Returns
        -------
        bool
            True if the segment stays inside the rectangle and does not enter
            the interior of any obstacle; touching an obstacle's boundary,
            a vertex or running along an edge is allowed.
        """
        pa = np.asarray(a, dtype=float).reshape(1, 2)
        pb = np.asarray(b, dtype=float).reshape(1, 2)
        return bool(self.segments_free(pa, pb)[0])

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Test, for many segments at once, whether each stays in free space.

        Parameters
        ----------
        a, b : numpy.ndarray
            End points, shape ``(m, 2)`` each.

        Returns
        -------
        numpy.ndarray
            Shape ``(m,)``, bool: as :meth:`segment_free`, segment by segment.
        """
        pa = np.asarray(a, dtype=float).reshape(-1, 2)
        pb = np.asarray(b, dtype=float).reshape(-1, 2)
        out = np.empty(len(pa), dtype=bool)
        point = np.all(pa == pb, axis=1)
        if point.any():
            out[point] = shapely.intersects_xy(self.free, pa[point, 0], pa[point, 1])
        if (~point).any():
            lines = shapely.linestrings(np.stack([pa[~point], pb[~point]], axis=1))
            out[~point] = shapely.covers(self.free, lines)
        return out

    # ------------------------------------------------------------ path bound

    def shortest_path(self) -> tuple[float, np.ndarray]:
        """Return the shortest obstacle-avoiding path between 𝒮 and 𝒯.

        A visibility graph joins the two centres and the reflex vertices of
        free space by every segment that free space covers (it may touch an
        obstacle's boundary, not enter its interior);
        Dijkstra between the centres gives the geodesic distance d(c_S, c_T).
        Because the discs are free of obstacles, the distance between their
        boundaries is ``L = d(c_S, c_T) - r_S - r_T`` (clipped at 0). The
        result is cached.

        Returns
        -------
        length : float
            L [m].
        polyline : numpy.ndarray
            Read-only vertices of the path from the nest boundary to the
            target boundary, shape ``(k, 2)`` with ``k >= 2``. If the discs
            overlap along the path (``L == 0``) both end points coincide.

        Raises
        ------
        ValueError
            If a centre is not in free space or no path joins them.

        Warns
        -----
        UserWarning
            If a disc is not covered by free space, in which case L is only an
            approximation and may exceed the true boundary-to-boundary distance.
        """
        if self._path is not None:
            return self._path
        cs, ct = self.nest_center, self.target_center
        for name, c, r in (("nest", cs, self.nest_radius), ("target", ct, self.target_radius)):
            if not self.contains(c)[0]:
                raise ValueError(f"{name} centre {tuple(c)} is not in free space")
            if r > 0.0 and not self.free.covers(Point(c).buffer(r, quad_segs=QUAD_SEGS)):
                warnings.warn(
                    f"{name} disc is not obstacle-free; the path length is approximate",
                    stacklevel=2,
                )

        length, polyline = shortest_route(self.free, cs, self.nest_radius, ct, self.target_radius)
        polyline.setflags(write=False)
        self._path = (length, polyline)
        return self._path

    def lower_bound_round_trip(self, v0: float) -> float:
        """Return the lower bound 2 L / v₀ on one 𝒮 → 𝒯 → 𝒮 round trip.

        Parameters
        ----------
        v0 : float
            Forager speed v₀ [m/s], > 0.

        Returns
        -------
        float
            Minimum round-trip duration [s].
        """
        if not v0 > 0.0:
            raise ValueError(f"v0 must be > 0, got {v0}")
        return 2.0 * self.shortest_path()[0] / v0
