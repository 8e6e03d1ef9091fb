"""The two packet kinds of the swarm's protocol and their sizes.

A beacon broadcasts (ω^{F₁}, ω^{F₂}, u^{F₁}, u^{F₂}): six scalars. A forager
broadcasts (s, Δ^s, ṽ): its state, its reward and its velocity signal, four
scalars. The kinds index the arrays of the run (airtime per kind, the kind a
robot reads) and are what the compiled cycle writes into a packet.
"""

from __future__ import annotations

from eventswarm.core.jit import jitable

__all__ = ["KIND_BEACON", "KIND_FORAGER", "SCALARS", "scalars"]

KIND_BEACON = 0
KIND_FORAGER = 1
#: Scalars in the payload of each kind, indexed by kind.
SCALARS = (6, 4)


@jitable
def scalars(kind: int) -> int:
    """Return how many scalars a packet of ``kind`` carries (Python and kernels alike)."""
    return SCALARS[kind]
