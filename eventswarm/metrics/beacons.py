r"""Where the beacons are at the end of a run: near the shortest path, and whether foragers still come by.

Two measures of Section VI's aim ("beacons ... get closer to the optimal
path"; "large unvisited areas of the domain are covered less beacons"):

* the *path distance* of a beacon is its Euclidean distance to the shortest
  obstacle-avoiding path from the centre of 𝒮 to the centre of 𝒯 (the
  polyline of :meth:`eventswarm.space.arena.Arena.shortest_path`, extended
  at both ends to the centres it was cut from);
* a beacon is *idle* over a window [T − W, T) if at no motion step in the
  window a forager (F₁ or F₂) was within range δ of it while it was a
  beacon.

Everything here is a pure function of arrays; nothing knows of SimPy.
"""

from __future__ import annotations

import numpy as np
from shapely import distance, points
from shapely.geometry import LineString

__all__ = ["idle_share", "path_distance"]


def path_distance(
    beacons: np.ndarray, center_s: np.ndarray, polyline: np.ndarray, center_t: np.ndarray
) -> float | None:
    """Median distance [m] of the ``beacons`` (shape (b, 2)) to the shortest path c_𝒮 → c_𝒯.

    Parameters
    ----------
    beacons : numpy.ndarray
        Positions of the beacons, shape (b, 2).
    center_s, center_t : numpy.ndarray
        The centres of 𝒮 and 𝒯.
    polyline : numpy.ndarray
        The shortest path between the boundaries of 𝒮 and 𝒯, shape (k, 2),
        as :meth:`~eventswarm.space.arena.Arena.shortest_path` returns it.

    Returns
    -------
    float or None
        The median distance; None if there is no beacon.
    """
    if len(beacons) == 0:
        return None
    # The path leaves each disc radially: joining the centres gives the geodesic c_S → c_T.
    line = LineString(np.vstack([center_s, polyline, center_t]))
    return float(np.median(distance(points(np.asarray(beacons, dtype=float)), line)))


def idle_share(last_visit: np.ndarray, start: float) -> float | None:
    """Share of beacons idle since ``start``: those whose last visit by a forager came before it.

    Parameters
    ----------
    last_visit : numpy.ndarray
        For each beacon at T, the last time [s] a forager was within δ of it
        while it was a beacon (−∞: never).
    start : float
        T − W, the start of the window [s].

    Returns
    -------
    float or None
        The share in [0, 1]; None if there is no beacon.
    """
    if len(last_visit) == 0:
        return None
    return float(np.mean(np.asarray(last_visit) < start))
