"""Figures. The only modules of the package that import matplotlib or write image files.

One module per figure family: :mod:`.common` (terrain drawing, saving),
:mod:`.nominal` (paper Figs. bigPlot, barrierPlot, abs_pi), and the modules of
the comparison, Monte Carlo, checks and gap studies.
"""
