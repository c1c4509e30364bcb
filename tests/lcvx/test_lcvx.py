"""Tests of the lossless-convexification fuel-optimal reference (mss_casadi.lcvx)."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mss_casadi.errors import ConfigError
from mss_casadi.laws.expressions import zem_zev_acceleration
from mss_casadi.lcvx.cases import ap07_case, solve_reference
from mss_casadi.lcvx.energy import energy_optimal
from mss_casadi.lcvx.formulation import TERRAIN_MODES, LCVXProblem
from mss_casadi.lcvx.terrain import convex_terrain_lines, twin
from mss_casadi.lcvx.verify import terrain_clearance
from mss_casadi.model.barriers import terrain_height
from mss_casadi.model.config import Planet, Terrain, Vehicle
from mss_casadi.model.plant import point_mass_rhs
from mss_casadi.model.published import NOMINAL_R0, NOMINAL_V0
from mss_casadi.status import INFEASIBLE, OPTIMAL

M0 = Vehicle().m0  # the paper's initial mass, 1905 kg


@pytest.fixture(scope="module")
def ap07():
    c = ap07_case()
    prob = LCVXProblem(c["vehicle"], c["planet"], n_nodes=100, **c["options"])
    return c, prob


@pytest.fixture(scope="module")
def ap07_free(ap07):
    c, prob = ap07
    return prob.solve_free_tf(c["r0"], c["v0"], c["m0"])


@pytest.fixture(scope="module")
def nominal50():
    return {mode: LCVXProblem(Vehicle(), Planet(), n_nodes=50, terrain_mode=mode) for mode in TERRAIN_MODES}


@pytest.fixture(scope="module")
def nominal_none_100():
    prob = LCVXProblem(Vehicle(), Planet(), n_nodes=100)
    return prob, prob.solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0)


# ------------------------------------------------------------------ golden values
# Independent reference values (the project notes, reference-values.md, section "Fuel-optimal reference:
# independent LCVX codes and the published optimum"): code 1 is kentotomita/learning-hda-reachability
# (LCvxMinFuel), code 2 carlosmgnc/lcvx_descent_guidance (1 s steps). Tolerances as the notes give them:
# 0.5 % in fuel, 1 s in t_f.
FUEL_RTOL = 0.005
TF_TOL_S = 1.0


def _near(value, golden, rtol=FUEL_RTOL):
    return abs(value - golden) <= rtol * abs(golden)


def test_ap07_case_is_the_published_example():
    """AP07's Mars example as the notes list it: m0 = 1905 kg, m_dry = 1505 kg, Isp = 225 s, six 3100 N
    thrusters canted 27 deg, rho1 = 0.3 T_max, rho2 = 0.8 T_max, r0 = (2000, 0, 1500) m and
    v0 = (100, 0, -75) m/s as (downrange, crossrange, altitude) -- here (x, y, z) with z up --, 4 deg glide slope."""
    c = ap07_case()
    veh, opt = c["vehicle"], c["options"]
    t_max = 6 * 3100.0 * math.cos(math.radians(27.0))
    assert (veh.m0, veh.dry_mass, veh.isp, c["m0"]) == (1905.0, 1505.0, 225.0, 1905.0)
    assert veh.t_max == pytest.approx(t_max, rel=1e-12)
    assert opt["rho1"] == pytest.approx(0.3 * t_max, rel=1e-12) and opt["rho2"] == pytest.approx(0.8 * t_max, rel=1e-12)
    assert opt["alpha"] == pytest.approx(1.0 / (225.0 * c["planet"].g_e * math.cos(math.radians(27.0))), rel=1e-12)
    assert c["r0"] == (2000.0, 0.0, 1500.0) and c["v0"] == (100.0, 0.0, -75.0) and opt["glide_slope_deg"] == 4.0


def test_ap07_fixed_tf_81_golden(ap07):
    """AP07's example at t_f = 81 s fixed, glide slope: 399.75 kg (code 1) and 399.84 kg (code 2)
    (reference-values.md, fuel-optimal reference table, row "t_f = 81 s fixed")."""
    c, prob = ap07
    res = prob.solve(c["r0"], c["v0"], c["m0"], 81.0)
    assert res.status == OPTIMAL, res.reason
    for golden in (399.75, 399.84):
        assert _near(res.fuel_used_kg, golden), (res.fuel_used_kg, golden)


def test_ap07_free_tf_golden(ap07_free):
    """AP07's example, free t_f, glide slope: 398.59 kg at 77.66 s (code 1) and 398.74 kg at 78 s
    (code 2, 1 s grid) (reference-values.md, fuel-optimal reference table, row "free t_f, glide slope")."""
    res = ap07_free
    assert res.status == OPTIMAL, res.reason
    for fuel, tf in ((398.59, 77.66), (398.74, 78.0)):
        assert _near(res.fuel_used_kg, fuel), (res.fuel_used_kg, fuel)
        assert abs(res.tf_s - tf) <= TF_TOL_S, (res.tf_s, tf)


def test_ap07_no_state_constraints_golden(ap07):
    """AP07's example without state constraints (no glide slope, no ground), free t_f: 388.16 kg at
    72.32 s (code 1) (reference-values.md, fuel-optimal reference table, row "no state constraints")."""
    c, _ = ap07
    opts = {k: v for k, v in c["options"].items() if k != "glide_slope_deg"}
    res = LCVXProblem(c["vehicle"], c["planet"], n_nodes=100, **opts).solve_free_tf(c["r0"], c["v0"], c["m0"])
    assert res.status == OPTIMAL, res.reason
    assert _near(res.fuel_used_kg, 388.16), res.fuel_used_kg
    assert abs(res.tf_s - 72.32) <= TF_TOL_S, res.tf_s


def test_paper_nominal_golden(nominal_none_100):
    """The paper's nominal state and vehicle (T_max = 31 kN), no terrain: 341.683 kg at t_f = 100 s and
    249.265 kg at the optimal t_f of 43.22 s (code 1, re-linearised) (reference-values.md, paragraph
    "Paper's nominal state with the paper's vehicle")."""
    prob, fixed = nominal_none_100
    assert fixed.status == OPTIMAL, fixed.reason
    assert _near(fixed.fuel_used_kg, 341.683), fixed.fuel_used_kg
    free = prob.solve_free_tf(NOMINAL_R0, NOMINAL_V0, M0)
    assert free.status == OPTIMAL, free.reason
    assert _near(free.fuel_used_kg, 249.265), free.fuel_used_kg
    assert abs(free.tf_s - 43.22) <= TF_TOL_S, free.tf_s


# ------------------------------------------------------------------ AP07
def test_ap07_free_final_time(ap07_free):
    res = ap07_free
    assert res.status == OPTIMAL, res.reason
    assert res.fuel_used_kg <= 400.0 + 1e-6  # the 1505 kg dry mass leaves 400 kg of fuel
    assert res.tf_search["tf_min_s"] < res.tf_s
    assert res.converged and res.fuel_change_kg < 1e-3
    assert res.lossless_gap < 1e-6
    assert res.thrust_bound_violation < 1e-3  # [N], both bounds, whole intervals
    assert res.dynamics_residual < 1e-3
    thrust = res.sigma * res.m[:-1]
    c = ap07_case()
    assert thrust.min() >= c["options"]["rho1"] - 1e-3
    assert thrust.max() <= c["options"]["rho2"] + 1e-3
    # glide slope at every node
    tan_gs = math.tan(math.radians(4.0))
    assert np.all(res.r[:, 2] >= tan_gs * np.hypot(res.r[:, 0], res.r[:, 1]) - 1e-6)


def test_ap07_free_tf_is_minimum(ap07, ap07_free):
    c, prob = ap07
    for dt in (-1.0, 1.0):
        other = prob.solve(c["r0"], c["v0"], c["m0"], ap07_free.tf_s + dt, verify=False)
        if other.ok:
            assert other.fuel_used_kg >= ap07_free.fuel_used_kg - 1e-3


def test_min_feasible_tf_bisection(ap07):
    c, prob = ap07
    tmin = prob.min_feasible_tf(c["r0"], c["v0"], c["m0"], tol=0.05)
    assert prob.solve(c["r0"], c["v0"], c["m0"], tmin, verify=False).ok
    low = prob.solve(c["r0"], c["v0"], c["m0"], tmin - 0.5, verify=False)
    assert low.status == INFEASIBLE and "infeasible" in low.reason


# ------------------------------------------------------------ nominal case
def test_problem_is_dpp_and_lossless(nominal_none_100):
    prob, res = nominal_none_100
    assert prob.problem.is_dpp()
    assert res.status == OPTIMAL
    assert res.lossless_gap < 1e-6
    assert res.max_thrust_n <= 31000.0 + 1e-3
    assert res.thrust_bound_violation < 1e-3
    assert res.dynamics_residual < 1e-3
    assert np.allclose(res.r[-1], 0.0, atol=1e-6) and np.allclose(res.v[-1], 0.0, atol=1e-6)


def test_relinearisation_converges(nominal_none_100):
    _, res = nominal_none_100
    assert res.converged
    assert res.fuel_change_kg < 1e-3
    assert abs(res.fuel_history[-1] - res.fuel_history[-2]) < 1e-3
    # known pitfall: the single expansion about AP07's max-burn profile burns far more
    assert res.fuel_history[0] - res.fuel_history[-1] > 50.0
    assert res.iterations == len(res.fuel_history) >= 2


def test_resolve_reuses_problem(nominal_none_100):
    prob, res = nominal_none_100
    again = prob.solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0)
    assert again.fuel_used_kg == pytest.approx(res.fuel_used_kg, abs=1e-6)
    other = prob.solve(NOMINAL_R0, NOMINAL_V0, 1800.0, 100.0)
    assert other.ok and other.m[0] == pytest.approx(1800.0)


def test_grid_refinement_converges(nominal50, nominal_none_100):
    f25 = LCVXProblem(Vehicle(), Planet(), n_nodes=25).solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0, verify=False)
    f50 = nominal50["none"].solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0, verify=False)
    f100 = nominal_none_100[1]
    d1 = abs(f50.fuel_used_kg - f25.fuel_used_kg)
    d2 = abs(f100.fuel_used_kg - f50.fuel_used_kg)
    assert d2 < d1
    assert d2 < 0.1  # kg


def test_two_solvers_agree():
    c = ap07_case()
    fuels = {}
    for solver in ("CLARABEL", "SCS"):
        prob = LCVXProblem(c["vehicle"], c["planet"], n_nodes=50, solver=solver, **c["options"])
        res = prob.solve(c["r0"], c["v0"], c["m0"], 78.0, verify=False)
        assert res.status == OPTIMAL, res.reason
        fuels[solver] = res.fuel_used_kg
    assert fuels["SCS"] == pytest.approx(fuels["CLARABEL"], rel=1e-3)


def test_terrain_variants_ordering(nominal50):
    res = {m: p.solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0) for m, p in nominal50.items()}
    for m, r in res.items():
        assert r.status == OPTIMAL, (m, r.reason)
    tol = 1e-3  # kg: the re-linearisation tolerance
    # none is a relaxation of both; exact (search started from the convex solution) is no worse than convex
    assert res["none"].fuel_used_kg <= res["convex"].fuel_used_kg + tol
    assert res["none"].fuel_used_kg <= res["exact"].fuel_used_kg + tol
    assert res["exact"].fuel_used_kg <= res["convex"].fuel_used_kg + tol
    assert res["convex"].min_terrain_clearance_m >= -1e-6
    assert res["exact"].min_terrain_clearance_m >= -1e-6
    assert len(res["exact"].switch_nodes) == 2


def test_exact_terrain_active_case(nominal50):
    # Monte Carlo state 17 (CORNER_CUTS below) at its optimal t_f: the terrain-free optimum cuts a corner
    r0, v0, tf = CORNER_CUTS[2]
    free = nominal50["none"].solve(r0, v0, M0, tf)
    exact = nominal50["exact"].solve(r0, v0, M0, tf)
    assert free.ok and nominal50["exact"].interval_switches(free.r, free.v, tf) is None
    assert exact.status == OPTIMAL, exact.reason
    assert exact.min_terrain_clearance_m >= -1e-6 and exact.min_path_clearance_m >= -PATH_TOL
    assert exact.fuel_used_kg > free.fuel_used_kg + 0.05
    # 20 m above the plateau 100 m outside its edge, falling at 24 m/s: even the full thrust upwards
    # (net 12.6 m/s^2) lets it sink below 1000 m after 1.23 s, 74 m short of the edge at 60 m/s; the
    # node-wise constraints used to step over the corner, the interval-wise ones see the infeasibility
    r0, v0 = (1100.0, 0.0, 1020.0), (-60.0, 0.0, -24.0)
    assert nominal50["exact"].solve(r0, v0, M0, 60.0).status == INFEASIBLE
    conv = nominal50["convex"].solve(r0, v0, M0, 60.0)
    assert conv.status == INFEASIBLE and "convex terrain bound" in conv.reason


# Monte Carlo state 263 of CampaignConfig(n=300, seed=0): 452 m above the 1000 m plateau, falling at
# 109 m/s and moving outwards; every law of the campaign flies through the terrain from it.
STATE_263 = (
    (1394.3918070049747, -699.1937795160474, 1452.0783116347302),
    (24.870607315374684, -16.146980037037853, -109.40679300362076),
)


def test_exact_terrain_infeasible_state_is_genuine():
    r0, v0 = STATE_263
    terrain = Terrain()
    # Upper envelope of the altitude: the whole thrust upwards at the maximum burn (any other
    # thrust program has less upward acceleration, T_max / m(t) with m(t) >= the max-burn mass).
    veh, pl = Vehicle(), Planet()
    x = ca.MX.sym("x", 3)  # r_z, v_z, m
    rdot, vdot, mdot = point_mass_rhs(
        ca.vertcat(0, 0, x[0]),
        ca.vertcat(0, 0, x[1]),
        x[2],
        ca.DM([0, 0, veh.t_max]),
        ca.DM(pl.gravity),
        veh.isp,
        pl.g_e,
    )
    rhs = ca.Function("rhs", [x], [ca.vertcat(rdot[2], vdot[2], mdot)])
    sol = solve_ivp(
        lambda t, y: np.asarray(rhs(y)).ravel(),
        (0.0, 20.0),
        [r0[2], v0[2], M0],
        rtol=1e-10,
        atol=1e-10,
        dense_output=True,
    )
    ts = np.linspace(0.0, 20.0, 2001)
    z_env = sol.sol(ts)[0]
    assert z_env.min() < terrain.heights[-1] - 5.0  # the envelope dips ~11 m below the plateau
    exact = LCVXProblem(veh, pl, n_nodes=100, terrain_mode="exact")
    res = exact.solve(r0, v0, M0, 100.0)
    assert res.status == INFEASIBLE
    # On a coarse grid (t_f = 515.7 s: 5.2 s between nodes) node-wise terrain constraints let the nodes
    # step over the plateau's corner (an 'optimum' whose path went 20.5 m into the terrain); with every
    # interval's arc kept in its piece the coarse grid is infeasible too, as the envelope says.
    assert exact.solve(r0, v0, M0, 515.7).status == INFEASIBLE


# Monte Carlo states 233, 142, 17 of CampaignConfig(n=300, seed=0) and their free-t_f optimal times: with
# node-wise terrain constraints their references crossed a step corner between nodes (by 52.6, 46.3 and
# 35.2 m, found by min_path_clearance_m).
CORNER_CUTS = [
    (
        (-5863.518587940109, -1433.2100777800094, 2513.2310380426375),
        (-31.91656745538966, 9.04754949011224, -113.13000118063046),
        65.08,
    ),
    (
        (5393.49284220954, -7.467666845187519, 2182.4397435166566),
        (-43.675970346972036, -8.59544368224937, -56.577622889500205),
        55.95,
    ),
    (
        (3672.906094135863, -1378.166732348369, 2643.2188090991376),
        (-137.03651671414636, 63.26668762254574, -79.49448352699545),
        33.91,
    ),
]
#: [m] The control points of the solved intervals lie in their pieces to ~1e-12 m; the path
#: re-integrated by CVODES at PATH_SUBSTEPS points per interval drifts from the exact arc by a few
#: 1e-6 m (measured up to 3.9e-6 m on these states), so the path clearance is checked to 1e-5 m.
PATH_TOL = 1e-5


@pytest.fixture(scope="module")
def exact100():
    return LCVXProblem(Vehicle(), Planet(), n_nodes=100, terrain_mode="exact")


@pytest.mark.parametrize("r0, v0, tf", CORNER_CUTS)
def test_exact_terrain_clears_the_whole_path(exact100, r0, v0, tf):
    res = exact100.solve(r0, v0, M0, tf)
    assert res.status == OPTIMAL, res.reason
    assert res.min_terrain_clearance_m >= -1e-6
    assert res.min_path_clearance_m >= -PATH_TOL
    assert res.dynamics_residual < 1e-3
    # every interval's control points in a descending piece sequence, to the solver's tolerance
    assert exact100.interval_switches(res.r, res.v, tf, tol=1e-6) is not None
    free = _twin_none(exact100).solve(r0, v0, M0, tf, verify=False)
    assert free.ok and exact100.interval_switches(free.r, free.v, tf) is None  # the terrain is active
    assert res.fuel_used_kg > free.fuel_used_kg


def _twin_none(prob):
    return twin(prob, "none")


def test_interval_switches_sees_between_the_nodes():
    # hand-made path over the default terrain (steps of 500 m at 600 m, 1000 m at 1000 m); dt = 1 s
    prob = LCVXProblem(Vehicle(), Planet(), n_nodes=4, terrain_mode="exact")
    r = np.array([(1100, 0, 1100), (950, 0, 1010), (700, 0, 600), (550, 0, 520), (0, 0, 0)], float)
    v = np.array([(-100, 0, -100), (-200, 0, -200), (-100, 0, -100), (-400, 0, -400), (0, 0, 0)], float)
    assert np.min(terrain_clearance(Terrain())(r)) >= 0.0
    # above the plateau, then inside |q| <= 1000 above 500 m from node 1, inside |q| <= 600 from node 3
    assert prob.interval_switches(r, v, 4.0) == (1, 3)
    # same nodes, but falling steeply at node 0: the first arc dips below 1000 m while still outside q = 1000
    v[0] = (0, 0, -500)
    assert prob.interval_switches(r, v, 4.0) is None
    assert prob.problem.is_dpp()


def test_path_clearance_on_a_fine_grid(nominal50):
    res = nominal50["exact"].solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0)
    assert res.status == OPTIMAL, res.reason
    assert res.min_path_clearance_m <= res.min_terrain_clearance_m
    assert res.min_path_clearance_m >= -PATH_TOL
    assert math.isnan(nominal50["none"].solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0).min_path_clearance_m)


def test_convex_terrain_lines_conservative():
    for terrain in (Terrain(), Terrain(heights=(100.0, 900.0, 1000.0), widths=(500.0, 700.0, 2000.0))):
        lines = convex_terrain_lines(terrain)
        q = np.linspace(0.0, 3 * terrain.widths[-1], 20001)
        f = np.max([s * q + b for s, b in lines], axis=0)
        assert np.all(f >= terrain_height(q, terrain) - 1e-9)
        assert f[0] <= 1e-12
        for w, h in zip(terrain.widths, terrain.heights):
            assert max(s * w + b for s, b in lines) >= h - 1e-9


# ------------------------------------------------------------ energy optimum
def _ogl_positions(r0, v0, tf, t_eval, g):
    r, v, tg = ca.SX.sym("r", 3), ca.SX.sym("v", 3), ca.SX.sym("tg")
    acc = ca.Function("a", [r, v, tg], [zem_zev_acceleration(r, v, ca.DM(g), tg)])

    def rhs(t, x):
        a = np.asarray(acc(x[:3], x[3:], tf - t)).ravel()
        return np.concatenate([x[3:], a + g])

    sol = solve_ivp(
        rhs, (0.0, t_eval[-1]), np.concatenate([r0, v0]), t_eval=t_eval, method="DOP853", rtol=1e-11, atol=1e-9
    )
    assert sol.success
    return sol.y[:3].T


def test_energy_optimal_matches_zem_zev():
    g = np.array(Planet().gravity)
    r0, v0, tf = np.array(NOMINAL_R0), np.array(NOMINAL_V0), 100.0
    errs = {}
    for n in (50, 100):
        e = energy_optimal(r0, v0, tf, n_nodes=n)
        assert e.status == OPTIMAL
        t = e.t[:-1]  # closed-loop OGL is singular at t_go = 0; the last node is the target anyway
        errs[n] = np.max(np.abs(_ogl_positions(r0, v0, tf, t, g) - e.r[:-1]))
    # The ZOH optimum converges to the linear-in-time OGL acceleration as O(dt^2):
    # halving dt must divide the error by ~4, and at dt = 1 s it is below 0.1 m
    # (4e-5 of the 2.5 km path).
    assert 3.5 < errs[50] / errs[100] < 4.5
    assert errs[100] < 0.1


# ------------------------------------------------------------ infeasibility
def test_infeasible_cases_return_status(nominal50):
    short = nominal50["none"].solve(NOMINAL_R0, NOMINAL_V0, M0, 10.0)
    assert short.status == INFEASIBLE and "t_f = 10" in short.reason
    weak = LCVXProblem(Vehicle(t_max=5000.0), Planet(), n_nodes=25).solve(NOMINAL_R0, NOMINAL_V0, M0, 100.0)
    assert weak.status == INFEASIBLE and "cannot hover" in weak.reason
    gs = LCVXProblem(Vehicle(), Planet(), n_nodes=25, glide_slope_deg=4.0)
    low = gs.solve((2000.0, 0.0, 50.0), (0.0, 0.0, 0.0), M0, 60.0)
    assert low.status == INFEASIBLE and "glide slope" in low.reason
    c = ap07_case()
    ap = LCVXProblem(c["vehicle"], c["planet"], n_nodes=25, **c["options"]).solve(c["r0"], c["v0"], c["m0"], 120.0)
    assert ap.status == INFEASIBLE and ap.reason
    json.dumps(ap.to_dict())


def test_result_to_dict_is_json(nominal_none_100):
    _, res = nominal_none_100
    d = res.to_dict()
    text = json.dumps(d)
    for key in ("status", "fuel_used_kg", "tf_s", "max_thrust_n", "lossless_gap", "iterations"):
        assert key in d
    assert json.loads(text)["status"] == OPTIMAL
    assert len(json.loads(json.dumps(res.to_dict(arrays=True)))["r"]) == 101


# ------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "kwargs",
    [
        dict(rho1=40000.0),
        dict(rho1=-1.0),
        dict(n_nodes=0),
        dict(n_nodes=-5),
        dict(solver="NOT_A_SOLVER"),
        dict(terrain_mode="bumpy"),
        dict(rho2=float("nan")),
        dict(glide_slope_deg=95.0),
        dict(min_altitude=10.0),
    ],
)
def test_bad_problem_options(kwargs):
    with pytest.raises(ConfigError):
        LCVXProblem(Vehicle(), Planet(), **kwargs)


@pytest.mark.parametrize(
    "args",
    [
        (NOMINAL_R0, NOMINAL_V0, M0, 0.0),
        (NOMINAL_R0, NOMINAL_V0, M0, -3.0),
        (NOMINAL_R0, NOMINAL_V0, -1.0, 100.0),
        (NOMINAL_R0, NOMINAL_V0, 0.0, 100.0),
        ((float("nan"), 0.0, 1000.0), NOMINAL_V0, M0, 100.0),
        (NOMINAL_R0, (0.0, float("inf"), 0.0), M0, 100.0),
        (NOMINAL_R0, NOMINAL_V0, M0, float("nan")),
        ((1.0, 2.0), NOMINAL_V0, M0, 100.0),
    ],
)
def test_bad_solve_inputs(nominal50, args):
    with pytest.raises(ConfigError):
        nominal50["none"].solve(*args)


def test_solve_reference_one_shot():
    res = solve_reference(NOMINAL_R0, NOMINAL_V0, M0, 100.0, n_nodes=25)
    assert res.status == OPTIMAL and res.iterations >= 2
    with pytest.raises(ConfigError):
        energy_optimal(NOMINAL_R0, NOMINAL_V0, -1.0)


def test_solved_statuses_are_cvxpy_s():
    """lcvx.common names cvxpy's statuses as text (so that the command line's parser does not import cvxpy)."""
    import cvxpy as cp

    from mss_casadi.lcvx.common import SOLVED

    assert SOLVED == (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
