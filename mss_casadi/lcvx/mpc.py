"""``lcvx-mpc``: the convex fuel-optimal reference re-solved in the loop (a discrete-time controller law).

:class:`LCVXMPC` is the controller object of the laws ``lcvx-mpc`` and ``lcvx-mpc-free``
(:meth:`mss_casadi.laws.registry.Law.from_controller`, registered by :mod:`mss_casadi.lcvx.mpclaw`), settings
``[lcvx_mpc]`` (:class:`~mss_casadi.model.conditions.LCVXMPCOptions`); the reasoning and the measurements behind
each choice are in docs/lcvx-mpc.md.

* **Plan.** From the seen state (r, v) and the true mass m at time t, the fixed-final-time problem of
  :class:`~mss_casadi.lcvx.LCVXProblem` (AP07 Problem 4) over the remaining horizon t_go = t_f - t, N fixed
  intervals of dt = t_go / N (one compiled DPP problem per process, the horizon a Parameter), the engine's
  thrust floor and pointing cone, the thrust ceiling ``thrust_margin`` T_max, the exact stepped terrain.
  The first plan (t = 0) is the converged open-loop optimum; each re-plan is one convex solve about the
  previous plan's mass profile (the warm start), terrain-free first and with the exact terrain pieces
  only when the terrain-free plan's path (its Bezier control points) does not clear the steps.
* **Command.** The planned thrust acceleration u_k = T_k / m of the interval holding t (thrust per unit
  mass, so a mass error is absorbed), evaluated at the controller's rate; re-plans every ``replan_s``.
* **Terminal phase.** With t_go below ``terminal_s`` the command is ZEM/ZEV (eq. classical_acc,
  :func:`~mss_casadi.laws.expressions.zem_zev_acceleration`), so the end t_go -> 0 is well posed.
* **Thrust ceiling.** A re-plan first tries the flight's ceiling (and the margin, when it was released); when
  that has no plan, the lowest step of the ceiling (:data:`CEILING_STEP`) up to T_max that has one, by
  bisection after a check at T_max, the steps below the terrain-free plans' least ceiling skipped
  (:func:`least_ceiling`, one solve). Each re-plan solve expands about the warm start only, stops after
  :data:`REPLAN_MAX_ITER` iterations, skips Clarabel's iterative refinement and runs Clarabel on the canonical
  data (:mod:`mss_casadi.lcvx.canonical`).
* **Fallbacks.** A re-plan to the site that is infeasible or fails: a later touchdown within the touchdown lead
  (when the terrain-free plan was the one missing), then G-FOLD's (Blackmore, Acikmese &
  Scharf 2010) minimum-landing-error problem (land on the pad, z = 0, as close to the site as the vehicle
  can), then the minimum-fuel problem to that point; when that fails too, the last plan is kept. Every
  re-plan is recorded (:meth:`LCVXMPC.stats`; :meth:`LCVXMPC.landing_plan` says what the landing was planned as).
* **Free final time** (``lcvx-mpc-free``): the first plan optimises t_f by golden section
  (:func:`mss_casadi.lcvx.tfsearch.solve_free_tf`); the horizon then shrinks to that t_f.
* **Reproducible.** The compiled problems are shared by the process's controllers, so every solve sets all
  their Parameters, the terrain twins take the current ceiling and target (:func:`~mss_casadi.lcvx.terrain.twin`),
  and no solver object is kept between solves (``LCVXProblem.reuse_solver = False``: Clarabel's data update keeps
  the scaling of the first data it saw, so a flight's last digits depended on the flights before it in the
  process). A flight's summary depends only on its inputs; only its timings (``solve_ms_*``, ``cpu_ms_*``,
  ``first_plan_ms``) differ between runs, and no decision depends on them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import casadi as ca
import cvxpy as cp
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.laws.expressions import time_to_go, zem_zev_acceleration, zero_effort_velocity
from mss_casadi.lcvx import terrain as _terrain
from mss_casadi.lcvx.canonical import assign
from mss_casadi.lcvx.common import ACC_SCALE, LENGTH_SCALE, SOLVED, VEL_SCALE
from mss_casadi.lcvx.formulation import LCVXProblem
from mss_casadi.lcvx.result import LCVXResult
from mss_casadi.model.config import Config, Terrain

__all__ = [
    "LCVXMPC",
    "Plan",
    "mpc_problem",
    "planned_terrain",
    "touchdown_target",
    "set_target",
    "plan_from_result",
    "landing_error_plan",
    "least_ceiling",
]

#: Floor of the terminal law's t_go in guidance periods: 5 periods (0.5 s at 10 Hz) keep the sampled ZEM/ZEV
#: tracker's omega T = sqrt(6) / 5 ~ 0.5 (docs/lcvx-mpc.md).
TERMINAL_FLOOR_PERIODS = 5.0

#: Step [fraction of T_max] by which a re-plan raises the flight's thrust ceiling when the plan within it is
#: infeasible: small, because a fuel-optimal plan spends a raised ceiling at once (it burns later and harder).
CEILING_STEP = 0.05

#: Interior-point iterations after which a re-plan's solve stops and counts as infeasible (Clarabel's
#: ``max_iter``, default 200): over 40 flights the solves that found a plan took 7-31, those that ran longer
#: (89-200) ended infeasible or in a solver error.
REPLAN_MAX_ITER = 50

#: Tolerance [fraction of T_max] below a step within which the terrain-free plans' least ceiling (:func:`least_ceiling`)
#: still tries that step: leaving the raise's own tangent term out moves the least ceiling by about |q - q0| (under
#: 1 % in a re-plan) of the raise, at most 0.35 T_max.
CEILING_TOL = 0.2 * CEILING_STEP

#: A late plan (the last reserve of a re-plan) reaches the touchdown altitude at least this long [s] before the
#: flight's end ``scenario.t_f``.
LATEST_BEFORE_END_S = 0.3

_PROBLEMS: dict = {}  # compiled problems of this process, shared by its controllers (module docstring)


def mpc_problem(cfg: Config, terrain_mode: str, quality: str = "replan", ceiling: float | None = None) -> LCVXProblem:
    """The compiled :class:`~mss_casadi.lcvx.LCVXProblem` of the MPC for ``cfg`` (cached per process).

    Parameters
    ----------
    cfg : Config
        Vehicle, planet, terrain and ``[lcvx_mpc]`` settings (n_nodes, thrust_margin, solver, tolerance).
    terrain_mode : {"none", "exact"}
        Terrain variant.
    quality : {"replan", "reference"}
        ``"replan"``: one solve per call at the section's tolerance (the warm-started re-plans);
        ``"reference"``: the converged re-linearisation at the reference's tight tolerances (the first plan).
    ceiling : float, optional
        Thrust ceiling of the plans as a fraction of ``vehicle.t_max``; default ``lcvx_mpc.thrust_margin``. It is
        not part of the compiled problem (the bounds' expansion coefficients are Parameters): the one problem is
        returned with its ``rho2`` set.

    Returns
    -------
    LCVXProblem
        The shared problem; every call of its ``solve`` sets all its Parameters.
    """
    o = cfg.lcvx_mpc
    rho2 = (o.thrust_margin if ceiling is None else ceiling) * cfg.vehicle.t_max
    terrain = planned_terrain(cfg)
    key = (cfg.vehicle, cfg.planet, terrain, o.n_nodes, o.solver, o.tolerance, terrain_mode, quality)
    prob = _PROBLEMS.get(key)
    if prob is None:
        if cfg.vehicle.thrust_min_n > rho2:
            raise ConfigError(
                f"lcvx_mpc.thrust_margin = {o.thrust_margin} leaves a planning ceiling of {rho2:g} N, "
                f"below vehicle.thrust_min_n = {cfg.vehicle.thrust_min_n:g} N; raise the margin"
            )
        fast = quality == "replan"
        tol = o.tolerance if fast else 1e-9
        options = dict(tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol) if o.solver == "CLARABEL" else None
        if fast and options is not None:  # docs/lcvx-mpc.md "Re-plan time"
            options["max_iter"] = REPLAN_MAX_ITER
            options["iterative_refinement_enable"] = False  # 25 % of a solve; the same tolerances are met
        prob = LCVXProblem(
            cfg.vehicle,
            cfg.planet,
            n_nodes=o.n_nodes,
            rho2=rho2,
            terrain_mode=terrain_mode,
            terrain=terrain,
            solver=o.solver,
            solver_options=options,
            max_iterations=1 if fast else 40,
        )
        prob.reuse_solver = False  # each solve from its own data: a flight's bits do not depend on earlier flights
        prob.direct = True  # Clarabel on the canonical data: the same plans, without cvxpy's per-solve chain
        _PROBLEMS[key] = prob
    prob.rho2 = rho2  # read by its _set_state and _set_expansion at every solve
    set_target(prob, *touchdown_target(cfg))
    return prob


def planned_terrain(cfg: Config) -> Terrain:
    """The steps the plans avoid: ``terrain`` with each step ``lcvx_mpc.terrain_clearance_m`` higher and wider.

    Step j's height h_j + c and its inner edge w_j - c (the region inside it, the pad included, narrower by c),
    so the planned region lies c inside the true one (no narrower than 1 m).

    Parameters
    ----------
    cfg : Config
        ``terrain`` and ``lcvx_mpc.terrain_clearance_m``.
    """
    c, t = cfg.lcvx_mpc.terrain_clearance_m, cfg.terrain
    if c == 0:
        return t
    widths = tuple(max(w - c, 1.0) for w in t.widths)
    return replace(t, heights=tuple(h + c for h in t.heights), widths=widths)


def touchdown_target(cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """(r_f, v_f) of every plan: the touchdown altitude above the site, descending at ``touchdown_speed_mps``.

    Parameters
    ----------
    cfg : Config
        ``simulation.touchdown_altitude`` and ``lcvx_mpc.touchdown_speed_mps``.
    """
    return (
        np.array([0.0, 0.0, cfg.simulation.touchdown_altitude]),
        np.array([0.0, 0.0, -cfg.lcvx_mpc.touchdown_speed_mps]),
    )


def set_target(prob: LCVXProblem, r_f, v_f) -> None:
    """Set the final position r_f [m] and velocity v_f [m/s] of ``prob``'s plans.

    Parameters
    ----------
    prob : LCVXProblem
        The problem.
    r_f, v_f : array_like
        Final position and velocity, shape (3,).
    """
    assign(prob.p_rf, np.asarray(r_f, dtype=float) / LENGTH_SCALE)
    assign(prob.p_vf, np.asarray(v_f, dtype=float) / VEL_SCALE)


@dataclass
class Plan:
    """One plan of the MPC: its grid, thrust accelerations and mass profile."""

    t0: float
    """Time of the plan's first node [s]."""
    dt: float
    """Interval length [s]."""
    u: np.ndarray
    """Planned thrust acceleration T / m on each interval (N, 3) [m/s^2]."""
    q: np.ndarray
    """ln(m / m_ref) at the nodes (N + 1,), the next plan's expansion profile."""
    switch_times: tuple
    """Exact terrain: times [s] at which the path enters each lower piece (empty: not known)."""
    kind: str
    """``"site"`` (to the landing site) or ``"gfold"`` (to the minimum-landing-error point)."""
    target: np.ndarray
    """Landing point of the plan [m]."""
    fuel_kg: float
    """Fuel of the plan from its first node [kg]."""

    def command(self, t: float) -> np.ndarray:
        """The planned thrust acceleration of the interval holding ``t`` [m/s^2] (the last one after the plan).

        Parameters
        ----------
        t : float
            Time [s].
        """
        k = min(max(int(math.floor((t - self.t0) / self.dt + 1e-9)), 0), len(self.u) - 1)
        return self.u[k].copy()

    def guess(self, prob: LCVXProblem, t: float, t_go: float, m: float) -> tuple[np.ndarray, tuple[int, ...] | None]:
        """(mass profile, switch nodes) of this plan on the grid of a new plan from ``t`` over ``t_go`` [s].

        Parameters
        ----------
        prob : LCVXProblem
            The new plan's problem (its N and m_ref).
        t, t_go : float
            Start and horizon of the new plan [s].
        m : float
            Mass at ``t`` [kg]: the profile is shifted to start at it.
        """
        times = self.t0 + self.dt * np.arange(len(self.q))
        new = t + t_go * np.arange(prob.n + 1) / prob.n
        q = np.interp(new, times, self.q)
        q += math.log(m / prob.m_ref) - q[0]  # about the true mass
        nodes = tuple(int(round((ts - t) / (t_go / prob.n))) for ts in self.switch_times if ts > t)
        return q, tuple(min(max(k, 1), prob.n) for k in nodes) or None


def plan_from_result(res: LCVXResult, prob: LCVXProblem, t0: float, kind: str = "site", target=None) -> Plan:
    """The :class:`Plan` of an optimal :class:`~mss_casadi.lcvx.LCVXResult` started at ``t0`` [s].

    Parameters
    ----------
    res : LCVXResult
        An optimal result of ``prob``.
    prob : LCVXProblem
        Its problem.
    t0 : float
        Time of its first node [s].
    kind : str, optional
        ``"site"`` (default) or ``"gfold"``.
    target : array_like, optional
        Its landing point [m]; default ``prob``'s final position.
    """
    dt = res.tf_s / prob.n
    target = np.asarray(prob.p_rf.value) * LENGTH_SCALE if target is None else target
    sw = tuple(t0 + k * dt for k in res.switch_nodes) if res.switch_nodes else ()
    return Plan(
        t0,
        dt,
        res.thrust / res.m[:-1, None],
        np.log(res.m / prob.m_ref),
        sw,
        kind,
        np.asarray(target, dtype=float),
        float(res.fuel_used_kg),
    )


def landing_error_plan(
    prob: LCVXProblem,
    r,
    v,
    m: float,
    t_go: float,
    t: float,
    q_guess: np.ndarray,
    switch: tuple[int, ...] | None,
    r_f,
    v_f,
) -> Plan | None:
    """G-FOLD's fallback: the minimum-landing-error point on the pad, then the minimum-fuel plan to it.

    Problem 1 (Blackmore, Acikmese & Scharf 2010): minimise ||(x_N, y_N)|| with z_N = 0, v_N = 0, the
    landing point on the lowest terrain piece (the pad, ||(x, y)||_inf <= w_1) and every constraint of
    ``prob``; problem 2: minimum fuel to that point. None when problem 1 is infeasible; problem 1's plan
    when problem 2 fails (it is feasible, only not fuel-optimal).

    Parameters
    ----------
    prob : LCVXProblem
        The re-plan problem (exact terrain for a terrain-safe landing point).
    r, v : array_like
        Seen position [m] and velocity [m/s].
    m : float
        Mass [kg].
    t_go, t : float
        Horizon and start time [s].
    q_guess : numpy.ndarray
        Expansion profile (N + 1,).
    switch : tuple of int or None
        Exact terrain: entry nodes of the lower pieces (None: a uniform split).
    r_f, v_f : array_like
        The plans' final position and velocity (:func:`touchdown_target`): problem 1 keeps r_f's altitude and v_f.
    """
    start = _terrain.start_piece(prob.pieces, r) if prob.pieces else 0
    if start is None:
        return None
    prob._set_state(r, v, m, t_go)
    prob._set_expansion(q_guess)
    nfree = len(prob.pieces) - 1 - start if prob.pieces else 0
    if prob.terrain_mode == "exact":
        if switch is None or len(switch) != nfree:
            switch = tuple(int(round(prob.n * (i + 1) / (nfree + 1))) for i in range(nfree))
        _terrain.set_pieces(prob, switch, start)
    problem = _landing_error_problem(prob)
    set_target(prob, r_f, v_f)
    if prob.solve_problem(problem) not in SOLVED:
        return None
    target = np.array(prob.r.value[-1]) * LENGTH_SCALE
    target[2] = r_f[2]
    u1, q1 = prob.u.value * ACC_SCALE, prob.q.value.copy()  # problem 1's own plan
    set_target(prob, target, v_f)
    try:
        res = prob.solve(
            r,
            v,
            m,
            t_go,
            verify=False,
            q_guess=q_guess,
            switch_nodes=switch or None,
            search_switches=False,
            explain=False,
        )
    finally:
        set_target(prob, r_f, v_f)
    if res.ok:
        return plan_from_result(res, prob, t, "gfold", target)
    return Plan(t, t_go / prob.n, u1, q1, (), "gfold", target, float(m - prob.m_ref * math.exp(q1[-1])))


def least_ceiling(prob: LCVXProblem, r, v, m: float, t_go: float, q_guess: np.ndarray, ceiling: float) -> float | None:
    """The least thrust ceiling [fraction of T_max] of a terrain-free plan from (r, v, m) over ``t_go``: one solve.

    ``prob``'s constraints with its tangent upper bound (AP07 (37)) at ``ceiling`` raised by
    delta T_max e^(-q0) / m_ref (the tangent's constant term at a ceiling delta higher; delta, a variable in
    [0, 1 - ceiling]), minimising delta. The raise's own slope term, delta T_max e^(-q0) (q0 - q) / m_ref, is left
    out (the problem stays convex), which moves delta by about |q - q0| of itself. The max-burn mass floor
    (AP07 (38)) moves with the ceiling too: ln(m - alpha (ceiling + delta) T_max t) is replaced by its tangent at
    delta = 0, which lies above it (the logarithm is concave), so the floor is a little stricter than the raised
    ceiling's and delta errs high rather than low.

    Parameters
    ----------
    prob : LCVXProblem
        A terrain-free problem of :func:`mpc_problem` at ``ceiling`` (its target set).
    r, v : array_like
        Seen position [m] and velocity [m/s].
    m : float
        Mass [kg].
    t_go : float
        Horizon [s].
    q_guess : numpy.ndarray
        Expansion profile (N + 1,).
    ceiling : float
        ``prob``'s ceiling as a fraction of T_max.

    Returns
    -------
    float or None
        ``ceiling + delta``; None when no delta up to T_max makes a plan (or the solve fails).
    """
    problem, weight, slope, room, delta = _ceiling_problem(prob)
    prob._set_state(r, v, m, t_go)
    prob._set_expansion(q_guess)
    t_max = prob.vehicle.t_max
    assign(weight, prob.p_mu2.value * (t_max / prob.rho2))
    assign(slope, prob.floor_slope(m, t_go) * t_max)
    assign(room, max(1.0 - ceiling, 0.0))
    if prob.solve_problem(problem) not in SOLVED:
        return None
    return ceiling + float(delta.value)


def _ceiling_problem(prob: LCVXProblem) -> tuple:
    """(problem, weight, slope, room, delta) of :func:`least_ceiling` on ``prob``'s variables (built once, cached)."""
    cached = prob.__dict__.get("_ceiling")
    if cached is None:
        delta = cp.Variable(name="ceiling_raise")  # no attribute: its column is its own (lcvx.canonical)
        weight = cp.Parameter(prob.n, nonneg=True, name="raise_weight")  # T_max e^-q0 in the problem's units
        slope = cp.Parameter(prob.n + 1, name="floor_slope")  # d(max-burn ln mass) / d(ceiling), <= 0
        room = cp.Parameter(nonneg=True, name="raise_room")
        relaxed = (prob.thrust_upper, prob.mass_floor)
        cons = [c for c in prob.problem.constraints if not any(c is x for x in relaxed)]
        cons += [
            prob.s <= prob.thrust_ceiling + cp.multiply(weight, delta),
            prob.q >= prob.p_qlo + cp.multiply(slope, delta),
            delta >= 0,
            delta <= room,
        ]
        cached = prob.__dict__["_ceiling"] = (cp.Problem(cp.Minimize(delta), cons), weight, slope, room, delta)
    return cached


def _landing_error_problem(prob: LCVXProblem) -> cp.Problem:
    """Problem 1 of G-FOLD on ``prob``'s variables and Parameters (built once, cached on ``prob``)."""
    cached = prob.__dict__.get("_landing_error")
    if cached is None:
        n = prob.n
        pad = prob.pieces[-1][0] / LENGTH_SCALE if prob.pieces else 1e3
        cons = [c for c in prob.problem.constraints if c is not prob.target_constraint]
        cons += [prob.r[n, 2] == prob.p_rf[2], cp.abs(prob.r[n, :2]) <= pad]
        cached = prob.__dict__["_landing_error"] = cp.Problem(cp.Minimize(cp.norm(prob.r[n, :2], 2)), cons)
    return cached


def _terminal_function(cfg: Config, t_go_floor: float, t_latest: float) -> ca.Function:
    """The terminal law (t, t_f, r, v, r_f, v_f) -> a_cmd: ZEM/ZEV onto (r_f, v_f) at t_f, then a held descent velocity
    reaching the touchdown altitude by ``t_latest`` at about |v_f|."""
    t, t_f = ca.SX.sym("t"), ca.SX.sym("t_f")
    r, v, r_f, v_f = (ca.SX.sym(n, 3) for n in ("r", "v", "r_f", "v_f"))
    g = ca.DM(cfg.planet.gravity)
    t_go = time_to_go(t, t_f, t_go_floor)
    # eq. (classical_acc) on the error from a target moving at v_f through r_f at t_f: the target has no
    # acceleration, so the error obeys the lander's dynamics and ZEM/ZEV brings it to (r_f, v_f) at t_f
    track = zem_zev_acceleration(r - r_f - v_f * (t - t_f), v - v_f, g, t_go)
    # after t_f, (0, 0, -max(|v_f|, (z - z_f) / (t_latest - t))) held over one floor (eq. zeroeffort): touchdown by
    # t_latest at about |v_f|, not chasing a target below the touchdown altitude
    speed = ca.fmax(ca.fabs(v_f[2]), (r[2] - r_f[2]) / time_to_go(t, t_latest, t_go_floor))
    descend = zero_effort_velocity(v, g, t_go_floor, ca.vertcat(0.0, 0.0, -speed)) / t_go_floor
    return ca.Function("lcvx_mpc_terminal", [t, t_f, r, v, r_f, v_f], [ca.if_else(t < t_f, track, descend)])


class LCVXMPC:
    """The controller object of ``lcvx-mpc`` (``free_tf=False``) and ``lcvx-mpc-free`` (module docstring).

    Parameters
    ----------
    cfg : Config
        The flight's configuration (``[lcvx_mpc]``, vehicle, planet, terrain, ``scenario.t_f``).
    free_tf : bool, optional
        Optimise t_f at the first plan (golden section), then shrink the horizon to it (default False).
    """

    def __init__(self, cfg: Config, free_tf: bool = False) -> None:
        self.cfg = cfg
        self.options = cfg.lcvx_mpc
        self.free_tf = bool(free_tf)
        self.rate_hz = self.options.rate_hz
        t_f = cfg.scenario.t_f
        if not isinstance(t_f, (int, float)) or isinstance(t_f, bool):
            raise ConfigError(
                f"lcvx-mpc needs a numeric scenario.t_f, got {t_f!r}; give t_f in seconds "
                f"(lcvx-mpc-free chooses its own)"
            )
        self.t_end = float(t_f)  # the flight ends here
        self.t_f_config = self.t_end - self.options.touchdown_lead_s  # the plans' final time
        name = "free_thrust_margin" if self.free_tf else "thrust_margin"
        if cfg.vehicle.thrust_min_n > getattr(self.options, name) * cfg.vehicle.t_max:
            raise ConfigError(
                f"lcvx_mpc.{name} = {getattr(self.options, name)} leaves a planning ceiling below "
                f"vehicle.thrust_min_n = {cfg.vehicle.thrust_min_n:g} N; raise the margin"
            )
        mpc_problem(cfg, "none")  # a bad setting is an error when the law is built, not in flight
        rate = cfg.guidance.rate_hz or self.rate_hz
        floor = TERMINAL_FLOOR_PERIODS / rate
        self._terminal = _terminal_function(cfg, floor, self.t_end - LATEST_BEFORE_END_S - floor)
        self.r_f, self.v_f = touchdown_target(cfg)
        self.reset()

    def reset(self) -> None:
        """Forget the plans and the records (called before each flight)."""
        self.plan: Plan | None = None
        self.t_f = self.t_f0 = self.t_f_config
        self.ceiling = self.max_ceiling = self._margin()
        self._missing = "none"  # the plan the last attempt lacked (_plan_to_site)
        self.t_plan = -math.inf
        self.handover_s = math.nan
        self.first_plan_ms = math.nan
        self.solve_ms: list[float] = []
        self.cpu_ms: list[float] = []  # process CPU time per re-plan: the compute, robust to a loaded machine
        self.events: list[tuple[float, str]] = []  # (t, "margin" | "infeasible" | "gfold" | "kept" | "terrain")

    # ------------------------------------------------------------------ flight
    def __call__(self, t, r, v, m) -> np.ndarray:
        """The command a_cmd [m/s^2] at time ``t`` from the seen ``r``, ``v`` and the mass ``m``.

        Parameters
        ----------
        t : float
            Time [s].
        r, v : array_like
            Position [m] and velocity [m/s] as the navigation reports them.
        m : float
            Mass [kg].
        """
        t = float(t)
        r, v = np.asarray(r, dtype=float).ravel(), np.asarray(v, dtype=float).ravel()
        if self.plan is None and math.isnan(self.first_plan_ms):
            self._first_plan(t, r, v, float(m))
        t_go = self.t_f - t
        if self.plan is None and t_go >= self.options.terminal_s and t - self.t_plan >= self.options.replan_s - 1e-9:
            self._first_plan(t, r, v, float(m))  # no plan yet (none was feasible): try again
        if t_go < self.options.terminal_s or self.plan is None:
            if math.isnan(self.handover_s):
                self.handover_s = t
            target = self.plan.target if self.plan is not None else self.r_f
            return np.asarray(self._terminal(t, self.t_f, r, v, target, self.v_f), dtype=float).ravel()
        if t - self.t_plan >= self.options.replan_s - 1e-9:
            self._replan(t, r, v, float(m), t_go)
        return self.plan.command(t)

    def _first_plan(self, t: float, r, v, m: float) -> None:
        """The converged open-loop optimum from the first state (free t_f: by golden section), within the margin
        if it can be, else under the first raised ceiling (in steps of :data:`CEILING_STEP`) that is feasible."""
        start = time.perf_counter()
        self.t_plan = t
        for i, ceiling in enumerate(self._ceilings()):
            res, prob = self._reference_plan(t, r, v, m, ceiling)
            if res.ok:
                if i:
                    self.ceiling = self.max_ceiling = ceiling
                    self.events.append((t, "margin"))
                if self.free_tf:
                    self.t_f = t + res.tf_s
                self.t_f0 = self.t_f
                self.plan = plan_from_result(res, prob, t)
                break
        else:  # no plan up to T_max: ZEM/ZEV until a re-plan finds one
            self.events.append((t, "infeasible"))
        self.first_plan_ms = (time.perf_counter() - start) * 1e3

    def _reference_plan(self, t: float, r, v, m: float, ceiling: float) -> tuple[LCVXResult, LCVXProblem]:
        """The converged plan under ``ceiling``: terrain-free, or with the exact terrain when its path hits the steps."""
        exact = mpc_problem(self.cfg, "exact")
        for mode in ("none", "exact"):
            prob = mpc_problem(self.cfg, mode, "reference", ceiling)
            res = (
                prob.solve_free_tf(r, v, m, verify=False)
                if self.free_tf
                else prob.solve(r, v, m, self.t_f - t, verify=False, explain=False)
            )
            if mode == "none" and res.ok:
                res.switch_nodes = exact.interval_switches(res.r, res.v, res.tf_s)
            if not res.ok or res.switch_nodes is not None:
                break
        return res, prob

    def _replan(self, t: float, r, v, m: float, t_go: float) -> None:
        """One re-plan from the seen state; its fallbacks; its record."""
        start, cpu = time.perf_counter(), time.process_time()
        self.t_plan = t
        q, switch = self.plan.guess(mpc_problem(self.cfg, "none"), t, t_go, m)
        plan = None
        base = self._margin()
        if self.ceiling > base + 1e-12:  # a released margin is taken back as soon as a plan within it exists
            plan = self._plan_to_site(t, r, v, m, t_go, q, switch, base)
            if plan is not None:
                self.ceiling = base
        if plan is None:
            plan = self._lowest_ceiling_plan(t, r, v, m, t_go, q, switch)
        latest = min(self.t_end - LATEST_BEFORE_END_S, self.t_f0 + self.options.touchdown_lead_s)
        # the touchdown lead is the last reserve: land later, when the horizon was short for the thrust (a terrain-free
        # plan was missing); not when the terrain's pieces were (a path that cannot clear a step now, at T_max)
        if plan is None and self._missing == "none" and self.t_f < latest - 1e-6:
            t_late = latest - t
            plan = self._plan_to_site(t, r, v, m, t_late, q, switch, 1.0)
            if plan is not None:
                self.t_f = t + t_late
                self.max_ceiling = 1.0
                self.events.append((t, "late"))
        if plan is None:
            self.events.append((t, "infeasible"))
            plan = landing_error_plan(
                mpc_problem(self.cfg, "exact", ceiling=1.0), r, v, m, t_go, t, q, switch, self.r_f, self.v_f
            )
            self.events.append((t, "gfold" if plan is not None else "kept"))
        if plan is not None:
            self.plan = plan
        self.solve_ms.append((time.perf_counter() - start) * 1e3)
        self.cpu_ms.append((time.process_time() - cpu) * 1e3)

    def _lowest_ceiling_plan(self, t: float, r, v, m: float, t_go: float, q, switch) -> Plan | None:
        """The plan at the lowest step of the thrust ceiling, from the flight's ceiling up to T_max, that has one.

        The flight's ceiling first: it has the plan of almost every re-plan. When it has none: a plan's
        feasibility grows with the ceiling (a higher ceiling relaxes one bound of the same problem), so the
        steps above are searched by bisection, after T_max (no plan there: none at any step). When the plan
        missing at the flight's ceiling was the terrain-free one, the least ceiling of the terrain-free plans
        (:func:`least_ceiling`, one solve) skips the steps below it and is tried first. Where the feasibility is
        monotone this finds the step that trying every step upwards finds (the rule before,
        docs/lcvx-mpc.md), in at most 6 attempts instead of 8, and in 2 when the least ceiling is right.
        """
        steps = self._ceilings()
        args = (t, r, v, m, t_go, q, switch)
        plan = self._plan_to_site(*args, steps[0])
        if plan is not None or len(steps) == 1:
            return plan
        lo = 1
        if self._missing == "none":  # no terrain-free plan: skip the steps below its least ceiling
            needed = least_ceiling(mpc_problem(self.cfg, "none", ceiling=steps[0]), r, v, m, t_go, q, steps[0])
            if needed is None:
                return None  # none up to T_max
            lo = max(1, next((i for i, c in enumerate(steps) if c >= needed - CEILING_TOL), len(steps) - 1))
            plan = self._plan_to_site(*args, steps[lo])
            if plan is not None:
                return self._raised(t, steps[lo], plan)
            lo += 1
            if lo == len(steps):
                return None
        hi = len(steps) - 1
        plan = self._plan_to_site(*args, steps[hi])
        if plan is None:
            return None
        while lo < hi:  # no plan below steps[lo]; a plan at steps[hi]
            mid = (lo + hi) // 2
            found = self._plan_to_site(*args, steps[mid])
            if found is not None:
                hi, plan = mid, found
            else:
                lo = mid + 1
        return self._raised(t, steps[hi], plan)

    def _raised(self, t: float, ceiling: float, plan: Plan) -> Plan:
        """``plan``, found at ``ceiling`` above the flight's: the ceiling raised to it, recorded as a release."""
        self.events.append((t, "margin"))
        self.ceiling = ceiling
        self.max_ceiling = max(self.max_ceiling, ceiling)
        return plan

    def _margin(self) -> float:
        """The configured thrust margin of this law (a fraction of T_max)."""
        return self.options.free_thrust_margin if self.free_tf else self.options.thrust_margin

    def _ceilings(self) -> list[float]:
        """The flight's ceiling so far, then up in steps of :data:`CEILING_STEP` to 1 (fractions of T_max)."""
        steps = math.ceil((1.0 - self.ceiling) / CEILING_STEP - 1e-9)
        return [min(1.0, self.ceiling + i * CEILING_STEP) for i in range(steps + 1)]

    def _plan_to_site(self, t, r, v, m, t_go, q, switch, ceiling) -> Plan | None:
        """The minimum-fuel plan to the site under the thrust ceiling (terrain-free first), None if infeasible.

        Each solve expands about the warm start ``q`` only (``guess_only``). Sets ``_missing`` to the plan that
        was infeasible: ``"none"`` (terrain-free) or ``"exact"`` (the exact terrain's, the terrain-free path hit
        the steps).
        """
        fast, exact = mpc_problem(self.cfg, "none", ceiling=ceiling), mpc_problem(self.cfg, "exact", ceiling=ceiling)
        self._missing = "none"
        res = fast.solve(r, v, m, t_go, verify=False, q_guess=q, explain=False, guess_only=True)
        if not res.ok:
            return None
        sw = exact.interval_switches(res.r, res.v, t_go)
        if sw is not None:
            res.switch_nodes = sw
            return plan_from_result(res, fast, t)
        self.events.append((t, "terrain"))
        self._missing = "exact"
        res = exact.solve(
            r,
            v,
            m,
            t_go,
            verify=False,
            q_guess=q,
            switch_nodes=switch,
            search_switches=False,
            explain=False,
            guess_only=True,
        )
        if not res.ok:
            return None
        plan = plan_from_result(res, exact, t)
        if switch is not None and self.plan is not None and tuple(res.switch_nodes or ()) == tuple(switch):
            # the entry times the nodes were rounded from, not the rounded ones: rounding on a horizon that shrinks
            # with N fixed keeps a node's index, so its time would creep towards t_f by (1 - k / N) of every second
            plan.switch_times = tuple(ts for ts in self.plan.switch_times if ts > t)
        return plan

    # ----------------------------------------------------------------- records
    def stats(self) -> dict:
        """The flight's re-plan record (JSON-safe): counts, fallbacks and solve times.

        Returns
        -------
        dict
            ``replans`` (re-plans after the first plan), ``margin_releases`` (re-plans feasible only above
            the thrust margin), ``late_plans`` (re-plans feasible only with a later final time, within the
            touchdown lead), ``replan_failures`` (re-plans with no plan to the site up to T_max),
            ``gfold_fallbacks`` (of those, minimum-landing-error plans flown), ``kept_plan`` (of those,
            re-plans that kept the last plan), ``terrain_replans`` (re-plans that needed the exact terrain
            pieces), ``solve_ms_median``, ``solve_ms_p99``, ``solve_ms_max`` (wall time per re-plan [ms]),
            ``cpu_ms_median``, ``cpu_ms_p99`` (this process's CPU time per re-plan [ms]: the same on a busy machine),
            ``first_plan_ms``, ``handover_s`` (time of the hand-over to ZEM/ZEV), ``t_f_s`` (the plans'
            final time), ``max_ceiling`` (the highest thrust ceiling a plan was made under, a fraction of T_max)
            and ``landing_plan``, what the landing was planned as (:meth:`landing_plan`).
        """
        kinds = [k for _, k in self.events]
        ms = np.asarray(self.solve_ms) if self.solve_ms else np.full(1, math.nan)
        cpu = np.asarray(self.cpu_ms) if self.cpu_ms else np.full(1, math.nan)
        return dict(
            replans=len(self.solve_ms),
            margin_releases=kinds.count("margin"),
            late_plans=kinds.count("late"),
            replan_failures=kinds.count("infeasible"),
            gfold_fallbacks=kinds.count("gfold"),
            kept_plan=kinds.count("kept"),
            terrain_replans=kinds.count("terrain"),
            solve_ms_median=float(np.median(ms)),
            solve_ms_p99=float(np.percentile(ms, 99)),
            solve_ms_max=float(np.max(ms)),
            cpu_ms_median=float(np.median(cpu)),
            cpu_ms_p99=float(np.percentile(cpu, 99)),
            first_plan_ms=float(self.first_plan_ms),
            handover_s=float(self.handover_s),
            t_f_s=self.t_f,
            max_ceiling=float(self.max_ceiling),
            landing_plan=self.landing_plan(),
        )

    def landing_plan(self) -> str:
        """What the flight's landing was planned as, the least bad first.

        Returns
        -------
        str
            ``"no plan"`` (no plan to the site or the pad up to T_max at any re-plan: ZEM/ZEV all along),
            ``"landing error"`` (the last plan was G-FOLD's minimum-landing-error plan: the least miss),
            ``"late"`` (a plan to the site only with a later final time, within the touchdown lead),
            ``"margin released"`` (plans to the site only above the thrust margin: less reserve against the
            disturbances than the margin), ``"within margin"`` (every plan within the margin, at the final time).
        """
        kinds = {k for _, k in self.events}
        if self.plan is None:
            return "no plan"
        if self.plan.kind == "gfold":
            return "landing error"
        if "late" in kinds:
            return "late"
        return "margin released" if self.max_ceiling > self._margin() + 1e-12 else "within margin"
