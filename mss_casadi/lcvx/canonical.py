"""Clarabel on a compiled cvxpy problem's canonical data: one solve without cvxpy's per-solve chain.

cvxpy compiles a DPP problem once into a linear map from its Parameters to the conic data (c, A, b) of
``min c'x s.t. A x + s = b, s in K``. Every ``Problem.solve`` after that still applies the map through generic
sparse code, re-formats the data, builds the solver and inverts the solution through the reduction chain: at the
re-plan size of lcvx-mpc (N = 30, 367 variables) that is 1.0 ms of a 5.3 ms solve, and setting the Parameters
through their ``value`` checks another 0.1 ms each (``benchmarks/bench_mpc.py``, docs/lcvx-mpc.md).

:class:`CanonicalClarabel` keeps the compiled map's parts once (the reduced parameter tensor, the CSC pattern of
A, the cones, each Variable's columns); a solve is a sparse matrix-vector product, one CSC array, one
``clarabel.DefaultSolver`` and the primal solution written into the problem's Variables. The data are exactly
those cvxpy passes to Clarabel (the same tensor, the same pattern, the same settings), so the solution is the
same to the last bit (tests/lcvx/test_canonical.py). Only the primal solution is recovered: the constraints'
``dual_value`` are not set (:class:`~mss_casadi.lcvx.LCVXProblem` solves through cvxpy when it reads them).

:func:`assign` sets a Parameter's value with the checks its attributes need (shape, sign) and nothing else.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import scipy.sparse as sp
from cvxpy.cvxcore.python import canonInterface
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL, dims_to_solver_cones

__all__ = ["CanonicalClarabel", "assign"]


def assign(param: cp.Parameter, value) -> None:
    """Set ``param``'s value: a float array of its shape, >= 0 where it is declared nonneg.

    The checks cvxpy's ``value`` setter makes for these attributes, without its generic path (about 0.1 ms a
    call, 17 calls a re-plan).

    Parameters
    ----------
    param : cvxpy.Parameter
        A dense Parameter (no sparsity, symmetry or PSD attribute).
    value : array_like or float
        Its value.

    Raises
    ------
    ValueError
        If the shape differs or a nonneg Parameter gets a negative entry.

    Examples
    --------
    >>> p = cp.Parameter(2, nonneg=True)
    >>> assign(p, [1.0, 2.0]); p.value.tolist()
    [1.0, 2.0]
    >>> assign(p, [1.0, -2.0])
    Traceback (most recent call last):
    ...
    ValueError: Parameter nonneg of shape (2,) got a negative value
    """
    val = np.array(value, dtype=float)
    if val.shape != param.shape:
        raise ValueError(f"Invalid dimensions {val.shape} for Parameter value of shape {param.shape}")
    if param.attributes["nonneg"] and np.any(val < 0):
        raise ValueError(f"Parameter nonneg of shape {param.shape} got a negative value")
    param.save_value(val)


class CanonicalClarabel:
    """Clarabel called on ``problem``'s canonical data for its Parameters' current values (module docstring).

    Parameters
    ----------
    problem : cvxpy.Problem
        A DPP problem (compiled here once, as ``get_problem_data`` does) whose Variables have no attributes
        (``nonneg`` and the like are stated as constraints: cvxpy's chain would replace such a Variable).
    options : dict, optional
        Clarabel settings (the keyword arguments one would give ``problem.solve``).

    Examples
    --------
    >>> x, a = cp.Variable(2), cp.Parameter(nonneg=True, value=2.0)
    >>> prob = cp.Problem(cp.Minimize(cp.sum(x)), [x >= a, cp.norm(x) <= 10])
    >>> solver = CanonicalClarabel(prob)
    >>> solver.solve()
    'optimal'
    >>> bool(abs(x.value - 2.0).max() < 1e-6)
    True
    """

    def __init__(self, problem: cp.Problem, options: dict | None = None) -> None:
        data, _, _ = problem.get_problem_data(cp.CLARABEL)
        prog = data[cp.settings.PARAM_PROB]
        prog.reduced_A.cache(False)  # what apply_parameters caches for the default (keep_zeros=False)
        self._tensor = prog.reduced_A.reduced_mat
        indices, indptr, shape = prog.reduced_A.problem_data_index
        self._n = int(prog.x.size)
        self._m = int(shape[0])
        k = int(indptr[-2])  # A's entries, then the offset column (b)
        self._k = k
        self._a_indices, self._a_indptr = indices[:k], indptr[:-1]
        self._b_rows = indices[k:]
        self._cones = dims_to_solver_cones(data[CLARABEL.DIMS])
        self._settings = CLARABEL.parse_solver_opts(False, dict(options or {}))
        self._p = sp.csc_array((self._n, self._n))
        self._q_tensor = sp.csr_array(prog.q)  # (c, offset) of the objective: (n + 1) x (parameters + 1)
        self._params = [
            (prog.param_id_to_col[i], prog.id_to_param[i]) for i in prog.param_id_to_col if i in prog.id_to_param
        ]
        self._const_col = prog.param_id_to_col.get(canonInterface.lo.CONSTANT_ID)
        self._size = int(prog.total_param_size) + 1
        missing = [v.name() for v in problem.variables() if v.id not in prog.var_id_to_col]
        if missing:  # a Variable with attributes (nonneg, ...) is replaced by another in cvxpy's chain
            raise ValueError(f"CanonicalClarabel: variables {missing} have attributes; state them as constraints")
        self._variables = [(prog.var_id_to_col[v.id], v) for v in problem.variables()]
        self.iterations = 0
        self.status = ""

    def _param_vector(self) -> np.ndarray:
        """The Parameters' values stacked as the compiled map reads them (column-major), then its constant 1."""
        vec = np.zeros(self._size)
        for col, param in self._params:
            value = np.asarray(param.value, dtype=float).flatten(order="F")
            vec[col : col + value.size] = value
        if self._const_col is not None:
            vec[self._const_col] = 1.0
        return vec

    def data(self) -> tuple[np.ndarray, sp.csc_array, np.ndarray]:
        """(c, A, b) of Clarabel's ``A x + s = b`` for the Parameters' current values."""
        p = self._param_vector()
        flat = self._tensor @ p
        a = sp.csc_array((-flat[: self._k], self._a_indices, self._a_indptr), shape=(self._m, self._n))
        b = np.zeros(self._m)
        b[self._b_rows] = flat[self._k :]
        c = self._q_tensor @ p
        return c[: self._n], a, b

    def solve(self) -> str:
        """Solve for the Parameters' current values; returns cvxpy's status name for Clarabel's status.

        With a solution (``optimal``, ``optimal_inaccurate``, ``user_limit`` with an iterate), the problem's
        Variables hold it; without one they hold None.
        """
        import clarabel

        c, a, b = self.data()
        solution = clarabel.DefaultSolver(self._p, c, a, b, self._cones, self._settings).solve()
        self.iterations = int(solution.iterations)
        self.status = CLARABEL.STATUS_MAP.get(str(solution.status), cp.SOLVER_ERROR)
        x = np.asarray(solution.x, dtype=float) if self.status in cp.settings.SOLUTION_PRESENT else None
        for col, var in self._variables:
            var.save_value(None if x is None else x[col : col + var.size].reshape(var.shape, order="F"))
        return self.status
