"""Small controllers written against the public API, to copy from (``docs/controllers.md``).

:mod:`~eventswarm.controllers.examples.wall_walker`: a random walker that turns
away from walls and counts the packets it hears.
"""
