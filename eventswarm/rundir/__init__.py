"""The run directory: one run on disk, written whole, read back, checked.

:mod:`eventswarm.rundir.files` writes a :class:`~eventswarm.rundir.files.RunResult`
as a run directory and reads it back (``write_run``, ``read_run``, and
``load_run`` for the viewers); :mod:`eventswarm.rundir.manifest` says what makes
a run directory whole (its manifest, the run it names, what may replace it);
:mod:`eventswarm.rundir.swap` puts it in place whole (temporary names, the swap,
leftovers of dead writers, where ``--out`` may write). ``docs/outputs.md`` is
the contract of its files.
"""
