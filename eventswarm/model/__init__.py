"""The paper's model: its equations as small pure functions and the robot states.

:mod:`~eventswarm.model.equations` holds every equation of Section III, named by
its ``eq:`` label; :mod:`~eventswarm.model.states` the states B, F₁ and F₂. The
compiled kernels, the Python baselines and the tests call the same functions.
"""
