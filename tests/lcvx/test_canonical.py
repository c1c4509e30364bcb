"""Clarabel on the canonical data (mss_casadi.lcvx.canonical) and lcvx-mpc's ceiling search built on it."""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest

from mss_casadi.lcvx.canonical import CanonicalClarabel, assign
from mss_casadi.lcvx.mpc import CEILING_TOL, LCVXMPC, least_ceiling, mpc_problem
from mss_casadi.model.config import Config

# a state whose terrain-free plan over 14 s needs just over half of T_max (found by bisection below)
R, V, M, T_GO = np.array([200.0, -100.0, 600.0]), np.array([-20.0, 10.0, -60.0]), 1600.0, 14.0


def _values(prob) -> list[np.ndarray]:
    return [np.array(x.value) for x in (prob.r, prob.v, prob.q, prob.u, prob.s)]


@pytest.mark.parametrize("mode", ["none", "exact"])
def test_the_canonical_solve_equals_cvxpys_to_the_bit(mode):
    """The same data and settings as cvxpy passes to Clarabel: every variable equal to the last bit."""
    prob = mpc_problem(Config(), mode)
    prob.solve((1051.86, 562.15, 2459.07), (-165.0, -26.91, 9.45), 1905.0, 99.0, verify=False, explain=False)
    prob.problem.solve(solver="CLARABEL", **prob.solver_options)
    assert prob.problem.status == "optimal"
    ours = _values(prob)
    assert CanonicalClarabel(prob.problem, prob.solver_options).solve() == "optimal"
    for a, b in zip(ours, _values(prob)):
        assert np.array_equal(a, b)


def test_an_infeasible_problem_is_reported_and_its_variables_cleared():
    x = cp.Variable(2)
    a = cp.Parameter(nonneg=True, value=1.0)
    problem = cp.Problem(cp.Minimize(cp.sum(x)), [x >= a, cp.norm(x) <= 2])
    solver = CanonicalClarabel(problem)
    assert solver.solve() == "optimal"
    assign(a, 2.0)  # x >= 2 with ||x|| <= 2: none
    assert solver.solve() == "infeasible"
    assert x.value is None


def test_a_variable_with_attributes_is_refused():
    x = cp.Variable(2, nonneg=True)
    with pytest.raises(ValueError, match="attributes"):
        CanonicalClarabel(cp.Problem(cp.Minimize(cp.sum(x)), [x <= 1]))


def test_assign_checks_shape_and_sign():
    p = cp.Parameter(3, nonneg=True)
    assign(p, np.arange(3.0))
    assert p.value.tolist() == [0.0, 1.0, 2.0]
    with pytest.raises(ValueError, match="dimensions"):
        assign(p, [1.0, 2.0])
    with pytest.raises(ValueError, match="negative"):
        assign(p, [1.0, -1.0, 0.0])


def _feasible(cfg, ceiling: float) -> bool:
    prob = mpc_problem(cfg, "none", ceiling=ceiling)
    q = np.full(prob.n + 1, math.log(M / prob.m_ref))
    return prob.solve(R, V, M, T_GO, verify=False, q_guess=q, explain=False, guess_only=True).ok


def test_least_ceiling_brackets_the_bisection_of_the_plan_problem():
    """One solve against 20 of a bisection over the ceiling: not below it, and above it by less than the tolerance
    of the step choice, although the expansion profile (constant mass) is 6 % off the plan's at the end."""
    cfg = Config()
    lo, hi = 0.3, 1.0
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _feasible(cfg, mid) else (mid, hi)
    prob = mpc_problem(cfg, "none", ceiling=0.4)
    least = least_ceiling(prob, R, V, M, T_GO, np.full(prob.n + 1, math.log(M / prob.m_ref)), 0.4)
    assert 0.45 < hi < 0.6  # the state needs a raised ceiling, not T_max
    assert hi - 1e-4 <= least <= hi + CEILING_TOL


def test_no_raise_up_to_t_max_is_none():
    cfg = Config()
    prob = mpc_problem(cfg, "none", ceiling=0.65)
    q = np.full(prob.n + 1, math.log(M / prob.m_ref))
    assert least_ceiling(prob, R, V * 3.0, M, 3.0, q, 0.65) is None  # 190 m/s to stop in 3 s


def test_the_ceiling_search_finds_the_step_of_the_upward_scan():
    """Bisection and the least ceiling find the first step of the old upward scan from a margin of 0.3."""
    cfg = Config().with_(lcvx_mpc={"thrust_margin": 0.3})
    law = LCVXMPC(cfg)
    prob = mpc_problem(cfg, "none")
    q = np.full(prob.n + 1, math.log(M / prob.m_ref))
    scan = next(c for c in law._ceilings() if law._plan_to_site(0.0, R, V, M, T_GO, q, None, c) is not None)
    law.reset()
    plan = law._lowest_ceiling_plan(0.0, R, V, M, T_GO, q, None)
    assert plan is not None and law.ceiling == pytest.approx(scan) and scan > 0.3
    assert law.stats()["max_ceiling"] == pytest.approx(scan)
