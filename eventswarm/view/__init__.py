"""``eventswarm view``: an interactive page of one run, in one offline HTML file (Plotly).

:mod:`eventswarm.view.frames` computes what each frame shows,
:mod:`eventswarm.view.page` builds and writes the page, and
:mod:`eventswarm.view.command` is what the command prints around it.
"""
