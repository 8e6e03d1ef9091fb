"""Graphs of a run, built with networkx from recorded results.

:func:`communication_graph` turns the per-link table of a run
(``run.log_links = true``) into the directed communication graph of a time
window: who heard whom. The beacon graph of a run is :mod:`eventswarm.graph.build`.
"""

from __future__ import annotations

import networkx as nx
import pandas as pd

__all__ = ["communication_graph"]


def communication_graph(
    links: pd.DataFrame, t0: float = 0.0, t1: float = float("inf"), cause: str | None = "delivered"
) -> nx.DiGraph:
    """Directed graph of the receptions sent in [t0, t1).

    Parameters
    ----------
    links : pandas.DataFrame
        The ``links`` table of a run (columns ``t``, ``sender``, ``receiver``,
        ``cause``), e.g. ``read_run(path).links``.
    t0, t1 : float
        Time window of the packets' send times [s].
    cause : str or None
        Keep only receptions with this outcome (``"delivered"`` by default);
        ``None`` keeps every attempted reception, i.e. the range graph.

    Returns
    -------
    networkx.DiGraph
        An edge s → r for every pair with at least one kept reception, with
        attribute ``count`` (how many). Nodes are the robots that appear as
        sender or receiver of a kept reception.

    Notes
    -----
    Runs in O(m) for m rows of the window.
    """
    window = links[(links["t"] >= t0) & (links["t"] < t1)]
    if cause is not None:
        window = window[window["cause"] == cause]
    counts = window.groupby(["sender", "receiver"], observed=True).size()
    graph = nx.DiGraph()
    for (s, r), k in sorted(counts.items()):
        graph.add_edge(int(s), int(r), count=int(k))
    return graph
