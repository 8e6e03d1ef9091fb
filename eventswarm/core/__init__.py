"""What every compiled kernel stands on.

:mod:`~eventswarm.core.jit` (numba, cached once per version of the sources),
:mod:`~eventswarm.core.numeric` (arithmetic rounded alike in Python and in the
kernels), :mod:`~eventswarm.core.state` (the arrays of one run and the one rule
of a change of role) and :mod:`~eventswarm.core.streams` (named random streams
and the pre-drawn pools the kernels read). Imports no other folder.
"""
