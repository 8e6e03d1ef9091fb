"""Hierarchic social entropy (Balch 2000) of the foragers, Section V of Adams, Jarne Ornia & Mazo.

:func:`social_entropy` measures how much a set of 2-D positions accumulates
around a few places: it is evaluated exactly from a single-linkage table.
:func:`entropy_normaliser` gives the paper's practical "maximum" (the mean
entropy of uniformly random layouts) used to normalise it.

This module is pure numpy/scipy (with compiled merges) and knows nothing of the simulator.

References
----------
.. [1] D. Adams, D. Jarne Ornia, M. Mazo Jr., "A self-guided approach for navigation in a
   minimalistic foraging robotic swarm", Section V, "Performance Metrics".
.. [2] T. Balch, "Hierarchic social entropy: An information theoretic measure of robot group
   diversity", Autonomous Robots 8(3), 209-238, 2000.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy.cluster.hierarchy import linkage
from scipy.spatial import Delaunay, QhullError, cKDTree
from scipy.spatial.distance import pdist

from eventswarm.core.jit import kernel

__all__ = ["entropy_normaliser", "social_entropy"]


# ---------------------------------------------------------------------------------------------
# Hierarchic social entropy
# ---------------------------------------------------------------------------------------------


def _xlog2x(c: np.ndarray) -> np.ndarray:
    """Return ``c * log2(c)`` elementwise for cluster sizes ``c >= 1``.

    ``math.log2`` is the C library's on every host; numpy's ``log2`` takes a
    vectorised path on processors with AVX-512 that may round otherwise.
    """
    return c * np.fromiter(map(math.log2, c.tolist()), dtype=float, count=len(c))


def social_entropy(points: ArrayLike, h_min: float = 0.04) -> float:
    r"""Hierarchic social entropy of a set of points (Balch 2000), computed exactly.

    Points closer than (or exactly at) distance ``h`` are linked, and the clusters
    :math:`\mathcal{C}(h)` at level ``h`` are the connected components of that graph, i.e.
    the single-linkage clusters at linkage distance ``h``.  With :math:`p_i = |c_i| / N`,

    .. math::

        H(h) = -\sum_{c_i \in \mathcal{C}(h)} p_i \log_2 p_i,
        \qquad
        S = \int_{h_\min}^{\infty} H(h)\, \mathrm{d}h,

    as in the "Performance Metrics" subsection of Section V of the paper [1]_, after
    Balch [2]_.  The paper takes :math:`h_\min = \delta_0 = 4` cm, the robot diameter, so
    that robots packed as closely as possible have zero entropy.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Positions (m).  Any number of columns is accepted; the metric is Euclidean.
    h_min : float, default 0.04
        Lower limit of the integral (m), ``>= 0``.

    Returns
    -------
    float
        ``S`` in metre·bit; ``0.0`` when ``n <= 1``.  The raw value depends on the arena
        scale and on ``n``; see :func:`entropy_normaliser`.

    Raises
    ------
    ValueError
        If ``points`` is not a finite 2-D array or ``h_min`` is negative or not finite.

    Notes
    -----
    ``H`` is piecewise constant between consecutive single-linkage merge heights
    :math:`d_0 \le d_1 \le \dots \le d_{n-2}`, so the integral is a finite sum and no
    numerical quadrature is needed.  Writing
    :math:`H = \log_2 N - \frac{1}{N}\sum_i |c_i| \log_2 |c_i|`, a merge of clusters of
    sizes ``a`` and ``b`` raises :math:`\sum_i |c_i| \log_2 |c_i|` by
    :math:`(a+b)\log_2(a+b) - a\log_2 a - b\log_2 b`; a cumulative sum over the linkage
    table gives ``H`` on every interval, and

    .. math::

        S = \sum_{k=0}^{n-2} H_{k-1}\,\bigl(e_k - e_{k-1}\bigr),
        \quad e_k = \max(d_k, h_\min),\ e_{-1} = h_\min,

    with :math:`H_{-1} = \log_2 N` (all singletons) and :math:`H = 0` after the last merge.

    The single-linkage merge heights are the edge lengths of a Euclidean minimum spanning
    tree: merging along its edges in increasing length (Kruskal) gives the same merges as
    scipy's single linkage. From 600 points on the tree's edges come from the pairs within a
    radius near the connectivity threshold of the points' density (a k-d tree), the clusters
    those pairs leave apart being joined by their shortest edges to one another
    (nearest-neighbour queries, Borůvka's rule), or, when those clusters are too many or too
    large, from the Delaunay triangulation, of which the tree of 2-D points is a subgraph.
    Points Delaunay cannot triangulate (all collinear, repeated points, other dimensions)
    fall back to scipy's single linkage, :math:`O(n^2)`.

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Performance Metrics".
    .. [2] T. Balch, "Hierarchic social entropy", Autonomous Robots 8(3), 2000.

    Examples
    --------
    >>> social_entropy([[0.0, 0.0], [1.0, 0.0]], h_min=0.0)  # 1 bit on [0, 1)
    1.0

    """
    return _social_entropy(points, h_min, _merges)


def _social_entropy(points: ArrayLike, h_min: float, merges: _Merger) -> float:
    """:func:`social_entropy` with the merges found by ``merges``."""
    h_min = float(h_min)
    if not math.isfinite(h_min) or h_min < 0.0:
        raise ValueError(f"h_min must be finite and >= 0, got {h_min}")
    x = np.asarray(points, dtype=float)
    if x.size == 0:
        return 0.0
    if x.ndim != 2:
        raise ValueError(f"points must have shape (n, 2), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("points must be finite")
    n = x.shape[0]
    if n <= 1:
        return 0.0

    heights, a, b = merges(x)
    gain = _xlog2x(a + b) - _xlog2x(a) - _xlog2x(b)  # increase of Σ c log2 c per merge
    log2n = math.log2(n)
    # H_{k-1}: entropy just before merge k (k = 0 .. n-2), i.e. on [d_{k-1}, d_k).
    h_before = log2n - np.concatenate([[0.0], np.cumsum(gain[:-1])]) / n
    np.maximum(h_before, 0.0, out=h_before)  # guard against -0.0 / rounding
    edges = np.maximum(heights, h_min)
    widths = np.diff(edges, prepend=h_min)
    # An exactly rounded sum, not np.dot: BLAS picks its kernel (and its order of
    # summation, FMA or not) by processor and thread count.
    return math.fsum((h_before * widths).tolist())


#: From this many points on, merges come from the Delaunay triangulation; below,
#: scipy's O(n²) single linkage is faster (both give the same merges).
_DELAUNAY_MIN = 600

#: Margin of the link radius of :func:`_threshold_merges` over the
#: connectivity threshold of uniform points, in units of the mean number of
#: points in a disc of that radius: each point of a uniform layout has about
#: (log n + 2) / 2 links, and the few clusters left apart are joined by
#: nearest-neighbour queries (the cheapest margin, measured in docs/performance.md).
_LINK_MARGIN = 2.0

_Merger = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _merges(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Single-linkage merges of the points ``x``: heights (non-decreasing) and the sizes of the two clusters merged.

    From :data:`_DELAUNAY_MIN` points on, Kruskal's algorithm over the edges
    of the Euclidean minimum spanning tree, found from the pairs within a
    radius (:func:`_threshold_merges`) or, when those would cost more, from
    the Delaunay triangulation; below, scipy's single linkage. All give the
    same merges.
    """
    if x.shape[1] == 2 and x.shape[0] >= _DELAUNAY_MIN:
        merges = _threshold_merges(x, _LINK_MARGIN)
        if merges is not None:
            return merges
    return _delaunay_merges(x)


def _delaunay_merges(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_merges` by Kruskal over the Delaunay edges (from :data:`_DELAUNAY_MIN` points on) or scipy's single linkage."""
    n = x.shape[0]
    if x.shape[1] == 2 and n >= _DELAUNAY_MIN:
        try:
            tri = Delaunay(x)
        except QhullError:
            tri = None
        # Repeated points are left out of the triangulation ("coplanar"): fall back.
        if tri is not None and len(tri.coplanar) == 0:
            s = tri.simplices
            pairs = np.concatenate((s[:, [0, 1]], s[:, [1, 2]], s[:, [0, 2]]))
            lo, hi = pairs.min(axis=1).astype(np.int64), pairs.max(axis=1).astype(np.int64)
            code = np.unique(lo * n + hi)
            pairs = np.column_stack((code // n, code % n))
            d = np.hypot(*(x[pairs[:, 0]] - x[pairs[:, 1]]).T)
            order = _by_length(d)
            merges = _kruskal(pairs[order], d[order], n)
            if merges[0].size == n - 1:
                return merges
    # Condensed distances make the input unambiguous (a square observation matrix would
    # otherwise look like a distance matrix to scipy).
    z = linkage(pdist(x), method="single")  # rows (i, j, height, size), heights non-decreasing
    sizes = np.concatenate([np.ones(n), z[:, 3]])  # size of every cluster id 0 .. 2n-2
    return z[:, 2], sizes[z[:, 0].astype(np.intp)], sizes[z[:, 1].astype(np.intp)]


def _by_length(d: np.ndarray) -> np.ndarray:
    """Return the order of the edge lengths ``d``, ties kept in their order (a stable argsort)."""
    # numpy's default sort is several times faster than its stable one
    # (vectorised) and gives the same order unless two lengths are equal.
    order = np.argsort(d)
    ds = d[order]
    if np.any(ds[1:] == ds[:-1]):
        order = np.argsort(d, kind="stable")
    return order


@kernel(warm=lambda: (np.array([[0, 1], [1, 2]], dtype=np.int64), np.array([1.0, 2.0]), 3))
def _kruskal(pairs: np.ndarray, d: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge along the edges ``pairs`` (sorted by length ``d``) with a union-find."""
    parent = np.arange(n)
    size = np.ones(n)
    heights = np.empty(n - 1)
    a = np.empty(n - 1)
    b = np.empty(n - 1)
    k = _kruskal_into(pairs, d, parent, size, heights, a, b, 0)
    return heights[:k], a[:k], b[:k]


def _warm_kruskal_into() -> tuple[object, ...]:
    pairs, d = np.array([[0, 1], [1, 2]], dtype=np.int64), np.array([1.0, 2.0])
    return pairs, d, np.arange(3), np.ones(3), np.empty(2), np.empty(2), np.empty(2), 0


@kernel(warm=_warm_kruskal_into)
def _kruskal_into(
    pairs: np.ndarray,
    d: np.ndarray,
    parent: np.ndarray,
    size: np.ndarray,
    heights: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    k: int,
) -> int:
    """Go on merging from the union-find ``parent``/``size`` along ``pairs`` (sorted by length ``d``).

    Merges are written from index ``k`` of ``heights``, ``a``, ``b`` (the
    sizes of the two clusters merged); returns the number of merges made so far.
    """
    n = parent.size
    for e in range(pairs.shape[0]):
        if k == n - 1:
            break
        ri, rj = pairs[e, 0], pairs[e, 1]
        while parent[ri] != ri:
            parent[ri] = parent[parent[ri]]
            ri = parent[ri]
        while parent[rj] != rj:
            parent[rj] = parent[parent[rj]]
            rj = parent[rj]
        if ri == rj:
            continue
        heights[k], a[k], b[k] = d[e], size[ri], size[rj]
        k += 1
        if size[ri] < size[rj]:
            ri, rj = rj, ri
        parent[rj] = ri
        size[ri] += size[rj]
    return k


@kernel(warm=lambda: (np.arange(3),))
def _roots(parent: np.ndarray) -> np.ndarray:
    """Return the root of every element of the union-find ``parent``."""
    out = np.empty(parent.size, dtype=np.int64)
    for i in range(parent.size):
        r = i
        while parent[r] != r:
            r = parent[r]
        out[i] = r
    return out


def _threshold_merges(
    x: np.ndarray, margin: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    r"""Single-linkage merges of ``x`` from the pairs within a radius, completed between the clusters left; None when that would cost more than the Delaunay edges.

    Kruskal over the pairs within r gives every merge up to height r (they
    come first in Kruskal's order over all pairs). The clusters still apart
    are joined by the remaining edges of the Euclidean minimum spanning
    tree, all longer than r: each round, every cluster other than the
    largest takes its shortest edge to another cluster (Borůvka; each such
    edge is in the tree), found by nearest-neighbour queries of its points,
    until one cluster is left; Kruskal then goes on along these edges. The
    radius is :math:`\sqrt{(\log n + 	ext{margin})\,A / (\pi n)}` for the
    area A of the bounding box: a little above the connectivity threshold
    of n uniform points (Penrose 1997).
    """
    n = x.shape[0]
    area = float(np.prod(x.max(axis=0) - x.min(axis=0)))
    if not area > 0.0:
        # Points on a line or all at one spot: no density to size the radius by.
        return None
    r = math.sqrt((math.log(n) + margin) * area / (math.pi * n))
    tree = cKDTree(x)
    pairs = tree.query_pairs(r, output_type="ndarray").astype(np.int64)
    d = np.hypot(*(x[pairs[:, 0]] - x[pairs[:, 1]]).T)
    order = _by_length(d)
    parent, size = np.arange(n), np.ones(n)
    heights, a, b = np.empty(n - 1), np.empty(n - 1), np.empty(n - 1)
    k = _kruskal_into(pairs[order], d[order], parent, size, heights, a, b, 0)
    if k < n - 1:
        extra = _bridges(x, tree, _roots(parent))
        if extra is None:
            return None
        d = np.hypot(*(x[extra[:, 0]] - x[extra[:, 1]]).T)
        order = _by_length(d)
        k = _kruskal_into(extra[order], d[order], parent, size, heights, a, b, k)
        if k < n - 1:
            return None
    return heights, a, b


#: The nearest-neighbour queries of :func:`_bridges` may return at most this
#: many neighbours in all; beyond, the Delaunay edges are cheaper.
_BRIDGE_BUDGET = 200_000


def _bridges(x: np.ndarray, tree: cKDTree, labels: np.ndarray) -> np.ndarray | None:
    """Edges of the Euclidean minimum spanning tree joining the clusters ``labels``, as rows (i, j), i < j; None if too costly."""
    found: list[np.ndarray] = []
    clusters = labels.size + 1
    while True:
        _, comp, counts = np.unique(labels, return_inverse=True, return_counts=True)
        if counts.size == 1:
            break
        if counts.size >= clusters:
            # Every round joins clusters; one that does not (non-finite
            # points) leaves the merges to the Delaunay edges.
            return None
        clusters = counts.size
        big = int(np.argmax(counts))
        outside = np.flatnonzero(comp != big)
        # Of its k nearest points, one at least is in another cluster when k
        # exceeds the size of the point's own cluster.
        k = int(counts[comp[outside]].max()) + 1
        if outside.size * k > _BRIDGE_BUDGET:
            return None
        _, idx = tree.query(x[outside], k=k)
        other = comp[idx] != comp[outside][:, None]
        first = np.argmax(other, axis=1)
        near = idx[np.arange(outside.size), first]
        length = np.hypot(*(x[outside] - x[near]).T)
        # The shortest edge of each cluster other than the largest.
        by = np.lexsort((length, comp[outside]))
        c = comp[outside][by]
        heads = by[np.concatenate(([True], c[1:] != c[:-1]))]
        i, j = outside[heads], near[heads]
        found.append(np.column_stack((np.minimum(i, j), np.maximum(i, j))))
        # Join the clusters along these edges.
        sub = np.arange(counts.size)
        for p, q in zip(comp[i].tolist(), comp[j].tolist(), strict=True):
            while sub[p] != p:
                p = sub[p]
            while sub[q] != q:
                q = sub[q]
            if p != q:
                sub[max(p, q)] = min(p, q)
        for g in range(counts.size):
            h = g
            while sub[h] != h:
                h = sub[h]
            sub[g] = h
        labels = sub[comp]
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    return np.unique(np.concatenate(found), axis=0).astype(np.int64)


def entropy_normaliser(
    sampler: Callable[[int], np.ndarray],
    n: int,
    samples: int = 8,
    h_min: float = 0.04,
) -> float:
    r"""Practical "maximum" social entropy of ``n`` points, used to normalise it.

    The paper normalises the foragers' entropy "against a practical 'maximum' entropy
    computed by randomizing agents over the entire space" (Section V of [1]_).  This returns
    the mean of :func:`social_entropy` over ``samples`` independent layouts ``sampler(n)``.

    Parameters
    ----------
    sampler : callable
        ``sampler(n)`` returns an ``(n, 2)`` array of positions, typically uniform in the
        free space of the arena.  It owns its random state; pass a seeded generator for
        reproducibility.
    n : int
        Number of points per layout (the number of foragers being normalised).
    samples : int, default 8
        Number of layouts to average, ``>= 1``.
    h_min : float, default 0.04
        Lower integration limit passed to :func:`social_entropy` (m).

    Returns
    -------
    float
        Mean social entropy of the random layouts (metre·bit).

    Raises
    ------
    ValueError
        If ``samples < 1``, ``n < 0`` or the sampler returns the wrong number of points.

    Notes
    -----
    Complexity: ``samples`` calls of the sampler plus :math:`O(\text{samples}\cdot n \log n)`
    (the merges of :func:`social_entropy`).

    References
    ----------
    .. [1] Adams, Jarne Ornia & Mazo, Section V, "Results" (entropy figures).

    """
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    total = 0.0
    for _ in range(samples):
        pts = np.asarray(sampler(n), dtype=float)
        if n > 0 and (pts.ndim != 2 or pts.shape[0] != n):
            raise ValueError(f"sampler({n}) returned shape {pts.shape}, expected ({n}, 2)")
        total += _social_entropy(pts, h_min, _merges)
    return total / samples
