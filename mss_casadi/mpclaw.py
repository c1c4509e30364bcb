"""Registration of the convex guidance laws ``lcvx-mpc`` and ``lcvx-mpc-free`` (imported by the package).

The laws are discrete-time controllers (:meth:`mss_casadi.guidance.Law.from_controller`) whose object,
:class:`mss_casadi.lcvx.mpc.LCVXMPC`, is imported only when a flight builds one (cvxpy takes seconds to
import), so ``import mss_casadi`` and every campaign worker know the laws by name at no cost. They are not
in :data:`mss_casadi.guidance.LAWS` (the paper's laws, every study's default): name them, e.g.
``--law lcvx-mpc`` or ``--laws mss-otalg,lcvx-mpc``.
"""

from __future__ import annotations

from .config import Config
from .guidance import Law, law_names, register_law

__all__ = ["MPC_LAWS", "lcvx_mpc", "lcvx_mpc_free"]

#: Names of the convex guidance laws.
MPC_LAWS = ("lcvx-mpc", "lcvx-mpc-free")


def lcvx_mpc(cfg: Config):
    """The controller of ``lcvx-mpc``: the fixed-t_f convex problem re-solved in the loop (docs/lcvx-mpc.md).

    Parameters
    ----------
    cfg : Config
        The flight's configuration (``[lcvx_mpc]``).

    Returns
    -------
    mss_casadi.lcvx.mpc.LCVXMPC
    """
    from .lcvx.mpc import LCVXMPC

    return LCVXMPC(cfg)


def lcvx_mpc_free(cfg: Config):
    """The controller of ``lcvx-mpc-free``: t_f optimised at the first plan, then the horizon shrinks.

    Parameters
    ----------
    cfg : Config
        The flight's configuration (``[lcvx_mpc]``).

    Returns
    -------
    mss_casadi.lcvx.mpc.LCVXMPC
    """
    from .lcvx.mpc import LCVXMPC

    return LCVXMPC(cfg, free_tf=True)


for _name, _factory, _label, _color, _text in (
    ("lcvx-mpc", lcvx_mpc, "LCVX-MPC", "tab:olive",
     "convex fuel-optimal plan (AP07, lossless convexification) re-solved every replan_s to the fixed t_f"),
    ("lcvx-mpc-free", lcvx_mpc_free, "LCVX-MPC (free t_f)", "tab:cyan",
     "lcvx-mpc with t_f optimised by golden section at the first plan"),
):
    if _name not in law_names():
        register_law(Law.from_controller(_name, _factory, label=_label, color=_color, description=_text,
                                         source="built-in (mss_casadi.lcvx.mpc)"))
