"""mss-casadi: robust fuel-efficient terrain-avoiding landing guidance (MSS-OTALG) with CasADi.

The package is one folder per layer, each importing only the layers below it: :mod:`mss_casadi.model`
(configuration, terrain and barriers, the plant), :mod:`mss_casadi.laws` (the law registry and the laws),
:mod:`mss_casadi.integrate` (the closed loop, CVODES and the campaign integrator), :mod:`mss_casadi.lcvx`
(the convex reference, lcvx-mpc, ``t_f = "auto"``), :mod:`mss_casadi.campaign`, :mod:`mss_casadi.analyses`,
:mod:`mss_casadi.plotting`, :mod:`mss_casadi.studies` and :mod:`mss_casadi.cli`.

Examples
--------
>>> from mss_casadi import Config, simulate
>>> s = simulate("mss-otalg", Config()).summary
>>> s.status, round(s.fuel_used_kg, 2)
('landed', 380.43)
"""

from mss_casadi.errors import ConfigError
from mss_casadi.integrate.simulate import simulate
from mss_casadi.laws.builtin import LAWS
from mss_casadi.laws.otbu import register_otbu_laws
from mss_casadi.laws.registry import guidance_function
from mss_casadi.laws.userlaws import register_laws_table
from mss_casadi.lcvx.mpclaw import register_mpc_laws
from mss_casadi.model.config import Config, load_config

# explicit registration, once per process: the [laws] table of TOML files, the convex guidance laws and the
# online-barrier (OTBU) laws by name
# (their controller, and cvxpy, are imported only when a flight builds one)
register_laws_table()
register_mpc_laws()
register_otbu_laws()

__all__ = ["Config", "ConfigError", "LAWS", "guidance_function", "load_config", "simulate"]
__version__ = "0.1.0"
