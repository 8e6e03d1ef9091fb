"""The run's state as the kernels take it, kept ready for the next kernel call.

:class:`StateView` is the one keeper of the compiled structure of a
:class:`~eventswarm.core.state.RunState` (:func:`~eventswarm.core.state.compiled`)
and of what every kernel call needs in it: numbers left in each random pool,
free reception and link rows, the range-query grid of the current motion
step. When one of those arrays must be replaced (grown, or a new grid), the
new array goes into the state and the structure is built again; every holder
of the state sees the change. The environment of a run creates it; the
motion, the medium and the robots' compiled cycle are handed it.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from eventswarm.core.state import PF, PI, POOLS, QF_COLUMNS, QI, QI_COLUMNS, RunState, compiled
from eventswarm.core.streams import Pools

# Plain ints: numpy indexes with an IntEnum member about three times slower
# than with an int, and ready() runs at every motion step.
_RECEPTIONS, _LOG_LINKS, _LINKS_USED = int(PI.RECEPTIONS), int(PI.LOG_LINKS), int(PI.LINKS_USED)
_RANGE = int(PF.RANGE)

__all__ = ["GridSource", "StateView"]


class GridSource(Protocol):
    """Where the range-query grid comes from (the motion): a version that changes when a body moves."""

    version: int

    def grid(self, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Return the cell grid for queries of radius ``r``, or None when a scan is cheaper."""


class StateView:
    """The run's state and the structure the kernels take, kept ready.

    Parameters
    ----------
    state : RunState
        The run's arrays.

    Attributes
    ----------
    state : RunState
        The run's arrays.
    compiled : object
        The same arrays as the kernels take them; current after :meth:`ready`.
    pools : Pools
        The pre-drawn random pools (``state.rand``), which the medium and the
        environment attach their generators to.
    """

    def __init__(self, state: RunState) -> None:
        self.state = state
        self.pools = Pools(state.rand, state.pi[PI.POOL_AT : PI.POOL_AT + POOLS])
        self.compiled: Any = None
        self._grid: GridSource | None = None
        #: The grid source's version the state's range-query grid is from.
        self.grid_version = -1

    def track(self, source: GridSource) -> None:
        """Take the range-query grid from ``source`` (the motion) from now on."""
        self._grid = source
        self.grid_version = -1

    def changed(self) -> None:
        """Say that arrays of the state were replaced: the next :meth:`ready` builds the compiled structure again."""
        self.compiled = None

    def ready(self) -> Any:
        """Bring the state up to date for a kernel call; return it as kernels take it.

        Tops up every pool short of numbers for one event, grows the
        reception and link rows when one event could run out of them, takes
        the grid of the current motion step; rebuilds the compiled structure
        when an array was replaced.
        """
        s = self.state
        need = s.role.shape[0] + 2
        if self.pools.low(need):
            self.pools.top_up(need)
        replaced = self.compiled is None
        rows = s.qf.shape[0]
        used = int(s.pi[_RECEPTIONS])
        if rows - used < need:
            self._grow_receptions(max(2 * rows, used + 2 * need))
            replaced = True
        if s.pi[_LOG_LINKS] and s.links.shape[0] - s.pi[_LINKS_USED] < used + need:
            links = np.zeros((2 * s.links.shape[0] + used + 4 * need, 4))
            links[: s.links.shape[0]] = s.links
            s.links = links
            replaced = True
        source = self._grid
        if source is not None and source.version != self.grid_version:
            self.grid_version = source.version
            grid = source.grid(float(s.pf[_RANGE]))
            if grid is not None:
                s.grid_start, s.grid_order, s.grid_frame = grid
                replaced = True
        if replaced:
            # The kernels' structure holds the arrays themselves: build it
            # again when one of them was replaced.
            self.compiled = compiled(s)
        return self.compiled

    def _grow_receptions(self, rows: int) -> None:
        s = self.state
        old = s.qf.shape[0]
        qf = np.zeros((rows, QF_COLUMNS))
        qi = np.zeros((rows, QI_COLUMNS), dtype=np.int64)
        qf[:old], qi[:old] = s.qf, s.qi
        # The new rows head the free list.
        qi[old:, QI.NEXT] = np.arange(old + 1, rows + 1)
        qi[-1, QI.NEXT] = s.pi[PI.FREE]
        s.pi[PI.FREE] = old
        s.qf, s.qi = qf, qi
