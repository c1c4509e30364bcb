"""
A small Monte Carlo campaign and its box plots
==============================================

Tables 2 and 3 of the paper come from 300 initial states drawn from Table 1, flown by every law with
and without the atmospheric perturbation. This campaign flies a few states only, so that the page
builds in seconds; ``mss-casadi montecarlo`` (``--n 300``) runs the full one, resumable, on a process
pool or Dask.
"""

# %%
# The campaign integrator (the same CasADi model, compiled to C on first use and cached on disk) flies
# each state; ``workers=0`` runs in this process. The statistics are over the runs that landed safely,
# with every outcome counted. The report's section is Markdown (``report.md``); ``text_table`` prints its
# table as aligned columns, a column per law.
import matplotlib.pyplot as plt

from mss_casadi.outputs import text_table
from mss_casadi.plotting.montecarlo import landing_dispersion_figure
from mss_casadi.studies import montecarlo

N_STATES = 8
study = montecarlo.run(n=N_STATES, seed=0, cases=["zero"], workers=0)
section = montecarlo.report(study).split("\n## ")[1]  # Table 2 and its t-test, before the figures
print(text_table(section.split("![")[0].strip(), transpose=True))

# %%
# The box plots of Fig. landingDispersion_0aP: fuel used, touchdown miss and vertical velocity of each
# law over every run of the campaign. OGL, which does not see the terrain, flies into it from most
# states (the table's outcome column counts those runs).
fig = landing_dispersion_figure(study.campaign.rows, "zero", study.config.laws)
plt.show()
