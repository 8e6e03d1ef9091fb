"""The scenario: its parameters, their checks, the catalogue, and the names and colours shown.

:mod:`~eventswarm.config.params` (frozen dataclasses with the Table I defaults),
:mod:`~eventswarm.config.convert` (TOML ↔ dataclasses),
:mod:`~eventswarm.config.rules` and :mod:`~eventswarm.config.bounds` (what a
scenario may say), :mod:`~eventswarm.config.scenario` (loading, overrides,
writing), :mod:`~eventswarm.config.catalog` (the built-in scenarios),
:mod:`~eventswarm.config.labels` (names and units of scenario and metric keys),
:mod:`~eventswarm.config.palette` and :mod:`~eventswarm.config.legend` (the one
palette and the one legend vocabulary of the figures and the view).
"""
