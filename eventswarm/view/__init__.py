"""``eventswarm view``: an interactive page of one run, in one offline HTML file (Plotly).

:mod:`eventswarm.view.frames` computes what each frame shows;
:mod:`eventswarm.view.arena` draws the arena panel, :mod:`eventswarm.view.series`
the time series beside it and :mod:`eventswarm.view.controls` the buttons and
the slider; :mod:`eventswarm.view.page` puts them together and writes the page,
and :mod:`eventswarm.view.command` is what the command prints around it.
"""
