"""The ``eventswarm`` command, one module per group of verbs.

:mod:`~eventswarm.cli.main` holds the group and the entry point :func:`main`;
:mod:`~eventswarm.cli.run` the verbs ``run``, ``validate`` and ``scenarios``
(with what ``run`` prints in :mod:`~eventswarm.cli.summary`);
:mod:`~eventswarm.cli.viewers` ``graph``, ``animate`` and ``view`` of a run
directory; :mod:`~eventswarm.cli.studies` ``sweep`` and ``plot``; and
:mod:`~eventswarm.cli.common` what they share (options, loading a scenario,
its warnings, the one-line failure).
"""

from __future__ import annotations

from eventswarm.cli.main import main

__all__ = ["main"]
