"""Trip metrics of Section V ("Performance Metrics") of Adams, Jarne Ornia & Mazo.

**Navigation delay** (Ducatelle et al. 2011) is the average time an agent needs to travel
back and forth between the nest 𝒮 and the target 𝒯, over the horizon [t_conv, T].
:func:`t_conv`, :func:`round_trips` and :func:`forager_time` extract the ingredients from
a *trip log*; :func:`navigation_delay` combines them into the two ratio-of-sums delays
used by default, :func:`paper_navigation_delay` evaluates the paper's per-agent
formula literally, and :func:`per_agent_navigation_delay` averages it over the agents that
made a round trip. :func:`forager_stints` finds when each robot foraged.
:func:`window_rates` and :func:`rate_summary` give the trip rate in windows ending at T (its
last value against its peak shows a swarm that lost its path), and :func:`stalled_foragers`
counts the foragers without an arrival for a while.

A trip log is four equal-length 1-D arrays describing state switches, in time order:
``times`` (s), ``robots`` (integer robot ids), ``from_states`` and ``to_states`` (codes of
:mod:`eventswarm.model.states`).  A *forager switch* is F₁ → F₂ (the forager reached 𝒯) or
F₂ → F₁ (it reached 𝒮); a round trip 𝒮 → 𝒯 → 𝒮 consists of two forager switches.

This module is pure numpy and knows nothing of the simulator.

References
----------
.. [1] D. Adams, D. Jarne Ornia, M. Mazo Jr., "A self-guided approach for navigation in a
   minimalistic foraging robotic swarm", Section V, "Performance Metrics".
.. [2] F. Ducatelle, G. A. Di Caro, C. Pinciroli, F. Mondada, L. M. Gambardella,
   "Communication assisted navigation in robotic swarms: self-organization and cooperation",
   IEEE/RSJ IROS 2011.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from eventswarm.model.states import BEACON, F1, F2

__all__ = [
    "forager_stints",
    "rate_summary",
    "stalled_foragers",
    "window_rates",
    "forager_time",
    "navigation_delay",
    "paper_navigation_delay",
    "per_agent_navigation_delay",
    "round_trips",
    "t_conv",
]


# ---------------------------------------------------------------------------------------------
# Trip-log metrics
# ---------------------------------------------------------------------------------------------


def _log_arrays(*arrays: ArrayLike) -> list[np.ndarray]:
    """Convert trip-log columns to 1-D arrays and check that their lengths agree."""
    out = [np.asarray(a).reshape(-1) for a in arrays]
    lengths = {len(a) for a in out}
    if len(lengths) > 1:
        raise ValueError(f"trip-log arrays must have equal lengths, got {sorted(lengths)}")
    return out


def _forager_switch(from_states: np.ndarray, to_states: np.ndarray) -> np.ndarray:
    """Boolean mask of forager switches F₁ → F₂ or F₂ → F₁."""
    return ((from_states == F1) & (to_states == F2)) | ((from_states == F2) & (to_states == F1))


def t_conv(
    times: ArrayLike,
    robots: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
) -> float | None:
    r"""Convergence time: the first time any agent completes a full round trip 𝒮 → 𝒯 → 𝒮.

    The paper defines t_conv, "to get a conservative value", as "the first time step when
    an agent completes the first full foraging trip back and forth" (Section V of [1]_).  An
    agent completes it at its first F₂ → F₁ switch (reaching 𝒮) that comes after an F₁ → F₂
    switch (reaching 𝒯) of the same agent; t_conv is the minimum of these times over agents.
    An F₂ → F₁ switch with no earlier F₁ → F₂ of the same agent does not count.

    Parameters
    ----------
    times : array_like of float, shape (m,)
        Switch times, non-decreasing.
    robots : array_like of int, shape (m,)
        Robot id of each switch.
    from_states, to_states : array_like of int, shape (m,)
        Old and new state codes (:mod:`eventswarm.model.states`).

    Returns
    -------
    float or None
        t_conv, or ``None`` if no agent has completed a round trip.

    Raises
    ------
    ValueError
        If the arrays differ in length or ``times`` is not non-decreasing.

    Notes
    -----
    "Comes after" is taken in log order, so a same-time pair is ordered as logged.  Since
    the log is time-ordered, the minimum over agents equals the earliest F₂ → F₁ switch of
    any agent that follows that agent's first F₁ → F₂ switch.

    Complexity: :math:`O(m \log m)` time (one ``np.unique`` and one ``searchsorted``),
    :math:`O(m)` memory, vectorised.

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Results".

    """
    t, r, fs, ts = _log_arrays(times, robots, from_states, to_states)
    if t.size == 0:
        return None
    t = t.astype(float)
    if np.any(np.diff(t) < 0):
        raise ValueError("times must be non-decreasing")
    up = np.flatnonzero((fs == F1) & (ts == F2))  # reached 𝒯
    down = np.flatnonzero((fs == F2) & (ts == F1))  # reached 𝒮
    if up.size == 0 or down.size == 0:
        return None
    ids_up, first = np.unique(r[up], return_index=True)  # first occurrence per robot
    first_up = up[first]
    r_down = r[down]
    pos = np.searchsorted(ids_up, r_down)
    pos_c = np.minimum(pos, ids_up.size - 1)
    valid = (ids_up[pos_c] == r_down) & (down > first_up[pos_c])
    if not np.any(valid):
        return None
    return float(t[down[valid]].min())


def round_trips(
    times: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
    t0: float,
    t1: float,
) -> float:
    """Count the round trips of the whole swarm completed in the window ``[t0, t1]``.

    Counts the forager switches (F₁ → F₂ or F₂ → F₁) with ``t0 <= time <= t1`` and halves
    the count, since a round trip 𝒮 → 𝒯 → 𝒮 is two switches (Section V of [1]_, after
    Ducatelle et al. [2]_).  The result may be a half-integer.

    Parameters
    ----------
    times : array_like of float, shape (m,)
        Switch times.
    from_states, to_states : array_like of int, shape (m,)
        Old and new state codes.
    t0, t1 : float
        Window, both ends inclusive.

    Returns
    -------
    float
        Number of switches in the window divided by 2.

    Notes
    -----
    Complexity: :math:`O(m)` time and memory.

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Performance Metrics".
    .. [2] Ducatelle et al., IROS 2011.

    """
    t, fs, ts = _log_arrays(times, from_states, to_states)
    t = t.astype(float)
    mask = _forager_switch(fs, ts) & (t >= t0) & (t <= t1)
    return float(np.count_nonzero(mask)) / 2.0


def forager_time(
    release_times: ArrayLike,
    beacon_times: ArrayLike,
    t0: float,
    t1: float,
) -> float:
    r"""Total time spent as a forager inside ``[t0, t1]``, summed over robots.

    Robot ``i`` is a forager (F₁ or F₂) on ``[release_times[i], beacon_times[i])``: from its
    release until it becomes a beacon.  This is the denominator-side time of the paper's
    "foragers only" navigation delay (blue curve, Section V of [1]_).

    Parameters
    ----------
    release_times : array_like of float, shape (n,)
        Release time per robot; ``inf`` if never released.
    beacon_times : array_like of float, shape (n,)
        Time the robot became a beacon; ``inf`` if never.  Robots that start as beacons have
        ``beacon_time == release_time`` and contribute nothing.  A robot that stops foraging
        for another reason (e.g. failure) can pass that time instead.
    t0, t1 : float
        Finite window, ``t0 <= t1``.

    Returns
    -------
    float
        :math:`\sum_i |[r_i, b_i) \cap [t_0, t_1]|` in seconds (robot·s).

    Raises
    ------
    ValueError
        If lengths differ, the window is not finite and ordered, or some
        ``beacon_time < release_time``.

    Notes
    -----
    Complexity: :math:`O(n)` time and memory, vectorised.

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Results".

    """
    rel, bea = (a.astype(float) for a in _log_arrays(release_times, beacon_times))
    t0, t1 = float(t0), float(t1)
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0:
        raise ValueError(f"window must be finite with t0 <= t1, got [{t0}, {t1}]")
    if np.any(np.isnan(rel)) or np.any(np.isnan(bea)):
        raise ValueError("release and beacon times must not be NaN")
    if np.any(bea < rel):
        raise ValueError("beacon_times must be >= release_times")
    start = np.maximum(rel, t0)  # may be inf (never released)
    end = np.minimum(bea, t1)  # finite
    return float(np.clip(end - start, 0.0, None).sum())


def navigation_delay(
    n: int,
    t_conv: float | None,
    horizon: float,
    trips: float,
    forager_time: float,
) -> dict[str, float | None]:
    r"""Navigation delay of the swarm over ``[t_conv, T]``, as ratios of sums.

    The paper (Section V of [1]_, after Ducatelle et al. [2]_) defines

    .. math::

        d(t_0, T) = \frac{1}{|\mathcal{A}|}\sum_{i\in\mathcal{A}}
        \frac{T - t_0}{\#\mathrm{trips}_i},

    the mean over agents of each agent's time per round trip.  Taken literally this is
    infinite as soon as one agent never completes a trip, which always happens for the
    beacons (see :func:`paper_navigation_delay`).  The default versions here therefore
    replace the mean of per-agent ratios by a ratio of sums (a harmonic-style mean):

    * ``"all"`` = :math:`N (T - t_\mathrm{conv}) / \sum_i \#\mathrm{trips}_i`: every one of
      the ``N`` agents is counted for the whole horizon, beacons being agents that make no
      trips (the paper's yellow curve, "all agents 𝒜").
    * ``"foragers"`` = (time spent foraging in the horizon) / :math:`\sum_i
      \#\mathrm{trips}_i`: only forager time counts (the paper's blue curve, "only forager
      agents 𝒜^s").

    Both equal the paper's formula when all agents make the same number of trips.

    Parameters
    ----------
    n : int
        Swarm size N = |𝒜|.
    t_conv : float or None
        Start of the horizon, normally :func:`t_conv` of the run.
    horizon : float
        End of the horizon T (s), ``>= t_conv``.
    trips : float
        Round trips of the swarm in ``[t_conv, T]``, from :func:`round_trips`.
    forager_time : float
        Forager time in ``[t_conv, T]``, from :func:`forager_time` (robot·s).

    Returns
    -------
    dict
        ``{"all": float | None, "foragers": float | None}`` in seconds per round trip; both
        ``None`` when ``t_conv`` is ``None`` or ``trips == 0``.

    Raises
    ------
    ValueError
        If ``horizon < t_conv`` or ``trips < 0``.

    Notes
    -----
    Typical use::

        tc = t_conv(times, robots, from_states, to_states)
        if tc is not None:
            k = round_trips(times, from_states, to_states, tc, T)
            ft = forager_time(release, beacon, tc, T)
        d = navigation_delay(N, tc, T, k, ft)

    Complexity: :math:`O(1)`.

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Performance Metrics" and "Results".
    .. [2] Ducatelle et al., IROS 2011.

    """
    if t_conv is None or trips == 0:
        return {"all": None, "foragers": None}
    if trips < 0:
        raise ValueError(f"trips must be >= 0, got {trips}")
    if horizon < t_conv:
        raise ValueError(f"horizon {horizon} is before t_conv {t_conv}")
    return {
        "all": n * (horizon - t_conv) / trips,
        "foragers": forager_time / trips,
    }


def _trips_per_agent(
    times: ArrayLike,
    robots: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
    n: int,
    t0: float,
    horizon: float,
) -> np.ndarray:
    """Round trips of each agent ``0 .. n-1`` in ``[t0, horizon]``: its forager switches / 2."""
    t, r, fs, ts = _log_arrays(times, robots, from_states, to_states)
    if horizon < t0:
        raise ValueError(f"horizon {horizon} is before t0 {t0}")
    t = t.astype(float)
    r = r.astype(np.intp)
    if r.size and (r.min() < 0 or r.max() >= n):
        raise ValueError(f"robot ids must lie in 0 .. {n - 1}")
    mask = _forager_switch(fs, ts) & (t >= t0) & (t <= horizon)
    return np.bincount(r[mask], minlength=n) / 2.0


def paper_navigation_delay(
    times: ArrayLike,
    robots: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
    n: int,
    t0: float,
    horizon: float,
) -> float | None:
    r"""Navigation delay by the paper's per-agent formula, evaluated literally.

    .. math::

        d(t_0, T) = \frac{1}{|\mathcal{A}|}\sum_{i\in\mathcal{A}}
        \frac{T - t_0}{\#\mathrm{trips}_i},

    (Section V of [1]_), with :math:`\#\mathrm{trips}_i` the forager switches of agent
    ``i`` in ``[t0, T]`` (inclusive) divided by 2.  An agent with no trips makes the sum
    infinite; this is always the case for beacons, which is why :func:`navigation_delay`'s
    ratio-of-sums versions are the default, and :func:`per_agent_navigation_delay` averages
    over the agents that made a trip.

    Parameters
    ----------
    times : array_like of float, shape (m,)
        Switch times.
    robots : array_like of int, shape (m,)
        Robot id of each switch, in ``0 .. n-1``.
    from_states, to_states : array_like of int, shape (m,)
        Old and new state codes.
    n : int
        Swarm size |𝒜|; agents ``0 .. n-1`` are averaged, including those absent from the
        log.
    t0, horizon : float
        Horizon ``[t0, T]``, ``t0 <= T``; ``t0`` may be a :func:`t_conv` result.

    Returns
    -------
    float or None
        ``d`` in seconds; ``math.inf`` if any of the ``n`` agents has no forager switch in
        the horizon; ``None`` if ``n == 0``.

    Raises
    ------
    ValueError
        If lengths differ, ``horizon < t0`` or a robot id is outside ``0 .. n-1``.

    Notes
    -----
    Complexity: :math:`O(m + n)` time and memory (one ``bincount``).

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Performance Metrics".

    """
    if n <= 0:
        return None
    trips = _trips_per_agent(times, robots, from_states, to_states, n, t0, horizon)
    if np.any(trips == 0):
        return math.inf
    return float(np.mean((horizon - t0) / trips))


def per_agent_navigation_delay(
    times: ArrayLike,
    robots: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
    n: int,
    t0: float,
    horizon: float,
) -> tuple[float | None, int]:
    r"""Return the paper's per-agent navigation delay over the agents with a round trip.

    .. math::

        d_\mathrm{agent}(t_0, T) = \frac{1}{|\mathcal{A}_1|}\sum_{i\in\mathcal{A}_1}
        \frac{T - t_0}{\#\mathrm{trips}_i},
        \qquad \mathcal{A}_1 = \{i : \#\mathrm{trips}_i \ge 1\},

    with :math:`\#\mathrm{trips}_i` as in :func:`paper_navigation_delay`. It is the mean of
    per-agent ratios, so it lies at or above the harmonic-style ratio of sums of
    :func:`navigation_delay` over the same agents.

    Parameters
    ----------
    times, robots, from_states, to_states : array_like, shape (m,)
        The trip log.
    n : int
        Swarm size; robot ids lie in ``0 .. n-1``.
    t0, horizon : float
        Horizon ``[t0, T]``.

    Returns
    -------
    (float or None, int)
        The delay in seconds (``None`` if no agent made a full round trip) and
        :math:`|\mathcal{A}_1|`, the number of agents it averages.

    Raises
    ------
    ValueError
        As :func:`paper_navigation_delay`.
    """
    if n <= 0:
        return None, 0
    trips = _trips_per_agent(times, robots, from_states, to_states, n, t0, horizon)
    made = trips[trips >= 1.0]
    if made.size == 0:
        return None, 0
    return float(np.mean((horizon - t0) / made)), int(made.size)


def forager_stints(
    times: ArrayLike, robots: ArrayLike, from_states: ArrayLike, to_states: ArrayLike, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return when each robot foraged: the starts and ends of its stints as a forager.

    A stint runs from a robot's release (or its retirement as a beacon)
    until it becomes a beacon or stops (``inf``: still foraging at the end
    of the log). The first stint of each robot is at its index: a robot
    released as a beacon has one of zero length at its release, one never
    released runs from ``inf`` to ``inf``; the later stints, of retired
    beacons, follow in the order they began.

    Parameters
    ----------
    times, robots, from_states, to_states : array_like
        The trip log (releases included, from ``INACTIVE``).
    n : int
        Number of robots.

    Returns
    -------
    starts, ends : numpy.ndarray
        Shape (n + k,) for k later stints.
    """
    t_, r_, a_, b_ = _log_arrays(times, robots, from_states, to_states)
    release = np.full(n, math.inf)
    beacon_at = np.full(n, math.inf)
    later: list[list[float]] = []
    open_stint: dict[int, list[float]] = {}
    for t, i, old, new in zip(t_.tolist(), r_.tolist(), a_.tolist(), b_.tolist(), strict=True):
        if old < 0:
            release[i] = t
        if (old in (F1, F2) and new not in (F1, F2)) or (old < 0 and new == BEACON):
            if i in open_stint:
                open_stint.pop(i)[1] = t
            elif beacon_at[i] == math.inf:
                beacon_at[i] = t
        elif old == BEACON and new in (F1, F2):
            open_stint[i] = [t, math.inf]
            later.append(open_stint[i])
    starts = np.concatenate([release, [a for a, _ in later]])
    ends = np.concatenate([beacon_at, [b for _, b in later]])
    return starts, ends


def window_rates(
    times: ArrayLike, from_states: ArrayLike, to_states: ArrayLike, horizon: float, window: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return the swarm's trip rate in consecutive windows of length ``window`` that end at T.

    The windows are (T − kW, T − (k − 1)W] for k = K, …, 1, with K = ⌊T/W⌋ (at
    least 1; the first window starts at 0 when T < W). The rate in (a, b] is
    half the forager switches with a < t ≤ b (the round trips completed in it)
    divided by b − a, the rule of :mod:`eventswarm.metrics.recovery`. The
    windows are aligned on T so that the last one is always whole; a remainder
    T − KW at the start of the run is left out.

    Parameters
    ----------
    times, from_states, to_states : array_like, shape (m,)
        The trip log (releases and beacon switches are ignored).
    horizon : float
        T [s], > 0.
    window : float
        W [s], > 0.

    Returns
    -------
    ends, rates : numpy.ndarray
        The end of each window [s] and its rate [round trips per second], in
        time order.
    """
    t, fs, ts = _log_arrays(times, from_states, to_states)
    if not (horizon > 0 and window > 0):
        raise ValueError(f"horizon and window must be > 0, got {horizon} and {window}")
    legs = t.astype(float)[_forager_switch(fs, ts)]
    count = max(1, math.floor(horizon / window + 1e-9))
    ends = horizon - window * np.arange(count - 1, -1, -1)
    starts = np.maximum(ends - window, 0.0)
    legs = np.sort(legs)
    done = np.searchsorted(legs, ends, side="right") - np.searchsorted(legs, starts, side="right")
    return ends, done / 2.0 / (ends - starts)


def rate_summary(
    times: ArrayLike, from_states: ArrayLike, to_states: ArrayLike, horizon: float, window: float
) -> tuple[float, float]:
    """Return the trip rate of the last window and the largest of the windows (:func:`window_rates`).

    Both in round trips per second; a run whose final rate is far below its
    peak has lost its path.
    """
    _, rates = window_rates(times, from_states, to_states, horizon, window)
    return float(rates[-1]), float(rates.max())


def stalled_foragers(
    times: ArrayLike,
    robots: ArrayLike,
    from_states: ArrayLike,
    to_states: ArrayLike,
    horizon: float,
    window: float,
) -> int:
    """Count the foragers at T without a leg end (arrival in 𝒮 or 𝒯) in the last ``window`` seconds.

    A robot is a forager at T if its last entry in the log switched it to F₁
    or F₂. That entry is its last leg end, or, if it has made none since it
    last began to forage, its release or its retirement as a beacon. It is
    stalled if that entry is older than T − ``window`` (strictly).

    Parameters
    ----------
    times, robots, from_states, to_states : array_like, shape (m,)
        The trip log, time-ordered, releases included.
    horizon : float
        T [s].
    window : float
        W [s].

    Returns
    -------
    int
    """
    t, r, _, ts = _log_arrays(times, robots, from_states, to_states)
    if r.size == 0:
        return 0
    r = r.astype(np.intp)
    # The last entry of each robot: the log is in time order, so the last index per robot.
    order = np.arange(r.size)
    last = np.full(int(r.max()) + 1, -1, dtype=np.intp)
    np.maximum.at(last, r, order)
    last = last[last >= 0]
    foraging = (ts[last] == F1) | (ts[last] == F2)
    return int(np.count_nonzero(foraging & (t[last].astype(float) < horizon - window)))
