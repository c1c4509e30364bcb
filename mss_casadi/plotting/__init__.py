"""Figures. The only modules of the package that import matplotlib or plotly or write image files.

One module per figure family: :mod:`.common` (terrain drawing, saving),
:mod:`.nominal` (paper Figs. bigPlot, barrierPlot, abs_pi), and the modules of
the comparison, Monte Carlo, checks, gap, realism and terrain studies, of flights over a map
(``terrainmap``, and ``flight3d``: the interactive 3-D view, plotly) and of the site's hazards.
"""
