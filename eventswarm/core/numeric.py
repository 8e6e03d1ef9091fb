"""Arithmetic that rounds the same in Python and in compiled kernels."""

from __future__ import annotations

import math

from eventswarm.core.jit import jitable

__all__ = ["SLACK", "hypot"]

#: The slack of a comparison that rounding could tip: two instants (or lengths)
#: closer than this are taken as one. In ``sync`` mode a packet sent at the very
#: instant of a cycle belongs to the next cycle, and the cycle before is at
#: exactly t − τ, whatever the rounding of the clocks' sums.
SLACK = 1e-9


@jitable
def hypot(x: float, y: float) -> float:
    """Return √(x² + y²), rounded the same in Python and in compiled code.

    ``math.hypot`` is CPython's own algorithm in Python and the C library's in
    numba; the two differ in the last bit now and then, and one bit of a
    heading is enough for two runs to part. ``sqrt`` is correctly rounded in
    both. The kernels work on lengths far from overflow and underflow.
    """
    return math.sqrt(x * x + y * y)
