"""The SimPy side of one run: the environment, the robots and what happens to them.

The environment that owns the run's state (:mod:`~eventswarm.swarm.env`), the
robot and its clock (:mod:`~eventswarm.swarm.robot`), the compiled cycle of the
self-guided policy (:mod:`~eventswarm.swarm.cycle`), the Python baselines
(:mod:`~eventswarm.swarm.policies`), the Section VI extensions
(:mod:`~eventswarm.swarm.extensions`), faults (:mod:`~eventswarm.swarm.faults`)
and the recorder (:mod:`~eventswarm.swarm.recorder`).
"""
