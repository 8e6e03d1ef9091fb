r"""Where the beacons are at the end of a run: near the shortest path, and whether foragers still come by.

Where the beacons' weights are, against the fixed point of the linearised
weight update (:func:`weights_against_fixed_point`), and two measures of Section VI's aim ("beacons ... get closer to the optimal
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

from typing import Any

import numpy as np
from shapely import distance, points
from shapely.geometry import LineString

from eventswarm.model.equations import weight_fixed_point, weight_time_constant

__all__ = ["idle_share", "path_distance", "weights_against_fixed_point"]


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


def weights_against_fixed_point(
    weights: np.ndarray, rho: float, lam: float, r: float, tau: float
) -> dict[str, Any]:
    """Return the ``weights.*`` keys: the beacons' largest weight against ω* and the time constant.

    Parameters
    ----------
    weights : numpy.ndarray
        (ω^{F₁}, ω^{F₂}) of the beacons at T, shape (b, 2).
    rho, lam, r : float
        ρ, λ and r of the scenario.
    tau : float
        τ, the nominal cycle period [s]: one update per τ.

    Returns
    -------
    dict
        ``weights.fixed_point`` (ω* = r/(1 − λ),
        :func:`eventswarm.model.equations.weight_fixed_point`),
        ``weights.time_constant_s`` (τ/(ρ(1 − λ)) [s],
        :func:`~eventswarm.model.equations.weight_time_constant`) and
        ``weights.max_over_fixed_point`` (the largest ω^{F₁} or ω^{F₂} of a
        beacon over ω*; ``None`` without beacons or without a fixed point).
    """
    w_star = weight_fixed_point(r, lam)
    updates = weight_time_constant(rho, lam)
    top = float(np.max(weights)) if weights.size else None
    return {
        "weights.fixed_point": w_star,
        "weights.time_constant_s": None if updates is None else updates * tau,
        "weights.max_over_fixed_point": (None if top is None or not w_star else top / w_star),
    }
