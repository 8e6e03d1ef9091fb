"""matplotlib pictures of runs, beacon graphs and studies, and animations.

The state of a run (:mod:`~eventswarm.figures.state`: ``final.png``), its time
series (:mod:`~eventswarm.figures.timeseries`), the beacon graph
(:mod:`~eventswarm.figures.graph`), a study's results
(:mod:`~eventswarm.figures.study`) and the animation of a run's snapshots
(:mod:`~eventswarm.figures.animation`). No pyplot and no backend switching: each
figure is a :class:`matplotlib.figure.Figure` saved by its own canvas.
"""
