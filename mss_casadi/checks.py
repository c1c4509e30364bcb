"""Mechanical checks of the paper's Lyapunov derivations and stability conditions (Secs. 3-4, appendix).

Every check differentiates the project's own expressions with CasADi (the
Jacobian along the flow, the partial in t included) and compares the result
with the paper's printed equation at many random points, or evaluates the
paper's inequality there. The flow is eq. (dynamics) with a_c the law's
command, built from :func:`~mss_casadi.dynamics.point_mass_rhs`, and a free
perturbation a_p (no lag, clip or thrust error: the derivations assume none).

The expressions under test come from a :class:`Model` (by default the
project's ``guidance``, ``barriers`` and ``dynamics`` functions); replace one
field to inject a variant, e.g. a wrong sign in s2, and the checks that depend
on it fail.

The project's MSS-OTALG uses sat(s2 / eps) where the paper writes sgn(s2):
identities against eqs. (V2dotAcc), (V2dotSubbed) and (V2dotFin) put the same
sat term on both sides (they are identities about the other terms).

The second half evaluates the sliding-gain condition eq. (Phi_i(initial)),
the PFTS conditions eq. (L), eq. (M), the settling-time bound
eq. (settlingTimeComps) and the residual set eq. (residualSet) of Lemma 2
along simulated trajectories (:func:`evaluate_pfts`). Those are findings, not
pass/fail identities.

Equation labels are those of ``mss-otalg.tex``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from . import barriers, dynamics, guidance
from .config import Config
from .errors import ConfigError

__all__ = [
    "REL_TOL",
    "CheckResult",
    "Model",
    "SamplePoints",
    "sample_points",
    "CHECKS",
    "run_checks",
    "pfts_L",
    "pfts_M",
    "pfts_constant",
    "settling_time_bound",
    "comparison_coefficients",
    "lemma_settling_time",
    "lemma_residual_bound",
    "phi_initial_margin",
    "PFTSRun",
    "evaluate_trajectory",
    "evaluate_pfts",
    "scan_pfts_parameters",
    "table1_initial_states",
    "P1_GRID",
    "PFTSEvaluation",
    "markdown_report",
    "CONDITIONS",
    "THETA_GRID",
]

#: Relative tolerance of every residual test.
REL_TOL = 1e-9
#: Tolerance of the CVODES comparison, relative to |s1(0)|.
CVODES_TOL = 1e-9
#: Lambda values at which eq. (V2dotFin) is checked (README, deviation 3).
FIN_LAMBDAS = (2.0, 3.0, 1.5, 2.5, 4.0)
#: Grids scanned for the PFTS constants p1 > 1 and theta in (0, 1) (the paper leaves them free).
P1_GRID = (1.1, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0)
THETA_GRID = (0.1, 0.25, 0.5, 0.75, 0.9)
AXES = "xyz"


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class CheckResult:
    """Outcome of one check.

    ``passed`` says whether the identity or inequality holds on the sample
    (largest relative residual <= :data:`REL_TOL`); ``expected`` whether the
    paper and the README deviations say it should. A check whose ``passed``
    differs from ``expected`` is a defect in the project's expressions.
    """

    name: str
    equation: str
    passed: bool
    max_residual: float
    conditions: str
    details: dict = field(default_factory=dict)
    expected: bool = True
    kind: str = "identity"
    """"identity", "inequality", "integration" or "hypothesis"."""

    @property
    def as_expected(self) -> bool:
        return self.passed == self.expected

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["as_expected"] = self.as_expected
        return d


@dataclass(frozen=True)
class Model:
    """The project's expressions under test. Replace a field to check a variant."""

    sliding_surfaces: Callable = guidance.sliding_surfaces
    guidance_expressions: Callable = guidance.guidance_expressions
    time_to_go: Callable = guidance.time_to_go
    saturation: Callable = guidance.saturation
    sliding_gain: Callable = guidance.sliding_gain
    point_mass_rhs: Callable = dynamics.point_mass_rhs
    divert_term: Callable = barriers.divert_term
    critical_distance: Callable = barriers.critical_distance


# ------------------------------------------------------------------ sampling
@dataclass(frozen=True)
class SamplePoints:
    """Random points (columns): t, r (3), v (3), m, a_p (3), over realistic ranges."""

    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    m: np.ndarray
    a_p: np.ndarray
    seed: int

    @property
    def n(self) -> int:
        return self.t.size

    def args(self) -> list[np.ndarray]:
        return [self.t[None, :], self.r, self.v, self.m[None, :], self.a_p]


def sample_points(cfg: Config, n: int = 2000, seed: int = 6) -> SamplePoints:
    """|x|, |y| <= 3000 m, z in (0, 3000] m, |v_i| <= 200 m/s, t_go in (t_go_min, t_f), |a_p,i| <= a_pmax.

    Half the t_go values are uniform, half log-uniform (to cover t_go -> 0).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 10:
        raise ConfigError(f"number of sample points = {n!r} must be an integer >= 10; e.g. 2000")
    rng = np.random.Generator(np.random.PCG64(seed))
    t_f, t_min = cfg.scenario.t_f, cfg.simulation.t_go_min
    u = rng.uniform(0.0, 1.0, n)
    half = n // 2
    t_go = np.empty(n)
    t_go[:half] = t_min + (t_f - t_min) * (1.0 - u[:half])
    t_go[half:] = t_min * (t_f / t_min) ** (1.0 - u[half:])
    t_go = np.clip(t_go, 2.0 * t_min, t_f)
    r = np.vstack([rng.uniform(-3000, 3000, (2, n)), 3000.0 * (1.0 - rng.uniform(0, 1, (1, n)))])
    v = rng.uniform(-200, 200, (3, n))
    m = rng.uniform(cfg.vehicle.m0 - 500.0, cfg.vehicle.m0, n)
    a_p = rng.uniform(-cfg.a_pmax, cfg.a_pmax, (3, n))
    return SamplePoints(t=t_f - t_go, r=r, v=v, m=m, a_p=a_p, seed=seed)


# ------------------------------------------------------------------ symbolic helpers
class _Syms:
    def __init__(self):
        self.t = ca.SX.sym("t")
        self.r = ca.SX.sym("r", 3)
        self.v = ca.SX.sym("v", 3)
        self.m = ca.SX.sym("m")
        self.a_p = ca.SX.sym("a_p", 3)

    def inputs(self):
        return [self.t, self.r, self.v, self.m, self.a_p]


def _time_derivative(expr, t, states, rates):
    """d expr / dt along x-dot = rates: the Jacobian times the flow plus the partial in t."""
    out = ca.jacobian(expr, t)
    for x, xd in zip(states, rates):
        out = out + ca.jtimes(expr, x, xd)
    return out


def _flow(model: Model, law: str, cfg: Config, s: _Syms, literal_gravity: bool = False):
    """Eq. (dynamics) with a_c = the law's command (T = m a_c) and a free a_p."""
    out = model.guidance_expressions(law, cfg, s.t, s.r, s.v, s.m, literal_gravity=literal_gravity)
    g = ca.DM(cfg.planet.gravity)
    rates = model.point_mass_rhs(s.r, s.v, s.m, s.m * out["a_cmd"], g, cfg.vehicle.isp, cfg.planet.g_e, s.a_p)
    return out, rates


def _with_lambda(cfg: Config, Lambda: float) -> Config:
    return cfg if Lambda == cfg.mss.Lambda else cfg.with_(mss={"Lambda": Lambda})


def _evaluate(inputs, outputs, args, n):
    f = ca.Function("check", inputs, outputs)
    return [np.asarray(x) for x in f.map(n)(*args)]


def _result(name, equation, err, scale, *, expected, conditions, kind="identity", details=None) -> CheckResult:
    rel = np.ravel(err) / np.maximum(np.ravel(scale), 1e-300)
    rel = np.where(np.ravel(err) == 0.0, 0.0, rel)
    worst = float(np.max(rel)) if rel.size else 0.0
    d = {"max_abs_residual": float(np.max(np.ravel(err))), "samples": int(rel.size)}
    d.update(details or {})
    return CheckResult(name, equation, bool(worst <= REL_TOL), worst, conditions, d, expected, kind)


def _s2_scale(s, s2, a_c, g, Lambda, t_go):
    """Size of the terms of s2-dot, times |s2|: the scale of a V2-dot residual."""
    return ca.norm_2(s2) * _s2dot_scale(s, a_c, g, Lambda, t_go)


def _s2dot_scale(s, a_c, g, Lambda, t_go):
    return ca.norm_2(a_c) + ca.norm_2(g) + ca.norm_2(s.a_p) + Lambda / t_go * ca.norm_2(s.v) + Lambda / t_go**2 * ca.norm_2(s.r)


def _surfaces(model: Model, cfg: Config, s: _Syms, Lambda: float):
    t_go = model.time_to_go(s.t, cfg.scenario.t_f, cfg.simulation.t_go_min)
    s1, s2 = model.sliding_surfaces(s.r, s.v, t_go, Lambda)
    return t_go, s1, s2


_RANGES = "|x|,|y| <= 3000 m, z in (0, 3000] m, |v_i| <= 200 m/s, t_go in (0, t_f), |a_p,i| <= a_pmax"


# ------------------------------------------------------------------ Theorem 1
def check_v1_dot(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (V1dotNeg): V1 = s1^T s1 / 2 along r-dot = v = -(Lambda / t_go) s1 gives -(Lambda / t_go) s1^T s1."""
    errs, scales, worst_sign = [], [], -math.inf
    for Lambda in (1.5, 2.0, 3.0, 4.0):
        s = _Syms()
        t_go, s1, _ = _surfaces(model, cfg, s, Lambda)
        v_virtual = -Lambda / t_go * s1
        rates = model.point_mass_rhs(s.r, v_virtual, s.m, ca.DM.zeros(3), ca.DM(cfg.planet.gravity), 1.0, 1.0)
        V1 = 0.5 * ca.dot(s1, s1)
        V1dot = _time_derivative(V1, s.t, [s.r], [rates[0]])
        paper = -Lambda / t_go * ca.dot(s1, s1)
        e, sc, vd = _evaluate(s.inputs(), [ca.fabs(V1dot - paper), ca.fabs(paper), V1dot], pts.args(), pts.n)
        errs.append(e)
        scales.append(sc)
        worst_sign = max(worst_sign, float(np.max(vd)))
    r = _result(
        "v1_dot",
        "V1dotNeg",
        np.concatenate(errs, axis=1),
        np.concatenate(scales, axis=1),
        expected=True,
        conditions="virtual controller s1-dot = -(Lambda/t_go) s1; Lambda in {1.5, 2, 3, 4}; " + _RANGES
        + "; also V1-dot < 0 at every point",
        details={"max_V1_dot": worst_sign, "V1_dot_negative": worst_sign < 0},
    )
    return dataclasses.replace(r, passed=r.passed and worst_sign < 0)


def _s1_closed_form(model: Model, cfg: Config, t, s10, Lambda):
    t_f = cfg.scenario.t_f
    t_go = model.time_to_go(t, t_f, cfg.simulation.t_go_min)
    return t_go, s10 * (t_go / t_f) ** Lambda


def check_s1_closed_form(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (s1,s1dot): s1 = s10 (t_go/t_f)^Lambda solves s1-dot = -(Lambda/t_go) s1, with the printed s1-dot."""
    t_f = cfg.scenario.t_f
    errs, scales = [], []
    for Lambda in (1.5, 2.0, 3.0, 4.0):
        t = ca.SX.sym("t")
        s10 = ca.SX.sym("s10", 3)
        t_go, s1 = _s1_closed_form(model, cfg, t, s10, Lambda)
        ds1 = ca.jacobian(s1, t)
        ode_res = ds1 + Lambda / t_go * s1
        printed = -Lambda / t_f * s10 * (t_go / t_f) ** (Lambda - 1)
        init = ca.substitute(s1, t, 0.0) - s10
        err = ca.vertcat(ca.norm_inf(ode_res), ca.norm_inf(ds1 - printed), ca.norm_inf(init))
        scale = ca.vertcat(ca.norm_inf(ds1) + ca.norm_inf(Lambda / t_go * s1), ca.norm_inf(printed), ca.norm_inf(s10))
        e, sc = _evaluate([t, s10], [err, scale], [pts.t[None, :], pts.r], pts.n)
        errs.append(e)
        scales.append(sc)
    return _result(
        "s1_closed_form",
        "s1,s1dot",
        np.concatenate(errs, axis=1),
        np.concatenate(scales, axis=1),
        expected=True,
        conditions="symbolic: d/dt of the closed form vs the virtual-controller ODE and the printed s1-dot, "
        "and s1(0) = s10; Lambda in {1.5, 2, 3, 4}; s10 = sampled positions, t in (0, t_f)",
    )


def check_s1_cvodes(cfg: Config, pts: SamplePoints, model: Model = Model(), n_states: int = 8) -> CheckResult:
    """Eq. (s1,s1dot) against a CVODES integration of the virtual-controller ODE from t = 0."""
    t_f = cfg.scenario.t_f
    t_end = t_f - 0.1
    grid = np.linspace(0.0, t_end, 201)[1:]
    k = min(n_states, pts.n)
    s10 = pts.r[:, :k]
    errs, scales = [], []
    for Lambda in (1.5, 2.0, 3.0, 4.0):
        t = ca.SX.sym("t")
        x = ca.SX.sym("s1", 3)
        t_go = model.time_to_go(t, t_f, cfg.simulation.t_go_min)
        F = ca.integrator(
            "s1_virtual",
            "cvodes",
            {"t": t, "x": x, "ode": -Lambda / t_go * x},
            0.0,
            grid,
            {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 100000},
        )
        c = ca.SX.sym("s10", 3)
        _, cf = _s1_closed_form(model, cfg, t, c, Lambda)
        closed = ca.Function("closed", [t, c], [cf])
        for j in range(k):
            xs = np.asarray(F(x0=s10[:, j])["xf"])
            ref = np.asarray(closed.map(grid.size)(grid[None, :], np.tile(s10[:, j : j + 1], (1, grid.size))))
            errs.append(np.max(np.abs(xs - ref)))
            scales.append(np.max(np.abs(s10[:, j])))
    return _result(
        "s1_closed_form_cvodes",
        "s1,s1dot",
        np.array(errs),
        np.array(scales),
        expected=True,
        kind="integration",
        conditions=f"CVODES (reltol = abstol = 1e-13) from t = 0 to t_f - 0.1 s, {k} sampled s10, "
        "Lambda in {1.5, 2, 3, 4}; residual relative to max|s10|",
    )


# ------------------------------------------------------------------ Theorem 2
def _s2dot_jacobian(model, cfg, law_cfg, s, literal_gravity=False):
    Lambda = law_cfg.mss.Lambda
    t_go, _, s2 = _surfaces(model, law_cfg, s, Lambda)
    out, rates = _flow(model, "mss-otalg", law_cfg, s, literal_gravity)
    s2dot = _time_derivative(s2, s.t, [s.r, s.v, s.m], list(rates))
    return t_go, s2, out, s2dot


def check_s2_dot(cfg: Config, pts: SamplePoints, model: Model = Model(), *, as_printed: bool = False) -> CheckResult:
    """Eq. (s2dot): s2-dot = a_c + g + (Lambda/t_go) v + (Lambda/t_go^2) r + a_p (a_p outside the bracket).

    ``as_printed``: the paper's form, with a_p inside (Lambda/t_go^2)(r + a_p) (README, deviation 2).
    """
    s = _Syms()
    g = ca.DM(cfg.planet.gravity)
    Lambda = cfg.mss.Lambda
    t_go, s2, out, s2dot = _s2dot_jacobian(model, cfg, cfg, s)
    a_c = out["a_cmd"]
    if as_printed:
        paper = a_c + g + Lambda / t_go * s.v + Lambda / t_go**2 * (s.r + s.a_p)
    else:
        paper = a_c + g + Lambda / t_go * s.v + Lambda / t_go**2 * s.r + s.a_p
    scale = _s2dot_scale(s, a_c, g, Lambda, t_go)
    e, sc = _evaluate(s.inputs(), [ca.norm_inf(s2dot - paper), scale], pts.args(), pts.n)
    return _result(
        "s2_dot_as_printed" if as_printed else "s2_dot",
        "s2dot",
        e,
        sc,
        expected=not as_printed,
        conditions=("paper's printed form, a_p inside (Lambda/t_go^2)(r - r_f + a_p); " if as_printed else "a_p outside the bracket (as in eq. V2dotAcc); ")
        + f"MSS-OTALG flow, Lambda = {Lambda:g}; " + _RANGES,
    )


def check_s2_dot_printed_residual(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """The printed eq. (s2dot) misses s2-dot by exactly (1 - Lambda/t_go^2) a_p."""
    s = _Syms()
    g = ca.DM(cfg.planet.gravity)
    Lambda = cfg.mss.Lambda
    t_go, s2, out, s2dot = _s2dot_jacobian(model, cfg, cfg, s)
    a_c = out["a_cmd"]
    printed = a_c + g + Lambda / t_go * s.v + Lambda / t_go**2 * (s.r + s.a_p)
    predicted = (1.0 - Lambda / t_go**2) * s.a_p
    scale = _s2dot_scale(s, a_c, g, Lambda, t_go) + ca.norm_2(predicted)
    e, sc = _evaluate(s.inputs(), [ca.norm_inf(s2dot - printed - predicted), scale], pts.args(), pts.n)
    return _result(
        "s2_dot_as_printed_residual",
        "s2dot",
        e,
        sc,
        expected=True,
        conditions=f"s2-dot (Jacobian) - printed eq. (s2dot) = (1 - Lambda/t_go^2) a_p; Lambda = {Lambda:g}; " + _RANGES,
    )


def _v2dot(model, law_cfg, s, literal_gravity):
    t_go, s2, out, s2dot = _s2dot_jacobian(model, law_cfg, law_cfg, s, literal_gravity)
    V2 = 0.5 * ca.dot(s2, s2)
    V2dot = _time_derivative(V2, s.t, [s.r, s.v, s.m], list(_flow(model, "mss-otalg", law_cfg, s, literal_gravity)[1]))
    return t_go, s2, out, V2dot


def _sat_term(model, law_cfg, out, s2):
    """-Phi sat(s2/eps): the project's replacement of -Phi sgn(s2), identical on both sides of an identity."""
    return -out["Phi"] * model.saturation(s2, law_cfg.mss.eps)


def check_v2_dot_acc(cfg: Config, pts: SamplePoints, model: Model = Model(), *, literal_gravity: bool = True) -> CheckResult:
    """Eq. (V2dotAcc): V2-dot = s2^T (a_OTALG - Phi sat(s2) + (Lambda/t_go) v + (Lambda/t_go^2) r + a_p).

    It follows from eq. (s2dot) with a_c + g = a_OTALG - Phi sgn(s2), i.e. the
    literal eq. (accMain) (``literal_gravity=True``). With the consistent law
    (a_c = a_OTALG - Phi sat(s2)) the residual is +s2^T g.
    """
    s = _Syms()
    g = ca.DM(cfg.planet.gravity)
    Lambda = cfg.mss.Lambda
    t_go, s2, out, V2dot = _v2dot(model, cfg, s, literal_gravity)
    a_otalg = out["zem_zev"] + out["p"] * t_go**2 / 12.0  # eq. (aOptimal)
    paper = ca.dot(s2, a_otalg + _sat_term(model, cfg, out, s2) + Lambda / t_go * s.v + Lambda / t_go**2 * s.r + s.a_p)
    scale = _s2_scale(s, s2, out["a_cmd"], g, Lambda, t_go)
    e, sc = _evaluate(s.inputs(), [ca.fabs(V2dot - paper), scale], pts.args(), pts.n)
    gres = _evaluate(s.inputs(), [ca.fabs(V2dot - paper - ca.dot(s2, g)), scale], pts.args(), pts.n)
    g_rel = float(np.max(np.ravel(gres[0]) / np.maximum(np.ravel(gres[1]), 1e-300)))
    law = "literal eq. (accMain), a_c = a_OTALG - Phi sat(s2) - g" if literal_gravity else "consistent law a_c = a_OTALG - Phi sat(s2)"
    return _result(
        "v2_dot_acc_literal" if literal_gravity else "v2_dot_acc_consistent",
        "V2dotAcc",
        e,
        sc,
        expected=literal_gravity,
        conditions=f"{law}; sat on both sides; a_OTALG of eq. (aOptimal) (ZEM/ZEV contain g); Lambda = {Lambda:g}; " + _RANGES,
        details={} if literal_gravity else {"max_rel_residual_minus_s2Tg": g_rel, "residual_is_plus_s2Tg": g_rel <= REL_TOL},
    )


def _v2dot_subbed(model, law_cfg, s, out, s2, t_go):
    Lambda = law_cfg.mss.Lambda
    bracket = (Lambda - 6.0) / t_go**2 * s.r + (Lambda - 4.0) / t_go * s.v
    return ca.dot(s2, bracket + s.a_p + out["p"] * t_go**2 / 12.0 + _sat_term(model, law_cfg, out, s2))


def check_v2_dot_subbed(cfg: Config, pts: SamplePoints, model: Model = Model(), *, literal_gravity: bool = False) -> CheckResult:
    """Eq. (V2dotSubbed) against the Jacobian V2-dot, for several Lambda.

    Consistent law: exact. Literal eq. (accMain): fails, and the residual is
    exactly -s2^T g (reported in ``details``).
    """
    g = ca.DM(cfg.planet.gravity)
    errs, scales, gerrs = [], [], []
    lambdas = (1.5, 2.0, 2.5, 3.0, 4.0)
    for Lambda in lambdas:
        c = _with_lambda(cfg, Lambda)
        s = _Syms()
        t_go, s2, out, V2dot = _v2dot(model, c, s, literal_gravity)
        paper = _v2dot_subbed(model, c, s, out, s2, t_go)
        scale = _s2_scale(s, s2, out["a_cmd"], g, Lambda, t_go)
        e, sc, ge = _evaluate(
            s.inputs(), [ca.fabs(V2dot - paper), scale, ca.fabs(V2dot - paper + ca.dot(s2, g))], pts.args(), pts.n
        )
        errs.append(e)
        scales.append(sc)
        gerrs.append(ge)
    E, S, G = (np.concatenate(x, axis=1) for x in (errs, scales, gerrs))
    g_rel = float(np.max(np.ravel(G) / np.maximum(np.ravel(S), 1e-300)))
    law = "literal eq. (accMain) (extra - g)" if literal_gravity else "consistent law (README, deviation 1)"
    return _result(
        "v2_dot_subbed_literal" if literal_gravity else "v2_dot_subbed",
        "V2dotSubbed",
        E,
        S,
        expected=not literal_gravity,
        conditions=f"{law}; sat(s2/eps) on both sides instead of sgn; Lambda in {{1.5, 2, 2.5, 3, 4}}; " + _RANGES,
        details={"max_rel_residual_plus_s2Tg": g_rel, "residual_is_minus_s2Tg": g_rel <= REL_TOL} if literal_gravity else {},
    )


def check_literal_gravity_residual(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Literal eq. (accMain): V2-dot - eq. (V2dotSubbed) = -s2^T g exactly (README, deviation 1)."""
    s = _Syms()
    g = ca.DM(cfg.planet.gravity)
    Lambda = cfg.mss.Lambda
    t_go, s2, out, V2dot = _v2dot(model, cfg, s, True)
    paper = _v2dot_subbed(model, cfg, s, out, s2, t_go)
    scale = _s2_scale(s, s2, out["a_cmd"], g, Lambda, t_go)
    e, sc, gmag = _evaluate(
        s.inputs(), [ca.fabs(V2dot - paper + ca.dot(s2, g)), scale, ca.fabs(ca.dot(s2, g)) / scale], pts.args(), pts.n
    )
    return _result(
        "v2_dot_literal_gravity_residual",
        "V2dotSubbed",
        e,
        sc,
        expected=True,
        conditions=f"literal eq. (accMain); V2-dot - eq. (V2dotSubbed) + s2^T g = 0; Lambda = {Lambda:g}; " + _RANGES,
        details={"median_rel_size_of_s2Tg": float(np.median(gmag))},
    )


def check_v2_dot_fin(cfg: Config, pts: SamplePoints, model: Model = Model(), *, Lambda: float = 2.0) -> CheckResult:
    """Eq. (V2dotFin): V2-dot = ((Lambda-4)/t_go) s2^T s2 + s2^T (p t_go^2/12 - Phi sat(s2) + a_p).

    Holds only for Lambda in {2, 3}; otherwise V2-dot - (V2dotFin) =
    ((Lambda - 6) - (Lambda - 4) Lambda) s2^T r / t_go^2 (README, deviation 3).
    """
    c = _with_lambda(cfg, Lambda)
    g = ca.DM(cfg.planet.gravity)
    s = _Syms()
    t_go, s2, out, V2dot = _v2dot(model, c, s, False)
    fin = (Lambda - 4.0) / t_go * ca.dot(s2, s2) + ca.dot(
        s2, out["p"] * t_go**2 / 12.0 + _sat_term(model, c, out, s2) + s.a_p
    )
    coeff = (Lambda - 6.0) - (Lambda - 4.0) * Lambda
    predicted = coeff * ca.dot(s2, s.r) / t_go**2
    scale = _s2_scale(s, s2, out["a_cmd"], g, Lambda, t_go)
    e, sc, pe = _evaluate(s.inputs(), [ca.fabs(V2dot - fin), scale, ca.fabs(V2dot - fin - predicted)], pts.args(), pts.n)
    p_rel = float(np.max(np.ravel(pe) / np.maximum(np.ravel(sc), 1e-300)))
    return _result(
        f"v2_dot_fin[Lambda={Lambda:g}]",
        "V2dotFin",
        e,
        sc,
        expected=Lambda in (2.0, 3.0),
        conditions=f"consistent law, Lambda = {Lambda:g}; sat(s2/eps) on both sides; " + _RANGES,
        details={
            "residual_coefficient": coeff,
            "max_rel_deviation_from_predicted_residual": p_rel,
            "residual_is_coeff_s2Tr_over_tgo2": p_rel <= REL_TOL,
        },
    )


# ------------------------------------------------------------------ Remark 1, Proposition 1
def _l_constants(cfg: Config):
    b = cfg.barrier
    return float(np.ravel(b.l1)[0]), float(np.ravel(b.l2)[0]), float(np.ravel(b.l3)[0])


def check_d_crit(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (d_crit): d* is a stationary point (a maximum) of p_i, for the paper's and random l1, l2, l3."""
    d = ca.SX.sym("d")
    l1, l2, l3 = ca.SX.sym("l1"), ca.SX.sym("l2"), ca.SX.sym("l3")
    p = model.divert_term(d, l1, l2, l3)
    dp = ca.jacobian(p, d)
    d2p = ca.jacobian(dp, d)
    dstar = model.critical_distance(l1, l2)
    outs = []
    for sign in (1.0, -1.0):
        at = lambda e: ca.substitute(e, d, sign * dstar)  # noqa: E731
        outs += [ca.fabs(at(dp)), ca.fabs(at(p)) / dstar, sign * at(d2p)]
    F = ca.Function("dcrit", [l1, l2, l3], outs)
    rng = np.random.Generator(np.random.PCG64(pts.seed + 1))
    L = np.vstack([np.r_[_l_constants(cfg)[0], rng.uniform(0.1, 10.0, 49)],
                   np.r_[_l_constants(cfg)[1], rng.uniform(100.0, 20000.0, 49)],
                   np.r_[_l_constants(cfg)[2], rng.uniform(1.0, 1000.0, 49)]])
    res = [np.asarray(x).ravel() for x in F.map(L.shape[1])(L[0:1], L[1:2], L[2:3])]
    err = np.concatenate([res[0], res[3]])
    scale = np.concatenate([res[1], res[4]])
    curv_ok = bool(np.all(res[2] < 0) and np.all(res[5] < 0))  # p''(d*) < 0 and p''(-d*) > 0
    # |p| at d* against a fine grid, paper's constants
    l1p, l2p, l3p = _l_constants(cfg)
    grid = np.linspace(0.0, 3000.0, 300001)
    pgrid = np.abs(np.asarray(ca.Function("p", [d], [model.divert_term(d, l1p, l2p, l3p)]).map(grid.size)(grid[None, :])).ravel())
    dstar_p = float(model.critical_distance(l1p, l2p))
    p_max = float(model.divert_term(dstar_p, l1p, l2p, l3p))
    grid_ok = bool(np.max(pgrid) <= p_max * (1 + 1e-12))
    r = _result(
        "d_crit_stationary",
        "d_crit",
        err,
        scale,
        expected=True,
        conditions="dp/dd at d = +-d* relative to |p(d*)|/d*; the paper's (l1, l2, l3) and 49 random "
        "(l1 in [0.1, 10], l2 in [100, 2e4], l3 in [1, 1000]); second derivative and a grid on [0, 3000] m",
        details={"d_star_m": dstar_p, "p_max": p_max, "extremum_of_p (max at +d*, min at -d*)": curv_ok, "grid_max_at_d_star": grid_ok},
    )
    return dataclasses.replace(r, passed=r.passed and curv_ok and grid_ok)


def _remark1_syms(model: Model, cfg: Config):
    d, t_go = ca.SX.sym("d"), ca.SX.sym("t_go")
    l1, l2, l3 = ca.SX.sym("l1"), ca.SX.sym("l2"), ca.SX.sym("l3")
    p = model.divert_term(d, l1, l2, l3)
    jac = ca.jacobian(p * t_go**2 / 12.0, d)
    D = d * d + l1
    Gamma = l2 * l3 * ca.exp(-l2 / D) / D**2
    bracket = [1.0, -4.0 * d * d / D, 2.0 * l2 * d * d / D**2]
    paper = Gamma * (bracket[0] + bracket[1] + bracket[2]) * t_go**2 / 12.0
    scale = Gamma * sum(ca.fabs(b) for b in bracket) * t_go**2 / 12.0
    return [d, t_go, l1, l2, l3], jac, paper, scale


def _remark1_args(cfg: Config, pts: SamplePoints, model: Model, outside_dstar: bool):
    rng = np.random.Generator(np.random.PCG64(pts.seed + 2))
    n = pts.n
    l1p, l2p, l3p = _l_constants(cfg)
    l1 = np.where(np.arange(n) < n // 2, l1p, rng.uniform(0.1, 10.0, n))
    l2 = np.where(np.arange(n) < n // 2, l2p, rng.uniform(100.0, 20000.0, n))
    l3 = np.where(np.arange(n) < n // 2, l3p, rng.uniform(1.0, 1000.0, n))
    dstar = np.array([float(model.critical_distance(a, b)) for a, b in zip(l1, l2)]) if outside_dstar else np.ones(n)
    lo = dstar * (1.0 + 1e-6) if outside_dstar else np.ones(n)
    mag = lo * (3000.0 / lo) ** rng.uniform(0.0, 1.0, n)
    d = mag * rng.choice([-1.0, 1.0], n)
    t_go = cfg.scenario.t_f - pts.t
    return [d[None, :], t_go[None, :], l1[None, :], l2[None, :], l3[None, :]]


def check_remark1_derivative(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Remark 1: d(p_i t_go^2/12)/d d_i = Gamma [1 - 4d^2/(d^2+l1) + 2 l2 d^2/(d^2+l1)^2] t_go^2/12."""
    syms, jac, paper, scale = _remark1_syms(model, cfg)
    e, sc = _evaluate(syms, [ca.fabs(jac - paper), scale], _remark1_args(cfg, pts, model, False), pts.n)
    return _result(
        "remark1_divert_derivative",
        "rem:analysisOfDivTerm",
        e,
        sc,
        expected=True,
        conditions="|d| log-uniform in [1, 3000] m, both signs; half the points the paper's l1, l2, l3, half random; t_go in (0, t_f)",
    )


def check_remark1_decreasing(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Remark 1: the derivative is negative for all |d_i| > d* (|p_i| decreases as |d_i| grows)."""
    syms, jac, paper, scale = _remark1_syms(model, cfg)
    e, sc = _evaluate(syms, [ca.fmax(jac, 0.0), scale], _remark1_args(cfg, pts, model, True), pts.n)
    return _result(
        "remark1_decreasing_beyond_d_star",
        "rem:analysisOfDivTerm",
        e,
        sc,
        expected=True,
        kind="inequality",
        conditions="d* < |d| <= 3000 m (both signs; p_i is odd, its derivative even); paper's and random l1, l2, l3; "
        "residual = positive part of the Jacobian",
    )


def check_divert_bound(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Proposition 1: |p_i| t_go^2/12 <= p_max t_go^2/12 -> 0 as t_go -> 0 (p_max = |p(d*)|)."""
    s = _Syms()
    l1, l2, l3 = _l_constants(cfg)
    p_max = model.divert_term(model.critical_distance(l1, l2), l1, l2, l3)
    t_go = model.time_to_go(s.t, cfg.scenario.t_f, cfg.simulation.t_go_min)
    out = model.guidance_expressions("mss-otalg", cfg, s.t, s.r, s.v, s.m)
    bound = p_max * t_go**2 / 12.0
    e, sc = _evaluate(s.inputs(), [ca.mmax(ca.fabs(out["divert"]) - bound), bound], pts.args(), pts.n)
    e = np.maximum(e, 0.0)
    return _result(
        "prop1_divert_bound",
        "thm:DurationOfDivertMan",
        e,
        sc,
        expected=True,
        kind="inequality",
        conditions="MSS-OTALG divert term at sampled states; " + _RANGES,
        details={"p_max": float(p_max), "bound_at_t_go_min": float(p_max) * cfg.simulation.t_go_min**2 / 12.0},
    )


# ------------------------------------------------------------------ sliding gain (Theorem 2, Sec. 4)
def phi_initial_margin(Phi, divert, a_p):
    """Phi_i - |p_i t_go^2/12 + a_p,i|: eq. (Phi_i(initial)) holds where this is >= 0."""
    return Phi - ca.fabs(divert + a_p)


def check_phi_initial_sufficient(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (Phi_i(initial)): Phi_i >= |p_i t_go^2/12 + a_p,i| makes s2i (p_i t_go^2/12 - Phi_i sgn s2i + a_p,i) <= 0."""
    s2, P, ap, u = (ca.SX.sym(n) for n in ("s2", "P", "ap", "u"))
    Phi = ca.fabs(P + ap) * (1.0 + u)
    eps = cfg.mss.eps
    term = s2 * (P - Phi * model.saturation(s2, eps) + ap)
    scale = ca.fabs(s2) * (ca.fabs(P) + ca.fabs(ap) + Phi)
    rng = np.random.Generator(np.random.PCG64(pts.seed + 3))
    n = pts.n
    mag = eps * (200.0 / eps) ** rng.uniform(0, 1, n)
    args = [
        (mag * rng.choice([-1.0, 1.0], n))[None, :],
        rng.uniform(-10.0, 10.0, (1, n)),
        rng.uniform(-cfg.a_pmax, cfg.a_pmax, (1, n)),
        rng.uniform(0.0, 1.0, (1, n)),
    ]
    e, sc = _evaluate([s2, P, ap, u], [ca.fmax(term, 0.0), scale], args, n)
    inside = [np.array([[x * eps * 0.5 for x in rng.uniform(-1, 1, n)]]), args[1], args[2], args[3]]
    ei, sci = _evaluate([s2, P, ap, u], [ca.fmax(term, 0.0), scale], inside, n)
    return _result(
        "phi_initial_sufficient",
        "Phi_i(initial)",
        e,
        sc,
        expected=True,
        kind="inequality",
        conditions=f"|s2i| >= eps = {eps:g} (where sat = sgn); Phi_i = |P + a_p,i| (1 + u), u in [0, 1]; "
        "|P| <= 10 m/s^2, |a_p,i| <= a_pmax",
        details={"fraction_violated_inside_boundary_layer": float(np.mean(np.ravel(ei) > 0))},
    )


def check_phi_final(cfg: Config, pts: SamplePoints, model: Model = Model(), *, k1: float = 1.0, k2: float = 1.0) -> CheckResult:
    """Sec. 4: with k1 = k2 = 1 the gain of eq. (phi_i_FINAL) satisfies eq. (Phi_i(initial)) for |a_p,i| <= a_pmax."""
    c = cfg.with_(mss={"k1": k1, "k2": k2})
    s = _Syms()
    out = model.guidance_expressions("mss-otalg", c, s.t, s.r, s.v, s.m)
    margin = phi_initial_margin(out["Phi"], out["divert"], s.a_p)
    scale = out["Phi"] + ca.fabs(out["divert"]) + ca.fabs(s.a_p)
    e, sc, mg = _evaluate(s.inputs(), [ca.mmax(ca.fmax(-margin, 0.0)), ca.mmax(scale), ca.mmin(margin)], pts.args(), pts.n)
    return _result(
        f"phi_final_satisfies_phi_initial[k1={k1:g},k2={k2:g}]",
        "phi_i_FINAL",
        e,
        sc,
        expected=(k1 >= 1.0 and k2 >= 1.0),
        kind="inequality",
        conditions=f"Phi of eq. (phi_i_FINAL) with k1 = {k1:g}, k2 = {k2:g}, a_pmax = {c.a_pmax:.4g} m/s^2; " + _RANGES,
        details={"fraction_of_points_violated": float(np.mean(np.ravel(mg) < 0)), "worst_margin": float(np.min(mg))},
    )


# ------------------------------------------------------------------ Theorem 3 (PFTS)
def pfts_constant(p1):
    """2^(p1/2) (p1 - 1) / (1 + p1), the constant of eqs. (L) and (phi_iInL)."""
    return 2.0 ** (p1 / 2.0) * (p1 - 1.0) / (1.0 + p1)


def pfts_L(p1, t_go):
    """L of eq. (L): 2^(p1/2) (p1 - 1) / (1 + p1) t_go^2 / 12; the bound is positive iff Phi_i < L."""
    return pfts_constant(p1) * t_go**2 / 12.0


def pfts_M(p1, theta, t_go, t_f):
    """M of eq. (M): 1 / ((1 + p1) / (2^(p1/2) (p1 - 1)) 12 / t_go^2 + t_f theta / sqrt 2); the bound is < t_f iff Phi_i > M."""
    return 1.0 / ((1.0 + p1) / (2.0 ** (p1 / 2.0) * (p1 - 1.0)) * 12.0 / t_go**2 + t_f * theta / math.sqrt(2.0))


def settling_time_bound(Phi, p1, theta, t_go):
    """Eq. (settlingTimeComps) as printed: 2 / (sqrt2 Phi theta) - 2 (1 + p1) / (2^((p1+1)/2) (p1 - 1) theta) 12 / t_go^2."""
    return 2.0 / (math.sqrt(2.0) * Phi * theta) - 2.0 * (1.0 + p1) / (2.0 ** ((p1 + 1.0) / 2.0) * (p1 - 1.0) * theta) * 12.0 / t_go**2


def comparison_coefficients(Phi, p, p1, t_go):
    """alpha, beta, eta, k, l, m of the comparison of eq. (comparetolem2) with eq. (VdotPFS)."""
    alpha = math.sqrt(2.0) * Phi
    beta = -(2.0 ** ((1.0 + p1) / 2.0)) / (1.0 + p1) * t_go**2 / 12.0
    eta = p1 / (1.0 + p1) * ca.fabs(p) ** ((1.0 + p1) / p1) * t_go**2 / 12.0
    return alpha, beta, eta, 1.0, 0.5, (1.0 + p1) / 2.0


def lemma_settling_time(alpha, beta, k, l, m, theta):
    """Eq. (settlingtime) of Lemma 2: 1 / (alpha^k theta^k (1 - l k)) + 1 / (beta^k theta^k (m k - 1))."""
    return 1.0 / (alpha**k * theta**k * (1.0 - l * k)) + 1.0 / (beta**k * theta**k * (m * k - 1.0))


def lemma_residual_bound(alpha, beta, eta, k, l, m, theta):
    """Eq. (residualSet) of Lemma 2: min(alpha^(-1/l) (eta/(1-theta^k))^(1/(lk)), |beta|^(-1/m) (eta/(1-theta^k))^(1/(mk))).

    The paper prints beta^(-1/l) in the second term; the cited lemma has
    beta^(-1/m). beta < 0 here (see ``pfts_lemma_hypotheses``), so |beta| is used.
    """
    q = eta / (1.0 - theta**k)
    return ca.fmin(alpha ** (-1.0 / l) * q ** (1.0 / (l * k)), ca.fabs(beta) ** (-1.0 / m) * q ** (1.0 / (m * k)))


def _pfts_samples(cfg: Config, pts: SamplePoints):
    rng = np.random.Generator(np.random.PCG64(pts.seed + 4))
    n = pts.n
    t_go = (cfg.scenario.t_f - pts.t)[None, :]
    p1 = (1.0 + 19.0 * rng.uniform(1e-3, 1.0, n))[None, :]
    theta = rng.uniform(1e-3, 1.0, (1, n))
    Phi = rng.uniform(0.01, 20.0, (1, n))
    s2 = rng.uniform(-200.0, 200.0, (1, n))
    p = rng.uniform(-3.0, 3.0, (1, n))
    return t_go, p1, theta, Phi, s2, p


def check_pfts_A(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (A): (Lambda-4)|s|^2/t_go - Phi|s| = 2 (Lambda-4)/t_go V - sqrt2 Phi V^(1/2) <= -sqrt2 Phi V^(1/2), Lambda = 2, 3."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    args = list(_pfts_samples(cfg, pts))
    errs, scales = [], []
    for Lambda in (2.0, 3.0):
        V = 0.5 * s2**2
        A_def = (Lambda - 4.0) * ca.fabs(s2) ** 2 / t_go - Phi * ca.fabs(s2)
        A_paper = 2.0 * (Lambda - 4.0) / t_go * V - math.sqrt(2.0) * Phi * ca.sqrt(V)
        bound = -math.sqrt(2.0) * Phi * ca.sqrt(V)
        scale = ca.fabs(Lambda - 4.0) * s2**2 / t_go + Phi * ca.fabs(s2)
        e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fabs(A_def - A_paper) + ca.fmax(A_paper - bound, 0.0), scale], args, pts.n)
        errs.append(e)
        scales.append(sc)
    return _result(
        "pfts_A",
        "A",
        np.concatenate(errs, axis=1),
        np.concatenate(scales, axis=1),
        expected=True,
        conditions="identity A(s) = A(V) with V = s^2/2 plus the bound A <= -sqrt2 Phi V^(1/2); Lambda in {2, 3}; "
        "|s2i| <= 200, Phi in (0, 20], t_go in (0, t_f)",
    )


def check_pfts_B(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (B): s p t_go^2/12 <= (2^((1+p1)/2)/(1+p1) V^((1+p1)/2) + p1/(1+p1) |p|^((1+p1)/p1)) t_go^2/12 (Young, Lemma 1)."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    V = 0.5 * s2**2
    B = s2 * p * t_go**2 / 12.0
    rhs = (2.0 ** ((1.0 + p1) / 2.0) / (1.0 + p1) * V ** ((1.0 + p1) / 2.0) + p1 / (1.0 + p1) * ca.fabs(p) ** ((1.0 + p1) / p1)) * t_go**2 / 12.0
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fmax(B - rhs, 0.0), rhs + ca.fabs(B)], list(_pfts_samples(cfg, pts)), pts.n)
    return _result(
        "pfts_B_young",
        "B",
        e,
        sc,
        expected=True,
        kind="inequality",
        conditions="p1 in (1, 20], |s2i| <= 200, |p_i| <= 3, t_go in (0, t_f)",
    )


def check_pfts_lemma_hypotheses(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Lemma 2 needs alpha, beta > 0, lk < 1, mk > 1; the comparison gives beta = -2^((1+p1)/2)/(1+p1) t_go^2/12 < 0."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    alpha, beta, eta, k, l, m = comparison_coefficients(Phi, p, p1, t_go)
    violation = ca.vertcat(ca.fmax(-alpha, 0.0), ca.fmax(-beta, 0.0), ca.fmax(l * k - 1.0, 0.0), ca.fmax(1.0 - m * k, 0.0))
    scale = ca.vertcat(alpha, ca.fabs(beta), 1.0, 1.0)
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [violation, scale], list(_pfts_samples(cfg, pts)), pts.n)
    frac = [float(np.mean(e[i] > 0)) for i in range(4)]
    return _result(
        "pfts_lemma_hypotheses",
        "VdotPFS",
        e,
        sc,
        expected=False,
        kind="hypothesis",
        conditions="alpha = sqrt2 Phi, beta, k = 1, l = 1/2, m = (1+p1)/2 as in Theorem 3; p1 in (1, 20], t_go in (0, t_f)",
        details={
            "fraction_alpha_le_0": frac[0],
            "fraction_beta_le_0": frac[1],
            "fraction_lk_ge_1": frac[2],
            "fraction_mk_le_1": frac[3],
        },
    )


def check_settling_time(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (settlingTimeComps) is eq. (settlingtime) with Theorem 3's alpha, beta, k, l, m."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    alpha, beta, eta, k, l, m = comparison_coefficients(Phi, p, p1, t_go)
    lemma = lemma_settling_time(alpha, beta, k, l, m, theta)
    printed = settling_time_bound(Phi, p1, theta, t_go)
    scale = ca.fabs(1.0 / (alpha * theta * (1 - l))) + ca.fabs(1.0 / (beta * theta * (m - 1)))
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fabs(lemma - printed), scale], list(_pfts_samples(cfg, pts)), pts.n)
    return _result(
        "settling_time_from_lemma",
        "settlingTimeComps",
        e,
        sc,
        expected=True,
        conditions="p1 in (1, 20], theta in (0, 1], Phi in (0, 20], t_go in (0, t_f)",
    )


def check_pfts_L(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (L): T theta / sqrt2 = 1/Phi - 1/L exactly, so the bound of eq. (settlingTimeComps) is > 0 iff Phi < L."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    T = settling_time_bound(Phi, p1, theta, t_go)
    L = pfts_L(p1, t_go)
    lhs, rhs = T * theta / math.sqrt(2.0), 1.0 / Phi - 1.0 / L
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fabs(lhs - rhs), 1.0 / Phi + 1.0 / L], list(_pfts_samples(cfg, pts)), pts.n)
    return _result(
        "pfts_L",
        "L",
        e,
        sc,
        expected=True,
        conditions="T of eq. (settlingTimeComps); p1 in (1, 20], theta in (0, 1], Phi in (0, 20], t_go in (0, t_f)",
    )


def check_pfts_M(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (M): t_f - T = (sqrt2/theta) (1/M - 1/Phi) exactly, so the bound is < t_f iff Phi > M."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    t_f = cfg.scenario.t_f
    T = settling_time_bound(Phi, p1, theta, t_go)
    M = pfts_M(p1, theta, t_go, t_f)
    lhs, rhs = t_f - T, math.sqrt(2.0) / theta * (1.0 / M - 1.0 / Phi)
    scale = t_f + ca.fabs(T) + math.sqrt(2.0) / theta * (1.0 / M + 1.0 / Phi)
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fabs(lhs - rhs), scale], list(_pfts_samples(cfg, pts)), pts.n)
    return _result(
        "pfts_M",
        "M",
        e,
        sc,
        expected=True,
        conditions=f"t_f = {t_f:g} s; p1 in (1, 20], theta in (0, 1], Phi in (0, 20], t_go in (0, t_f)",
    )


def check_phi_in_L(cfg: Config, pts: SamplePoints, model: Model = Model()) -> CheckResult:
    """Eq. (phi_iInL): with Phi of eq. (phi_i_FINAL) and |p_i| = p_max, (L - Phi) 12/t_go^2 = C(p1) - k1 p_max - 12 k2 a_pmax / t_go^2."""
    t_go, p1, theta, Phi, s2, p = (ca.SX.sym(x) for x in ("t_go", "p1", "theta", "Phi", "s2", "p"))
    l1, l2, l3 = _l_constants(cfg)
    p_max = float(model.divert_term(model.critical_distance(l1, l2), l1, l2, l3))
    k1, k2, a_pmax = cfg.mss.k1, cfg.mss.k2, cfg.a_pmax
    Phi_final = model.sliding_gain(p_max, t_go, k1, k2, a_pmax)
    lhs = (pfts_L(p1, t_go) - Phi_final) * 12.0 / t_go**2
    rhs = pfts_constant(p1) - (k1 * p_max + 12.0 * k2 * a_pmax / t_go**2)
    scale = pfts_constant(p1) + k1 * p_max + 12.0 * k2 * a_pmax / t_go**2
    e, sc = _evaluate([t_go, p1, theta, Phi, s2, p], [ca.fabs(lhs - rhs), scale], list(_pfts_samples(cfg, pts)), pts.n)
    return _result(
        "phi_in_L",
        "phi_iInL",
        e,
        sc,
        expected=True,
        conditions=f"k1 = {k1:g}, k2 = {k2:g}, a_pmax = {a_pmax:.4g}, p_max = {p_max:.4g}; p1 in (1, 20], t_go in (0, t_f)",
    )


# ------------------------------------------------------------------ registry
CHECKS: dict[str, Callable[[Config, SamplePoints, Model], CheckResult]] = {
    "v1_dot": check_v1_dot,
    "s1_closed_form": check_s1_closed_form,
    "s1_closed_form_cvodes": check_s1_cvodes,
    "s2_dot": check_s2_dot,
    "s2_dot_as_printed": lambda c, p, m=Model(): check_s2_dot(c, p, m, as_printed=True),
    "s2_dot_as_printed_residual": check_s2_dot_printed_residual,
    "v2_dot_acc_literal": lambda c, p, m=Model(): check_v2_dot_acc(c, p, m, literal_gravity=True),
    "v2_dot_acc_consistent": lambda c, p, m=Model(): check_v2_dot_acc(c, p, m, literal_gravity=False),
    "v2_dot_subbed": check_v2_dot_subbed,
    "v2_dot_subbed_literal": lambda c, p, m=Model(): check_v2_dot_subbed(c, p, m, literal_gravity=True),
    "v2_dot_literal_gravity_residual": check_literal_gravity_residual,
    **{
        f"v2_dot_fin[Lambda={L:g}]": (lambda L: lambda c, p, m=Model(): check_v2_dot_fin(c, p, m, Lambda=L))(L)
        for L in FIN_LAMBDAS
    },
    "d_crit_stationary": check_d_crit,
    "remark1_divert_derivative": check_remark1_derivative,
    "remark1_decreasing_beyond_d_star": check_remark1_decreasing,
    "prop1_divert_bound": check_divert_bound,
    "phi_initial_sufficient": check_phi_initial_sufficient,
    "phi_final_satisfies_phi_initial[k1=1,k2=1]": lambda c, p, m=Model(): check_phi_final(c, p, m, k1=1.0, k2=1.0),
    "phi_final_satisfies_phi_initial[k1=0.8,k2=0.2]": lambda c, p, m=Model(): check_phi_final(c, p, m, k1=0.8, k2=0.2),
    "pfts_A": check_pfts_A,
    "pfts_B_young": check_pfts_B,
    "pfts_lemma_hypotheses": check_pfts_lemma_hypotheses,
    "settling_time_from_lemma": check_settling_time,
    "pfts_L": check_pfts_L,
    "pfts_M": check_pfts_M,
    "phi_in_L": check_phi_in_L,
}


def run_checks(
    cfg: Config | None = None,
    *,
    samples: int = 2000,
    seed: int = 6,
    model: Model | None = None,
    names: list[str] | None = None,
) -> list[CheckResult]:
    """Run the named checks (all by default) on ``samples`` random points drawn with ``seed``."""
    cfg = cfg or Config()
    model = model or Model()
    unknown = sorted(set(names or ()) - set(CHECKS))
    if unknown:
        raise ConfigError(f"unknown check(s) {unknown}; choose from {list(CHECKS)}")
    pts = sample_points(cfg, samples, seed)
    return [CHECKS[n](cfg, pts, model) for n in (names or CHECKS)]


# ------------------------------------------------------------------ PFTS along trajectories
CONDITIONS = ("phi_initial", "L", "M")

#: Table 1 of the paper: mean and "SD" row of the initial position [m] and velocity [m/s].
TABLE1_MEAN = ((0.0, 0.0, 2500.0), (0.0, 0.0, -80.0))
TABLE1_SPREAD = ((2200.0, 2200.0, 400.0), (80.0, 80.0, 20.0))


@functools.lru_cache(maxsize=16)
def _trajectory_conditions(cfg: Config) -> ca.Function:
    """(t, Phi, p, divert, a_p, s2, p1, theta) -> margins of eqs. (Phi_i(initial)), (L), (M), T, V2, residual bound."""
    t, p1, theta = ca.SX.sym("t"), ca.SX.sym("p1"), ca.SX.sym("theta")
    Phi, p, divert, a_p, s2 = (ca.SX.sym(n, 3) for n in ("Phi", "p", "divert", "a_p", "s2"))
    t_go = guidance.time_to_go(t, cfg.scenario.t_f, cfg.simulation.t_go_min)
    L = pfts_L(p1, t_go)
    M = pfts_M(p1, theta, t_go, cfg.scenario.t_f)
    alpha, beta, eta, k, l, m = comparison_coefficients(Phi, p, p1, t_go)
    outs = [
        phi_initial_margin(Phi, divert, a_p),
        L - Phi,
        Phi - M,
        settling_time_bound(Phi, p1, theta, t_go),
        0.5 * s2 * s2,
        lemma_residual_bound(alpha, beta, eta, k, l, m, theta),
    ]
    names = ["phi_initial", "L", "M", "settling_time", "V2", "residual_bound"]
    return ca.Function("pfts_conditions", [t, Phi, p, divert, a_p, s2, p1, theta], outs,
                       ["t", "Phi", "p", "divert", "a_p", "s2", "p1", "theta"], names)


def _intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Maximal [begin, end] sample-time intervals where ``mask`` holds."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    b = np.nonzero(edges == 1)[0]
    e = np.nonzero(edges == -1)[0] - 1
    return [(float(t[i]), float(t[j])) for i, j in zip(b, e)]


@dataclass
class PFTSRun:
    """The PFTS conditions along one simulated flight (arrays of N rows, one column per axis)."""

    label: str
    k1: float
    k2: float
    p1: float
    theta: float
    perturbation: bool
    status: str
    touchdown_time_s: float
    eps: float
    t: np.ndarray
    margins: dict[str, np.ndarray]
    """"phi_initial": Phi - |p t_go^2/12 + a_p|, "L": L - Phi, "M": Phi - M (a condition holds where >= 0, > 0 for M)."""
    settling_time: np.ndarray
    V2: np.ndarray
    residual_bound: np.ndarray
    s2: np.ndarray

    def holds(self, name: str) -> np.ndarray:
        mg = self.margins[name]
        return mg > 0 if name == "M" else mg >= 0

    def summary(self) -> dict:
        """Per condition and axis: fraction of samples where it holds and the intervals where it fails;
        per axis: the settling-time bound at t = 0 and whether s2 enters the residual set within it."""
        out: dict = {"label": self.label, "k1": self.k1, "k2": self.k2, "p1": self.p1, "theta": self.theta,
                     "perturbation": self.perturbation, "status": self.status, "touchdown_time_s": self.touchdown_time_s,
                     "conditions": {}, "axes": {}}
        for name in CONDITIONS:
            h = self.holds(name)
            out["conditions"][name] = {
                AXES[i]: {"fraction_holds": float(np.mean(h[:, i])), "violated": _intervals(self.t, ~h[:, i])}
                for i in range(3)
            }
            out["conditions"][name]["all_axes_fraction"] = float(np.mean(np.all(h, axis=1)))
        both = self.holds("L") & self.holds("M")
        out["L_and_M_all_axes_fraction"] = float(np.mean(np.all(both, axis=1)))
        for i in range(3):
            T0 = float(self.settling_time[0, i])
            valid = bool(both[0, i])
            inside = self.V2[:, i] <= self.residual_bound[:, i]
            window = self.t <= T0 if valid else np.zeros_like(inside)
            layer = np.abs(self.s2[:, i]) <= self.eps
            out["axes"][AXES[i]] = {
                "settling_bound_at_t0_s": T0,
                "bound_valid_at_t0": valid,
                "enters_residual_set_within_bound": bool(np.any(inside & window)),
                "first_time_in_residual_set_s": float(self.t[inside][0]) if np.any(inside) else None,
                "first_time_in_boundary_layer_s": float(self.t[layer][0]) if np.any(layer) else None,
                "s2_at_t0": float(self.s2[0, i]),
            }
        return out


def evaluate_trajectory(res, p1: float, theta: float, label: str = "") -> PFTSRun:
    """The conditions along one :class:`~mss_casadi.simulate.SimulationResult` for the constants p1, theta."""
    _check_pfts_constants(p1, theta)
    cfg, tr = res.config, res.trajectory
    F = _trajectory_conditions(cfg)
    n = tr.t.size
    out = F.map(n)(tr.t[None, :], tr.Phi.T, tr.p.T, tr.divert.T, tr.a_p.T, tr.s2.T, p1, theta)
    phi0, mL, mM, T, V2, Vres = (np.asarray(x).T for x in out)
    return PFTSRun(
        label=label, k1=cfg.mss.k1, k2=cfg.mss.k2, p1=p1, theta=theta, perturbation=cfg.scenario.perturbation,
        status=res.summary.status, touchdown_time_s=res.summary.touchdown_time_s, eps=cfg.mss.eps, t=tr.t,
        margins={"phi_initial": phi0, "L": mL, "M": mM}, settling_time=T, V2=V2, residual_bound=Vres, s2=tr.s2,
    )


def _check_pfts_constants(p1: float, theta: float) -> None:
    if not (isinstance(p1, (int, float)) and p1 > 1 and math.isfinite(p1)):
        raise ConfigError(f"p1 = {p1!r} must be a finite number > 1 (Lemma 2 needs m k = (1 + p1)/2 > 1); e.g. 2")
    if not (isinstance(theta, (int, float)) and 0 < theta < 1):
        raise ConfigError(f"theta = {theta!r} must lie in (0, 1) (theta = 1 makes the residual set unbounded); e.g. 0.5")


def scan_pfts_parameters(res, p1_grid=P1_GRID, theta_grid=THETA_GRID) -> tuple[tuple[float, float], list[dict]]:
    """Fraction of the flight where eqs. (L) and (M) hold on all axes, for each (p1, theta).

    Best: the largest fraction; ties go to the smaller p1, then to the larger theta.
    """
    table = []
    for p1 in p1_grid:
        for theta in theta_grid:
            run = evaluate_trajectory(res, p1, theta)
            hL, hM = run.holds("L"), run.holds("M")
            table.append({
                "p1": p1, "theta": theta,
                "fraction_L": float(np.mean(np.all(hL, axis=1))),
                "fraction_M": float(np.mean(np.all(hM, axis=1))),
                "fraction_L_and_M": float(np.mean(np.all(hL & hM, axis=1))),
            })
    best = max(table, key=lambda r: (round(r["fraction_L_and_M"], 6), -r["p1"], r["theta"]))
    return (best["p1"], best["theta"]), table


def table1_initial_states(n: int, seed: int, reading: str = "sd") -> list[tuple[tuple, tuple]]:
    """n initial (r0, v0) drawn from Table 1's normal distribution; ``reading``: "sd" (the label) or "variance" (README, deviation 10)."""
    if reading not in ("sd", "variance"):
        raise ConfigError(f"Table 1 reading {reading!r} unknown; choose 'sd' or 'variance'")
    rng = np.random.Generator(np.random.PCG64(seed))
    spread = [np.array(s) if reading == "sd" else np.sqrt(s) for s in TABLE1_SPREAD]
    out = []
    for _ in range(n):
        r0 = rng.normal(TABLE1_MEAN[0], spread[0])
        v0 = rng.normal(TABLE1_MEAN[1], spread[1])
        out.append((tuple(float(x) for x in r0), tuple(float(x) for x in v0)))
    return out


@dataclass
class PFTSEvaluation:
    """PFTS conditions along the nominal flight and a sample of Table 1 initial states, for several gains."""

    p1: float
    theta: float
    scan: list[dict]
    runs: list[PFTSRun]
    skipped_states: list[tuple[tuple, tuple]]
    reading: str
    L_by_p1: list[dict] = field(default_factory=list)
    """Nominal flights: where eq. (L) holds for each p1 of :data:`P1_GRID` (it does not depend on theta)."""

    def summaries(self) -> list[dict]:
        return [r.summary() for r in self.runs]


def evaluate_pfts(
    cfg: Config | None = None,
    *,
    gains: tuple[tuple[float, float], ...] = ((0.8, 0.2), (1.0, 1.0)),
    n_states: int = 6,
    seed: int = 1,
    reading: str = "sd",
    p1: float | None = None,
    theta: float | None = None,
    perturbed_nominal: bool = True,
    progress: bool = True,
) -> PFTSEvaluation:
    """Simulate MSS-OTALG and evaluate eqs. (Phi_i(initial)), (L), (M), (settlingTimeComps), (residualSet).

    p1 and theta (free in the paper) default to the best of :func:`scan_pfts_parameters`
    on the nominal flight with the first gains. Initial states inside the terrain
    (a :class:`ConfigError` from the configuration) are skipped and listed.
    """
    from tqdm import tqdm

    from .simulate import simulate

    cfg = cfg or Config()
    if isinstance(n_states, bool) or not isinstance(n_states, int) or n_states < 0:
        raise ConfigError(f"n_states = {n_states!r} must be a non-negative integer; e.g. 6")
    cases: list[tuple[str, dict]] = [("nominal", {})]
    if perturbed_nominal:
        cases.append(("nominal, a_p != 0", {"perturbation": True}))
    skipped = []
    for j, (r0, v0) in enumerate(table1_initial_states(n_states, seed, reading)):
        try:
            cfg.with_(scenario={"r0": r0, "v0": v0})
        except ConfigError:
            skipped.append((r0, v0))
            continue
        cases.append((f"Table 1 #{j}", {"r0": r0, "v0": v0}))
    jobs = [(k1, k2, label, sc) for k1, k2 in gains for label, sc in cases]
    runs, results = [], []
    for k1, k2, label, sc in tqdm(jobs, desc="PFTS runs", disable=not progress, file=sys.stderr):
        c = cfg.with_(mss={"k1": k1, "k2": k2}, scenario=sc) if sc else cfg.with_(mss={"k1": k1, "k2": k2})
        results.append((k1, k2, label, simulate("mss-otalg", c)))
    if p1 is None or theta is None:
        (bp1, btheta), scan = scan_pfts_parameters(results[0][3])
        p1 = bp1 if p1 is None else p1
        theta = btheta if theta is None else theta
    else:
        scan = []
    _check_pfts_constants(p1, theta)
    L_by_p1 = []
    for k1, k2, label, res in results:
        runs.append(evaluate_trajectory(res, p1, theta, label))
        if label.startswith("nominal"):
            for q in P1_GRID:
                h = np.all(evaluate_trajectory(res, q, theta).holds("L"), axis=1)
                tail = _intervals(res.trajectory.t, ~h)
                fails_from = tail[-1][0] if tail and tail[-1][1] == res.trajectory.t[-1] else None
                L_by_p1.append({"label": label, "k1": k1, "k2": k2, "p1": q, "fraction_L": float(np.mean(h)),
                                "L_fails_from_t": fails_from, "t_end": float(res.trajectory.t[-1])})
    return PFTSEvaluation(p1=p1, theta=theta, scan=scan, runs=runs, skipped_states=skipped, reading=reading, L_by_p1=L_by_p1)


# ------------------------------------------------------------------ report text
def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.3g}"
    return str(x)


def _cell(text: str) -> str:
    """Escape the table separator in a Markdown table cell."""
    return text.replace("|", "\\|")


def markdown_report(results: list[CheckResult], evaluation: PFTSEvaluation | None = None, figures: list[str] = ()) -> str:
    """The checks and the PFTS findings as a Markdown document (text only; the caller writes it)."""
    lines = ["# Symbolic checks of the paper's stability derivations", ""]
    lines += [
        "Each identity is checked by differentiating the project's CasADi expressions (Jacobian along "
        "eq. (dynamics) with a_c the law's command, partial in t included) and comparing with the paper's "
        f"equation at random points; relative tolerance {REL_TOL:g}. 'Expected' is what the paper and the "
        "README deviations say; a row whose result differs from it is a defect. The project's MSS-OTALG uses "
        "sat(s2/eps) for sgn(s2): identities with that term put the same sat term on both sides.",
        "",
        "| check | equation | kind | expected | result | max rel. residual | conditions |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        res = "holds" if r.passed else "fails"
        flag = "" if r.as_expected else " **(unexpected)**"
        lines.append(
            f"| `{r.name}` | ({r.equation}) | {r.kind} | {'holds' if r.expected else 'fails'} | {res}{flag} | "
            f"{r.max_residual:.2e} | {_cell(r.conditions)} |"
        )
    notes = [r for r in results if any(k.startswith(("residual_is", "fraction", "max_rel", "worst", "p_max", "d_star")) for k in r.details)]
    if notes:
        lines += ["", "Details:", ""]
        for r in notes:
            d = ", ".join(f"{k} = {_fmt(v)}" for k, v in r.details.items() if k not in ("samples",))
            lines.append(f"- `{r.name}`: {d}")
    if evaluation is not None:
        lines += _pfts_markdown(evaluation)
    if figures:
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


def _pfts_markdown(ev: PFTSEvaluation) -> list[str]:
    lines = ["", "## PFTS conditions along simulated flights (findings)", ""]
    lines.append(
        f"p1 = {ev.p1:g}, theta = {ev.theta:g} (the paper leaves both free"
        + ("; chosen as the best of the scan below on the nominal flight with k1 = 0.8, k2 = 0.2" if ev.scan else "")
        + "). Initial states: the nominal case, the nominal case with a_p = 0.3 a_c sin(pi t/3), and "
        f"{sum(1 for r in ev.runs if r.label.startswith('Table 1')) // max(1, len({(r.k1, r.k2) for r in ev.runs}))} "
        f"states from Table 1 ({ev.reading} reading; {len(ev.skipped_states)} drawn inside the terrain skipped). "
        "A condition 'holds' where its margin is >= 0 (> 0 for M); the fractions are of the output samples (0.1 s)."
    )
    if ev.scan:
        lines += ["", "| p1 | theta | L holds | M holds | L and M |", "|---|---|---|---|---|"]
        for row in ev.scan:
            lines.append(f"| {row['p1']:g} | {row['theta']:g} | {row['fraction_L']:.3f} | {row['fraction_M']:.3f} | {row['fraction_L_and_M']:.3f} |")
    lines += ["", "| run | k1, k2 | status | Phi_i(initial) x/y/z | L x/y/z | M x/y/z | T bound at t=0 x/y/z [s] | s2 in residual set within bound x/y/z | first time in residual set x/y/z [s] | first abs(s2_i) <= eps x/y/z [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in ev.runs:
        s = r.summary()
        frac = lambda name: "/".join(f"{s['conditions'][name][a]['fraction_holds']:.2f}" for a in AXES)  # noqa: E731
        ax = s["axes"]
        lines.append(
            f"| {r.label} | {r.k1:g}, {r.k2:g} | {r.status} | {frac('phi_initial')} | {frac('L')} | {frac('M')} | "
            + "/".join(_fmt(ax[a]["settling_bound_at_t0_s"]) for a in AXES) + " | "
            + "/".join(_fmt(ax[a]["enters_residual_set_within_bound"]) for a in AXES) + " | "
            + "/".join(_fmt(ax[a]["first_time_in_residual_set_s"]) for a in AXES) + " | "
            + "/".join(_fmt(ax[a]["first_time_in_boundary_layer_s"]) for a in AXES) + " |"
        )
    if ev.L_by_p1:
        lines += ["", "Eq. (L) on the nominal flights for other p1 (L -> 0 as t_go -> 0 while Phi_i >= k2 a_pmax > 0, "
                  "so for any fixed p1 it fails in a final window):", "",
                  "| run | k1, k2 | p1 | L holds (all axes) | L fails from t [s] to touchdown at [s] |", "|---|---|---|---|---|"]
        for row in ev.L_by_p1:
            lines.append(f"| {row['label']} | {row['k1']:g}, {row['k2']:g} | {row['p1']:g} | {row['fraction_L']:.3f} | "
                         f"{_fmt(row['L_fails_from_t'])} / {row['t_end']:.2f} |")
    lines += ["", "Where the conditions fail on the nominal flights (intervals of t in s):", ""]
    for r in ev.runs:
        if not r.label.startswith("nominal"):
            continue
        s = r.summary()
        for name in CONDITIONS:
            parts = []
            for a in AXES:
                iv = s["conditions"][name][a]["violated"]
                if iv:
                    shown = ", ".join(f"[{b:.1f}, {e:.1f}]" for b, e in iv[:4]) + (f" (+{len(iv) - 4} more)" if len(iv) > 4 else "")
                    parts.append(f"{a}: {shown}")
            lines.append(f"- {r.label}, k1 = {r.k1:g}, k2 = {r.k2:g}, ({name}): " + ("; ".join(parts) if parts else "holds throughout"))
    return lines
