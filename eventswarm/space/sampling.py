"""Rejection sampling in vectorised rounds: how the arena draws free points.

:meth:`Arena.sample_free <eventswarm.space.arena.Arena.sample_free>` and
:meth:`Arena.sample_disc <eventswarm.space.arena.Arena.sample_disc>` propose
points in batches sized by the expected acceptance rate and keep those that
are accepted, so that a round usually suffices and the draws of a stream do
not depend on how the batches fall.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["proposals", "rejection_sample"]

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
