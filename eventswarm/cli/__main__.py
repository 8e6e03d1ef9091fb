"""``python -m eventswarm.cli``: the ``eventswarm`` command."""

from eventswarm.cli.main import main

main()
