"""Energy-optimal landing on the double integrator, with the reference's zero-order hold.

:func:`energy_optimal` minimises the integral of a^T a on r-dot = v,
v-dot = a + g with the same discretisation as the fuel-optimal problem
(:func:`~mss_casadi.lcvx.common.zoh_constraints`); without constraints its
solution converges (O(dt^2)) to the classical ZEM/ZEV (OGL) trajectory,
eq. (classical_acc).
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from mss_casadi.lcvx.common import (
    ACC_SCALE,
    LENGTH_SCALE,
    SOLVED,
    TIME_SCALE,
    VEL_SCALE,
    array,
    check_solver,
    default_solver_options,
    node_count,
    zoh_constraints,
)
from mss_casadi.lcvx.result import EnergyOptimalResult
from mss_casadi.model.config import Planet
from mss_casadi.status import INFEASIBLE, OPTIMAL, SOLVER_ERROR
from mss_casadi.validate import positive

__all__ = ["energy_optimal"]


def energy_optimal(
    r0,
    v0,
    tf,
    *,
    planet: Planet | None = None,
    n_nodes: int = 100,
    a_max: float | None = None,
    solver: str = "CLARABEL",
) -> EnergyOptimalResult:
    """Energy-optimal landing on the double integrator r-dot = v, v-dot = a + g, same ZOH as :class:`LCVXProblem`.

    Minimises sum_k ||a_k||^2 dt (the exact integral for a held on each
    interval) with r(t_f) = v(t_f) = 0. Unconstrained (``a_max=None``) its
    solution tends, as O(dt^2), to the ZEM/ZEV (OGL) trajectory of
    eq. (classical_acc), the open-loop energy optimum.

    Parameters
    ----------
    r0, v0 : array_like
        Initial position [m] and velocity [m/s], shape (3,), z up.
    tf : float
        Final time [s] (> 0).
    planet : Planet, optional
        Gravity; default ``Planet()``.
    n_nodes : int
        Number of intervals N, in [2, :data:`~mss_casadi.lcvx.common.MAX_NODES`] (1000); default 100.
    a_max : float, optional
        Bound on the thrust acceleration ||a_k|| [m/s^2]; default ``None`` (unconstrained).
    solver : str
        cvxpy solver name; default ``"CLARABEL"``.

    Returns
    -------
    EnergyOptimalResult
        Status, cost and, when optimal, the trajectory; a solver failure or an infeasible
        problem is reported in ``status`` and ``reason``, not raised.

    Raises
    ------
    ConfigError
        For a bad ``r0``, ``v0``, ``tf``, ``n_nodes``, ``a_max`` or ``solver``.
    """
    planet = planet if planet is not None else Planet()
    r0 = array("r0", r0, 3)
    v0 = array("v0", v0, 3)
    tf = positive("tf", tf)
    n = node_count("n_nodes", n_nodes)
    solver = check_solver(solver)
    dt = tf / n / TIME_SCALE
    r = cp.Variable((n + 1, 3))
    v = cp.Variable((n + 1, 3))
    a = cp.Variable((n, 3))
    acc = a + np.tile(np.array(planet.gravity) / ACC_SCALE, (n, 1))
    cons = [r[0] == r0 / LENGTH_SCALE, v[0] == v0 / VEL_SCALE, r[n] == 0, v[n] == 0]
    cons += zoh_constraints(r, v, acc, dt, 0.5 * dt * dt)
    if a_max is not None:
        cons.append(cp.norm(a, 2, axis=1) <= positive("a_max", a_max) / ACC_SCALE)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(a) * dt), cons)
    try:
        prob.solve(solver=solver, **default_solver_options(solver))
    except cp.error.SolverError as exc:
        return EnergyOptimalResult(status=SOLVER_ERROR, reason=str(exc), tf_s=tf, solver=solver)
    if prob.status not in SOLVED:
        return EnergyOptimalResult(
            status=INFEASIBLE,
            tf_s=tf,
            solver=solver,
            reason=f"the energy-optimal problem is {prob.status} at t_f = {tf:g} s",
        )
    return EnergyOptimalResult(
        status=OPTIMAL,
        cost=float(prob.value) * ACC_SCALE**2 * TIME_SCALE,
        tf_s=tf,
        t=np.linspace(0.0, tf, n + 1),
        r=r.value * LENGTH_SCALE,
        v=v.value * VEL_SCALE,
        accel=a.value * ACC_SCALE,
        solver=solver,
    )
