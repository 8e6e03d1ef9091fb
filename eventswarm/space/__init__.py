"""Where bodies are: the arena, free space, shortest paths, motion and range queries.

The arena's geometry (:mod:`~eventswarm.space.arena`,
:mod:`~eventswarm.space.geometry`, :mod:`~eventswarm.space.paths`), the motion
process and its compiled step (:mod:`~eventswarm.space.motion`,
:mod:`~eventswarm.space.motion_step`), range queries
(:mod:`~eventswarm.space.cellgrid`), and placement and sampling of points
(:mod:`~eventswarm.space.placement`, :mod:`~eventswarm.space.sampling`).
"""
