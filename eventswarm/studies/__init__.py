"""Many runs: study files, grids and seeds, and the sweeps that run them.

A study and its expansion into runs (:mod:`~eventswarm.studies.study`, reading
study files in :mod:`~eventswarm.studies.studyfile`), the sweep on local
processes or a Dask cluster, resumable (:mod:`~eventswarm.studies.sweep`, with
its executors in :mod:`~eventswarm.studies.executors` and the results table in
:mod:`~eventswarm.studies.results`), worker processes that die with the sweep
(:mod:`~eventswarm.studies.workers`) and the lock of a study directory
(:mod:`~eventswarm.studies.lock`).
"""
