"""Many runs: studies, their expansion into runs, and the sweeps that run them.

A study, its grids and seeds, on the command line and in a study file
(:mod:`~eventswarm.studies.study`); its expansion into runs and their ids
(:mod:`~eventswarm.studies.runs`); the sweep on local processes or a Dask
cluster, resumable (:mod:`~eventswarm.studies.sweep`), what a worker does with
one run (:mod:`~eventswarm.studies.tasks`) and the results table
(:mod:`~eventswarm.studies.results`); worker processes that die with the sweep
(:mod:`~eventswarm.studies.workers`) and the lock of a study directory
(:mod:`~eventswarm.studies.lock`).
"""
