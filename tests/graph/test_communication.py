"""The communication and range graphs of a run (``eventswarm/graph/communication.py``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
from helpers import scenario

from eventswarm.graph.communication import communication_graph
from eventswarm.run import simulate


def test_communication_graph_matches_the_link_table():
    links = pd.DataFrame(
        {
            "t": [0.1, 0.2, 0.3, 1.5, 2.5],
            "sender": [0, 0, 1, 2, 0],
            "receiver": [1, 1, 0, 0, 2],
            "cause": pd.Categorical(["delivered", "delivered", "lost", "delivered", "delivered"]),
        }
    )
    g = communication_graph(links, 0.0, 2.0)
    assert sorted(g.edges(data="count")) == [(0, 1, 2), (2, 0, 1)]
    g_all = communication_graph(links, 0.0, 2.0, cause=None)
    assert sorted(g_all.edges(data="count")) == [(0, 1, 2), (1, 0, 1), (2, 0, 1)]


def test_range_graph_of_a_run_is_symmetric_and_within_range():
    sc = scenario("paper-open", "swarm.n=30", "run.duration=20.0", 'policy="static"')
    sc = replace(sc, run=replace(sc.run, log_links=True))
    result = simulate(sc, 0)
    g = communication_graph(result.links, 5.0, 15.0, cause=None)
    pos = result.snapshots["pos"][-1]
    # Static robots: an edge exists iff the two are within range (every robot
    # broadcasts several times in a 10 s window), both ways.
    n = sc.swarm.n
    for i in range(n):
        for j in range(n):
            if i != j:
                within = np.hypot(*(pos[i] - pos[j])) <= sc.radio.range
                assert g.has_edge(i, j) == within, (i, j)
