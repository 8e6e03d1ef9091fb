"""The beacon graph of a recorded run (networkx), its measures and its export.

Building the graph from a run (:mod:`~eventswarm.graph.build`), its measures,
pure functions of a graph (:mod:`~eventswarm.graph.measures`: coverage, encoded
paths, …), export to GraphML and JSON (:mod:`~eventswarm.graph.export`) and the
communication graph of the link log (:mod:`~eventswarm.graph.communication`).
"""
