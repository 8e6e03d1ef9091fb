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

import numpy as np

__all__ = ["BufferedStream", "Streams"]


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
