"""The shortest obstacle-avoiding route between two discs: the paper's lower bound.

A shortest path in a closed polygonal domain bends only at reflex vertices
of the domain, so the visibility graph of the two centres and those vertices
holds it (:func:`shortest_route`); :meth:`Arena.shortest_path
<eventswarm.space.arena.Arena.shortest_path>` checks the regions and caches it.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.ops import substring

__all__ = ["reflex_vertices", "shortest_route"]


def reflex_vertices(geom: BaseGeometry) -> np.ndarray:
    """Return the reflex vertices of a polygonal region.

    A vertex is reflex when the region's interior angle there exceeds π. In a
    closed polygonal domain a shortest path bends only at reflex vertices, so
    these are the only vertices a visibility graph needs: the convex corners
    (arena corners, the inside of an obstacle's notch, walls meeting obstacle
    edges) can never lie on a shortest path.

    Parameters
    ----------
    geom : shapely.geometry.base.BaseGeometry
        A Polygon or MultiPolygon.

    Returns
    -------
    numpy.ndarray
        Unique reflex vertices, shape ``(m, 2)``.
    """
    found = [np.empty((0, 2))]
    for part in shapely.get_parts(geom):
        if not isinstance(part, Polygon) or part.is_empty:
            continue
        # With the exterior counter-clockwise and holes clockwise the region
        # is always on the left of the walk, so a right turn is reflex.
        poly = orient(part, sign=1.0)
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords)[:-1]
            e_in = c - np.roll(c, 1, axis=0)
            e_out = np.roll(c, -1, axis=0) - c
            cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
            found.append(c[cross < 0.0])
    return np.unique(np.concatenate(found), axis=0)


def shortest_route(
    free: BaseGeometry,
    cs: np.ndarray,
    nest_radius: float,
    ct: np.ndarray,
    target_radius: float,
) -> tuple[float, np.ndarray]:
    """Return the length and polyline of the shortest route from disc (cs, nest_radius) to disc (ct, target_radius) in ``free``.

    Dijkstra on the visibility graph (every segment that ``free`` covers
    between the two centres and the reflex vertices) gives the geodesic
    distance d(cs, ct); the route between the discs' boundaries is
    ``max(0, d − r_S − r_T)`` long, and its polyline is cut from the
    centres' route. See :meth:`Arena.shortest_path
    <eventswarm.space.arena.Arena.shortest_path>`.

    Raises
    ------
    ValueError
        If no route joins the centres.
    """
    verts = reflex_vertices(free)
    # A centre sitting on a vertex would create a zero-length edge.
    keep = ~(np.all(verts == cs, axis=1) | np.all(verts == ct, axis=1))
    nodes = np.vstack((cs, ct, verts[keep]))
    i, j = np.triu_indices(len(nodes), k=1)
    segments = shapely.linestrings(np.stack((nodes[i], nodes[j]), axis=1))
    # One covers() test over all pairs at once.
    visible = np.asarray(shapely.covers(free, segments), dtype=bool)
    i, j = i[visible], j[visible]
    weights = np.hypot(*(nodes[j] - nodes[i]).T)

    graph = nx.Graph()
    graph.add_nodes_from(range(len(nodes)))
    graph.add_weighted_edges_from(zip(i.tolist(), j.tolist(), weights.tolist(), strict=True))
    try:
        geodesic, route = nx.bidirectional_dijkstra(graph, 0, 1, weight="weight")
    except nx.NetworkXNoPath:
        raise ValueError("no obstacle-free path joins the nest and the target") from None

    geodesic = float(geodesic)
    length = max(0.0, geodesic - nest_radius - target_radius)
    line = LineString(nodes[route])
    if length > 0.0:
        cut = substring(line, nest_radius, geodesic - target_radius)
        polyline = np.asarray(cut.coords, dtype=float)
    else:
        # Overlapping discs: any point of the overlap along the path will do.
        mid = line.interpolate(0.5 * (nest_radius + geodesic - target_radius))
        polyline = np.repeat(np.asarray(mid.coords, dtype=float), 2, axis=0)
    return length, polyline
