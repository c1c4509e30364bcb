"""mss-casadi: robust fuel-efficient terrain-avoiding landing guidance (MSS-OTALG) with CasADi.

Modules: :mod:`~mss_casadi.config` (validated configuration), :mod:`~mss_casadi.barriers`
(terrain, barrier polynomials, divert term), :mod:`~mss_casadi.guidance` (OGL, OTALG,
MSS-OTALG, aug. OSG), :mod:`~mss_casadi.dynamics` (lander model), :mod:`~mss_casadi.simulate`
(CVODES closed loop).
"""

from .config import Config, load_config
from .errors import ConfigError
from .guidance import LAWS, guidance_function
from .simulate import simulate
from . import userlaws  # noqa: F401,E402  (loads the [laws] table of TOML files, user laws' specs)
from . import mpclaw  # noqa: F401,E402  (registers lcvx-mpc, lcvx-mpc-free; cvxpy imported on first use)

__all__ = ["Config", "ConfigError", "LAWS", "guidance_function", "load_config", "simulate"]
__version__ = "0.1.0"
