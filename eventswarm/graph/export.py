"""Writing a beacon graph to a file, for networkx, Gephi or any GraphML reader."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx

__all__ = ["write_graph"]


def write_graph(graph: nx.Graph, path: str | Path) -> Path:
    """Write a graph as GraphML (``.graphml``) or node-link JSON (``.json``), by suffix.

    Raises
    ------
    ValueError
        For any other suffix.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".graphml":
        nx.write_graphml(graph, path)
    elif suffix == ".json":
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(nx.node_link_data(graph, edges="edges"), fh, indent=1)
            fh.write("\n")
    else:
        raise ValueError(
            f"{path}: cannot tell the format from the suffix {suffix or '(none)'!r}; use .graphml or .json"
        )
    return path
