"""Pieces shared by the formulation, the terrain assignment, the final-time search and the verification.

* Scaling of the convex problem (lengths in km, time in units of 10 s).
* The LCVX state: the problem's own state is ``(r, v, m)``, the closed-loop
  :data:`~mss_casadi.model.plant.STATE` without its lag part. It takes the first
  :data:`LCVX_STATE_SIZE` positions of ``STATE``, so ``x[STATE.r]``,
  ``x[STATE.v]`` and ``x[STATE.m]`` read it; :func:`lcvx_state` packs it.
* The exact zero-order-hold update (written once, :func:`zoh_constraints`) and
  the quadratic Bezier control points of the position over an interval
  (:func:`control_points`).
* Input checks through :mod:`mss_casadi.validate` (the number of intervals, :func:`node_count`), the cvxpy
  solver checks and the cvxpy statuses that count as solved.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.plant import STATE
from mss_casadi.validate import integer, vector

__all__ = [
    "LENGTH_SCALE",
    "TIME_SCALE",
    "VEL_SCALE",
    "ACC_SCALE",
    "LCVX_STATE_SIZE",
    "MAX_NODES",
    "SOLVED",
    "node_count",
    "lcvx_state",
    "array",
    "check_solver",
    "default_solver_options",
    "zoh_constraints",
    "control_points",
]

#: Largest number of intervals N of a convex problem (``lcvx --n``, ``gap --nodes``, ``n_nodes``). Measured with
#: ``mss-casadi lcvx --n N`` (CLARABEL, one core): N = 100 in 1.8 s and 0.15 GB peak, 1,000 in 3.9 s and 0.9 GB,
#: 3,000 in 15 s and 6.9 GB (the memory grows about as N^1.9), 10^8 ended in a traceback after 42 s. At N = 1,000
#: a 100 s flight has 0.1 s intervals, the simulations' output sample: finer shows the comparisons nothing new.
MAX_NODES = 1000


def node_count(name: str, value: Any) -> int:
    """``value`` as a number of intervals N, an integer in [2, :data:`MAX_NODES`].

    Parameters
    ----------
    name : str
        Its name in the message, e.g. ``"n_nodes"``.
    value : Any
        The number.

    Returns
    -------
    int
        N.

    Raises
    ------
    ConfigError
        If ``value`` is not an integer in the range (the message names the value, the range and an example).
    """
    fix = f"must be an integer in [2, {MAX_NODES}] (memory grows as about N^1.9); e.g. 100"
    n = integer(name, value, 2, fix)
    if n > MAX_NODES:
        raise ConfigError(f"{name} = {n} {fix}")
    return n


#: Length unit of the scaled problem [m].
LENGTH_SCALE = 1000.0
#: Time unit of the scaled problem [s].
TIME_SCALE = 10.0
#: Velocity unit of the scaled problem [m/s].
VEL_SCALE = LENGTH_SCALE / TIME_SCALE
#: Acceleration unit of the scaled problem [m/s^2].
ACC_SCALE = LENGTH_SCALE / TIME_SCALE**2

#: Length of the LCVX state (r, v, m): the positions of STATE before its lag part.
LCVX_STATE_SIZE = STATE.m + 1
#: cvxpy statuses of a solved convex problem, ``cp.OPTIMAL`` and ``cp.OPTIMAL_INACCURATE`` (as text: this module is
#: imported by the command line's parser, cvxpy takes 0.3 s to import; tests/lcvx/test_lcvx.py compares them).
SOLVED = ("optimal", "optimal_inaccurate")


def lcvx_state(r, v, m) -> np.ndarray:
    """The LCVX state vector (r, v, m): :meth:`STATE.pack <mss_casadi.model.plant.StateLayout.pack>` without a lag part.

    Parameters
    ----------
    r, v : array_like
        Position [m] and velocity [m/s], shape (3,).
    m : float
        Mass [kg].

    Returns
    -------
    numpy.ndarray
        The state, shape (:data:`LCVX_STATE_SIZE`,).
    """
    return STATE.pack(r, v, m, np.zeros(0))


def array(name: str, value: Any, n: int) -> np.ndarray:
    """``n`` finite numbers as a float array (:func:`mss_casadi.validate.vector`).

    Parameters
    ----------
    name : str
        The input's name, for the error message.
    value : array_like
        The numbers.
    n : int
        Required length.

    Returns
    -------
    numpy.ndarray
        ``value`` as floats, shape (n,).

    Raises
    ------
    ConfigError
        If ``value`` is not ``n`` finite numbers.
    """
    return np.asarray(vector(name, value, n), dtype=float)


def check_solver(solver: str) -> str:
    """The upper-case name of an installed cvxpy solver.

    Parameters
    ----------
    solver : str
        Solver name, any case (e.g. ``"clarabel"``).

    Returns
    -------
    str
        ``solver.upper()``.

    Raises
    ------
    ConfigError
        If ``solver`` is not an installed cvxpy solver (the message lists those that are).
    """
    import cvxpy as cp

    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise ConfigError(
            f"solver = {solver!r} is not an installed cvxpy solver; choose one of {sorted(cp.installed_solvers())}"
        )
    return solver.upper()


def default_solver_options(solver: str) -> dict:
    """Tight tolerances, so that solvers agree with each other.

    Parameters
    ----------
    solver : str
        Upper-case cvxpy solver name.

    Returns
    -------
    dict
        Keyword arguments of ``Problem.solve`` (SCS and CLARABEL: 1e-9 tolerances; others: none).
    """
    if solver == "SCS":  # first-order: needs tight tolerances to agree with interior-point solvers
        return dict(eps_abs=1e-9, eps_rel=1e-9, max_iters=200000)
    if solver == "CLARABEL":
        return dict(tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9)
    return {}


def zoh_constraints(r, v, acc, dt, half_dt2) -> list:
    """Exact zero-order hold of the acceleration ``acc`` held on each interval (AP07 (34)).

    ``r+ = r + dt v + dt^2/2 acc``, ``v+ = v + dt acc`` for ``r``, ``v`` (N + 1, 3)
    and ``acc`` (N, 3) cvxpy expressions; ``dt`` and ``half_dt2`` = dt^2/2 are
    numbers or cvxpy Parameters (scaled units).

    Parameters
    ----------
    r, v : cvxpy.Expression
        Positions and velocities at the nodes, shape (N + 1, 3).
    acc : cvxpy.Expression
        Acceleration (thrust plus gravity) held on each interval, shape (N, 3).
    dt : float or cvxpy.Parameter
        Interval length (scaled units).
    half_dt2 : float or cvxpy.Parameter
        dt^2/2 (scaled units).

    Returns
    -------
    list
        The two cvxpy equality constraints.
    """
    return [r[1:] == r[:-1] + dt * v[:-1] + half_dt2 * acc, v[1:] == v[:-1] + dt * acc]


def control_points(r, v, half_dt):
    """Quadratic Bezier control points ``(P0, P1, P2)`` of the position over every interval.

    With ``u`` held and constant gravity, ``r(t_k + s dt) = r_k + s dt v_k + s^2 dt^2/2 (u_k + g)``,
    ``s in [0, 1]``, is the Bezier curve ``(1-s)^2 P0 + 2 s (1-s) P1 + s^2 P2`` with ``P0 = r_k``,
    ``P1 = r_k + v_k dt/2`` (the derivative at s = 0 is ``2 (P1 - P0) = dt v_k``) and
    ``P2 = r_{k+1}`` (the zero-order-hold update): the arc lies in the convex hull of the three.

    Parameters
    ----------
    r, v : cvxpy.Expression or numpy.ndarray
        Positions and velocities at the nodes, shape (N + 1, 3), in consistent units.
    half_dt : float or cvxpy.Parameter
        Half the interval length, dt/2.

    Returns
    -------
    tuple
        ``(P0, P1, P2)``, each of shape (N, 3).
    """
    return r[:-1], r[:-1] + half_dt * v[:-1], r[1:]
