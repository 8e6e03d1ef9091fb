"""Robot states s_a ∈ {B, F₁, F₂} of the paper, as small integer codes.

The codes index arrays (weights ``ω[:, s - 1]`` for s ∈ {F₁, F₂}) and are the
values stored in trip logs and snapshots.
"""

from __future__ import annotations

__all__ = ["BEACON", "F1", "F2", "INACTIVE", "opposite"]

INACTIVE = -1  #: not released yet, or failed
BEACON = 0  #: B, a static beacon
F1 = 1  #: F₁, a forager looking for the target 𝒯
F2 = 2  #: F₂, a forager looking for the nest 𝒮


def opposite(s: int) -> int:
    """Return s̄, the opposite foraging state (F₁ ↔ F₂)."""
    return F2 if s == F1 else F1
