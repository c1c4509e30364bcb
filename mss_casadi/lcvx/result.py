"""Results of the convex reference: :class:`LCVXResult` (fuel optimum) and :class:`EnergyOptimalResult`."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mss_casadi.outputs import jsonable
from mss_casadi.status import OPTIMAL

__all__ = ["TERRAIN_MODES", "PATH_SUBSTEPS", "LCVXResult", "EnergyOptimalResult"]

#: Terrain variants of :class:`~mss_casadi.lcvx.formulation.LCVXProblem` (:attr:`LCVXResult.terrain_mode`); here,
#: not in the formulation, so that the command line's parser has them without importing cvxpy.
TERRAIN_MODES = ("none", "convex", "exact")

#: Points per interval at which :attr:`LCVXResult.min_path_clearance_m` checks the path.
PATH_SUBSTEPS = 8


@dataclass
class LCVXResult:
    """Outcome of one lossless-convexification solve (all arrays in SI units).

    Arrays are ``None`` when ``status != OPTIMAL``.
    """

    status: str
    """``OPTIMAL``, ``INFEASIBLE`` or ``SOLVER_ERROR`` (:mod:`mss_casadi.status`)."""
    reason: str = ""
    """Readable explanation when not optimal (and notes when optimal)."""
    fuel_used_kg: float = math.nan
    """Propellant used, m0 - m(t_f) [kg]."""
    tf_s: float = math.nan
    """Final time t_f [s]."""
    max_thrust_n: float = math.nan
    """max_k sigma_k m_k: the largest thrust magnitude (at an interval start)."""
    min_thrust_n: float = math.nan
    """min_k ||u_k|| m_(k+1): the smallest thrust magnitude (at an interval end; >= rho1 up to the solver)."""
    max_thrust_tilt_deg: float = math.nan
    """Largest angle between the thrust u_k and +z [deg] (<= the pointing cone up to the solver)."""
    lossless_gap: float = math.nan
    """max over burning intervals of sigma - ||u|| [m/s^2] (0 when the relaxation is lossless)."""
    iterations: int = 0
    """Number of convex solves in the re-linearisation loop."""
    fuel_change_kg: float = math.nan
    """Absolute fuel change at the last re-linearisation [kg] (converged when < fuel_tol)."""
    converged: bool = False
    """Whether the re-linearisation loop converged (fuel change < fuel_tol)."""
    t: np.ndarray | None = None
    """Node times (N + 1,) [s]."""
    r: np.ndarray | None = None
    """Positions (N + 1, 3) [m]."""
    v: np.ndarray | None = None
    """Velocities (N + 1, 3) [m/s]."""
    m: np.ndarray | None = None
    """Masses (N + 1,) [kg]."""
    thrust: np.ndarray | None = None
    """Thrust u_k m_k at the start of each interval (N, 3) [N]; T(t) = u_k m(t) on the interval."""
    sigma: np.ndarray | None = None
    """Slack sigma_k (N,) [m/s^2]."""
    dynamics_residual: float = math.nan
    """max over nodes of the CVODES re-integration error: ``max(|dr| [m], |dv| [m/s], |dm| [kg])``."""
    residuals: dict = field(default_factory=dict)
    """Per-quantity re-integration errors: position_m, velocity_mps, mass_kg."""
    thrust_bound_violation: float = math.nan
    """max violation of rho1 <= sigma m <= rho2 over every interval [N] (0 if none)."""
    min_terrain_clearance_m: float = math.nan
    """min over nodes of r_z minus the height of the step under the node (nan without terrain)."""
    min_path_clearance_m: float = math.nan
    """The same minimum over the flown path: nodes and ``PATH_SUBSTEPS`` points inside every interval,
    re-integrated with CVODES (nan without terrain). ``"exact"`` keeps every interval's arc in its piece,
    so this is >= 0 up to the solver's tolerance; ``"convex"`` is imposed at the nodes only, so a coarse
    grid could step over its bound between nodes."""
    solver: str = ""
    """cvxpy solver name."""
    solver_status: str = ""
    """cvxpy status of the last convex solve (or the solver error's text)."""
    terrain_mode: str = "none"
    """``"none"``, ``"convex"`` or ``"exact"`` (:class:`~mss_casadi.lcvx.LCVXProblem`)."""
    switch_nodes: tuple[int, ...] | None = None
    """Exact terrain: node (first interval) at which the path enters each lower piece (start piece at 0)."""
    fuel_history: list = field(default_factory=list)
    """Fuel [kg] after each convex solve of the re-linearisation loop."""
    solve_time_s: float = math.nan
    """Wall-clock time of the solve, verification included [s]."""
    tf_search: dict | None = None
    """Free final time: tf_min_s, bracket and the evaluated (t_f, fuel) pairs."""

    @property
    def ok(self) -> bool:
        """Whether ``status`` is ``OPTIMAL``."""
        return self.status == OPTIMAL

    def to_dict(self, arrays: bool = False) -> dict:
        """JSON-able summary (``arrays=True`` adds the trajectories as lists).

        Parameters
        ----------
        arrays : bool
            Add the array fields as lists; default False.

        Returns
        -------
        dict
            Every field, the arrays only with ``arrays=True``; trajectory fields that are None left out.
        """
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            val = getattr(self, f.name)
            if isinstance(val, np.ndarray):
                if arrays:
                    out[f.name] = val.tolist()
                continue
            if val is None and f.name in ("t", "r", "v", "m", "thrust", "sigma"):
                continue
            out[f.name] = jsonable(val)
        return out


@dataclass
class EnergyOptimalResult:
    """Minimum-energy (integral of a^T a) double-integrator trajectory."""

    status: str
    """``OPTIMAL``, ``INFEASIBLE`` or ``SOLVER_ERROR`` (:mod:`mss_casadi.status`)."""
    reason: str = ""
    """Readable explanation when not optimal."""
    cost: float = math.nan
    """Integral of a^T a [m^2/s^3]."""
    tf_s: float = math.nan
    """Final time t_f [s]."""
    t: np.ndarray | None = None
    """Node times (N + 1,) [s]."""
    r: np.ndarray | None = None
    """Positions (N + 1, 3) [m]."""
    v: np.ndarray | None = None
    """Velocities (N + 1, 3) [m/s]."""
    accel: np.ndarray | None = None
    """Thrust acceleration a (N, 3), held on each interval [m/s^2]."""
    solver: str = ""
    """cvxpy solver name."""

    def to_dict(self) -> dict:
        """JSON-able summary: status, reason, cost, t_f and solver (no arrays)."""
        return dict(
            status=self.status, reason=self.reason, cost=jsonable(self.cost), tf_s=self.tf_s, solver=self.solver
        )
