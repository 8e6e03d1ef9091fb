"""Compiled per-packet work of the radio medium.

:func:`sort_sealed` handles the receivers of a packet on a channel where
every reception succeeds and nothing later can change that (see
:class:`eventswarm.medium.Medium`): it picks the receivers that will read the
packet and counts the others as delivered at once, in one pass.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

__all__ = ["sort_sealed"]

#: Same as ``eventswarm.medium._EPS``: how close to a cycle a reception may end
#: and still belong to it.
EPS = 1e-9


def _warm() -> tuple[object, ...]:
    n = 3
    return (
        np.arange(n, dtype=np.int64),
        0,
        1.0,
        np.zeros(n, dtype=np.int64),
        np.zeros(n),
        np.zeros(n, dtype=np.bool_),
        np.zeros(n, dtype=np.int64),
    )


@kernel(warm=_warm)
def sort_sealed(
    receivers: np.ndarray,
    kind: int,
    end: float,
    wants: np.ndarray,
    next_cycle: np.ndarray,
    keep_all: np.ndarray,
    unread: np.ndarray,
) -> np.ndarray:
    """Return the positions in ``receivers`` of those that will read the packet; count the others.

    A receiver reads the packet if it reads packets of ``kind``, or if its role
    may change (``keep_all``) before the reception ends (its next cycle comes
    first). Each other receiver has its ``unread`` count raised by one: its
    reception is settled as delivered.
    """
    out = np.empty(receivers.size, dtype=np.int64)
    m = 0
    for k in range(receivers.size):
        j = receivers[k]
        if wants[j] == kind or (keep_all[j] and next_cycle[j] <= end + EPS):
            out[m] = k
            m += 1
        else:
            unread[j] += 1
    return out[:m]
