"""Named, independent random streams for one run.

Every run has one root :class:`numpy.random.SeedSequence`. Each feature draws
from its own child stream, identified by name (``"radio"``, ``"noise"``,
``"policy"``, ``"clock"``, ``"placement"`` …) rather than by the order in which
streams are created, so
switching one feature on never shifts the draws of another. The global
``numpy.random`` and ``random`` states are never used.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np

__all__ = ["BufferedStream", "PoolStream", "Pools", "Streams"]


class BufferedStream:
    """A generator that hands out scalar draws from pre-drawn batches.

    A scalar numpy draw costs about a microsecond, a vectorised one a few
    nanoseconds per value; robots draw one or two scalars per cycle, so the
    draws are made in blocks. The sequence of values is a pure function of the
    seed and of the order of the calls.

    Parameters
    ----------
    rng : numpy.random.Generator
        The generator the blocks are drawn from.
    block : int
        Values drawn per refill.
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self.rng = rng
        self._block = block
        self._u = rng.random(block).tolist()
        self._n = rng.standard_normal(block).tolist()

    def uniform(self) -> float:
        """Return a draw from U[0, 1)."""
        if not self._u:
            self._u = self.rng.random(self._block).tolist()
        return self._u.pop()

    def normal(self) -> float:
        """Return a draw from N(0, 1)."""
        if not self._n:
            self._n = self.rng.standard_normal(self._block).tolist()
        return self._n.pop()


class Streams:
    """The random streams of one run, derived from a seed.

    Parameters
    ----------
    seed : int
        The run's seed; ``SeedSequence(seed)`` is the root.

    Notes
    -----
    The stream called ``name`` is seeded by
    ``SeedSequence(seed, spawn_key=(crc32(name),))``: a pure function of the
    seed and the name.
    """

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self.root = np.random.SeedSequence(self.seed)
        self._generators: dict[str, np.random.Generator] = {}

    @property
    def entropy(self) -> int:
        """Entropy of the root seed sequence (recorded in every result)."""
        return int(self.root.entropy)  # type: ignore[arg-type]

    def generator(self, name: str) -> np.random.Generator:
        """Return the generator of stream ``name`` (created on first use)."""
        if name not in self._generators:
            key = zlib.crc32(name.encode("utf-8"))
            seq = np.random.SeedSequence(self.seed, spawn_key=(key,))
            self._generators[name] = np.random.default_rng(seq)
        return self._generators[name]

    def buffered(self, name: str, block: int = 4096) -> BufferedStream:
        """Return a :class:`BufferedStream` on stream ``name``."""
        return BufferedStream(self.generator(name), block)


class Pools:
    """Pre-drawn random numbers that the compiled robot event reads (the rows of ``RunState.rand``).

    Pool ``k`` is read forward from ``pi[POOL_AT + k]``; :meth:`top_up` moves
    what is left to the front and draws the rest, so the numbers a pool hands
    out are, in order, those its generator draws: a pure function of the
    seed, whenever the top-ups happen.

    Parameters
    ----------
    rand : ndarray, shape (pools, width)
        The pools.
    at : ndarray of int64
        Read position of each pool (a view of the run's counters, ``RunState.pi``).
    """

    def __init__(self, rand: np.ndarray, at: np.ndarray) -> None:
        self.rand = rand
        self.at = at
        self._fill: dict[int, Callable[[int], np.ndarray]] = {}

    def attach(self, k: int, fill: Callable[[int], np.ndarray]) -> None:
        """Draw pool ``k`` from ``fill(size)`` from now on, and fill it."""
        self._fill[k] = fill
        self.at[k] = self.rand.shape[1]
        self.top_up(self.rand.shape[1])

    def low(self, need: int) -> bool:
        """Whether some pool has fewer than ``need`` numbers left."""
        return bool(self.rand.shape[1] - self.at.max(initial=0) < need)

    def top_up(self, need: int) -> None:
        """Refill every pool with fewer than ``need`` numbers left."""
        width = self.rand.shape[1]
        for k, fill in self._fill.items():
            at = int(self.at[k])
            if width - at < need:
                left = width - at
                self.rand[k, :left] = self.rand[k, at:]
                self.rand[k, left:] = fill(width - left)
                self.at[k] = 0

    def draw(self, k: int) -> float:
        """Hand out the next number of pool ``k`` (from Python)."""
        if self.at[k] >= self.rand.shape[1]:
            self.top_up(1)
        at = int(self.at[k])
        self.at[k] = at + 1
        return float(self.rand[k, at])


class PoolStream:
    """The uniform and normal draws of a policy, read from two pools (what Python laws draw from)."""

    def __init__(self, pools: Pools, uniform: int, normal: int) -> None:
        self._pools = pools
        self._u = uniform
        self._n = normal

    def uniform(self) -> float:
        """Return a draw from U[0, 1)."""
        return self._pools.draw(self._u)

    def normal(self) -> float:
        """Return a draw from N(0, 1)."""
        return self._pools.draw(self._n)
