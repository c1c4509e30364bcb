"""The convex problem of the reference (AP07 Problem 4): variables, constraints and cvxpy Parameters.

:class:`LCVXProblem` compiles the problem once and solves it for any initial
state and final time by re-linearisation (package docstring). The exact
terrain's piece assignment (:mod:`mss_casadi.lcvx.terrain`), the final-time search
(:mod:`.tfsearch`) and the verification (:mod:`.verify`) are functions of the
problem; the methods of the same names call them.
"""

from __future__ import annotations

import math
import time
import warnings

import cvxpy as cp
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.lcvx import terrain as _terrain
from mss_casadi.lcvx import tfsearch as _tfsearch
from mss_casadi.lcvx.canonical import CanonicalClarabel, assign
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
from mss_casadi.lcvx.result import TERRAIN_MODES, LCVXResult
from mss_casadi.lcvx.verify import make_result
from mss_casadi.model.config import Planet, Terrain, Vehicle
from mss_casadi.status import INFEASIBLE, SOLVER_ERROR
from mss_casadi.validate import integer, number, positive

__all__ = ["LCVXProblem"]

_Z_FLOOR = math.log(1e-6)  # ln(m/m_ref) bound standing in for "no bound"


def _optional(name: str, value, check) -> float | None:
    """None, or ``number(name, value)`` passed through ``check`` (which raises on a bad value)."""
    if value is None:
        return None
    x = number(name, value)
    check(x)
    return x


def _glide_slope(gs: float) -> None:
    if not 0.0 <= gs < 90.0:
        raise ConfigError(f"glide_slope_deg = {gs} must be in [0, 90) degrees from the horizontal; e.g. 4")


def _pointing(deg: float) -> None:
    if not 0.0 < deg <= 180.0:
        raise ConfigError(f"pointing_deg = {deg} must be in (0, 180] degrees from +z; e.g. 90, or 180 for no cone")


def _altitude_floor(ma: float) -> None:
    if ma > 0:
        raise ConfigError(
            f"min_altitude = {ma} m must be <= 0 (the landing target is at altitude 0); "
            f"use terrain_mode or glide_slope_deg to keep the path high"
        )


def _thrust_bounds(vehicle: Vehicle, rho1, rho2) -> tuple[float, float]:
    rho2 = vehicle.t_max if rho2 is None else positive("rho2", rho2)
    rho1 = vehicle.thrust_min_n if rho1 is None else number("rho1", rho1)
    if rho1 < 0:
        raise ConfigError(f"rho1 = {rho1!r} must be >= 0 [N]; give 0 for an engine that can shut down")
    if rho1 > rho2:
        raise ConfigError(f"rho1 = {rho1} N exceeds rho2 = {rho2} N; need 0 <= rho1 <= rho2")
    return rho1, rho2


class LCVXProblem:
    """Fuel-optimal powered descent by lossless convexification (AP07 Problem 4), compiled once.

    Parameters
    ----------
    vehicle, planet : Vehicle, Planet
        Isp, T_max, m0 and the optional dry mass; gravity g and g_e.
    n_nodes : int
        Number of intervals N (N + 1 nodes), in [2, :data:`~mss_casadi.lcvx.common.MAX_NODES`] (1000).
    rho1, rho2 : float
        Thrust bounds [N] (AP07 (5)); defaults ``vehicle.thrust_min_n`` and ``vehicle.t_max``.
    pointing_deg : float, optional
        Thrust-pointing cone [deg] about +z (AP07's pointing constraint, Acikmese, Carson & Blackmore 2013):
        ``u_z >= cos(theta) sigma`` on every interval; default ``vehicle.pointing_max_deg`` (180: none).
    glide_slope_deg : float, optional
        Glide-slope angle gamma from the horizontal (AP07 (9)): ``tan(gamma) ||(x, y)|| <= z`` at every node.
    min_altitude : float, optional
        Altitude floor ``z >= min_altitude`` at every node (<= 0, the target's altitude).
    terrain_mode : {"none", "convex", "exact"}
        Terrain variant (package docstring).
    terrain : Terrain, optional
        The stepped terrain (default: the paper's) for ``"convex"``/``"exact"``.
    alpha : float, optional
        Mass-flow coefficient [s/m] (AP07 (2)); default ``1 / (Isp g_e)``. AP07's
        canted engines use ``1 / (Isp g_e cos 27 deg)``.
    solver, solver_options : str, dict
        cvxpy solver name (default CLARABEL) and its options (defaults: tight tolerances).
    fuel_tol, max_iterations : float, int
        Re-linearisation stops when the fuel changes by less than ``fuel_tol`` [kg] or after
        ``max_iterations`` solves.
    compact_terrain : bool
        Exact terrain's compact rows (default; :func:`~mss_casadi.lcvx.terrain.exact_constraints`).

    Examples
    --------
    >>> from mss_casadi.model.config import Vehicle, Planet
    >>> prob = LCVXProblem(Vehicle(), Planet(), n_nodes=50)
    >>> res = prob.solve((1051.86, 562.15, 2459.07), (-165.0, -26.91, 9.45), 1905.0, 100.0)
    >>> res.status
    'optimal'
    """

    reuse_solver = (
        True  #: keep the solver object between solves (cvxpy warm_start); lcvx.mpc sets False (its docstring)
    )
    #: Solve with Clarabel on the canonical data (:mod:`mss_casadi.lcvx.canonical`): the same solutions to the bit,
    #: without cvxpy's per-solve chain and without the multipliers (the searches that read them go through cvxpy).
    #: lcvx.mpc sets it on its problems; default False.
    direct = False
    #: Re-linearisation stops without the confirming solve when the next solve's fuel change predicted from the
    #: thrust bounds' multipliers (:meth:`_predicted_change`) is below this [kg]; 0 (default): every re-linearisation
    #: ends with a solve that moved the fuel by less than ``fuel_tol``. Set only inside the searches
    #: (:func:`mss_casadi.lcvx.tfsearch.fast_search`); the reported solve always confirms.
    predicted_stop_kg = 0.0
    #: Exact terrain, compact layout: the entry-node search skips, unsolved, a move whose saving bound from the
    #: terrain rows' multipliers (:func:`mss_casadi.lcvx.terrain.saving_bound`) is below the smallest saving it
    #: takes; False (default): every move is solved. Set only inside the searches (``fast_search``).
    screen_moves = False

    def __init__(
        self,
        vehicle: Vehicle | None = None,
        planet: Planet | None = None,
        *,
        n_nodes: int = 100,
        rho1: float | None = None,
        rho2: float | None = None,
        pointing_deg: float | None = None,
        glide_slope_deg: float | None = None,
        min_altitude: float | None = None,
        terrain_mode: str = "none",
        terrain: Terrain | None = None,
        alpha: float | None = None,
        solver: str = "CLARABEL",
        solver_options: dict | None = None,
        fuel_tol: float = 1e-3,
        max_iterations: int = 40,
        compact_terrain: bool = True,
    ) -> None:
        self.vehicle = vehicle if vehicle is not None else Vehicle()
        self.planet = planet if planet is not None else Planet()
        if not isinstance(self.vehicle, Vehicle) or not isinstance(self.planet, Planet):
            raise ConfigError("vehicle and planet must be mss_casadi.model.config.Vehicle and Planet instances")
        self.n = node_count("n_nodes", n_nodes)
        self.rho1, self.rho2 = _thrust_bounds(self.vehicle, rho1, rho2)
        self.pointing_deg = _optional(
            "pointing_deg", self.vehicle.pointing_max_deg if pointing_deg is None else pointing_deg, _pointing
        )
        self.alpha = 1.0 / (self.vehicle.isp * self.planet.g_e) if alpha is None else positive("alpha", alpha)
        self.glide_slope_deg = _optional("glide_slope_deg", glide_slope_deg, _glide_slope)
        self.min_altitude = _optional("min_altitude", min_altitude, _altitude_floor)
        if terrain_mode not in TERRAIN_MODES:
            raise ConfigError(f"terrain_mode = {terrain_mode!r} is unknown; choose one of {list(TERRAIN_MODES)}")
        self.terrain_mode = terrain_mode
        if terrain is not None and not isinstance(terrain, Terrain):
            raise ConfigError(f"terrain = {terrain!r} must be a mss_casadi.model.config.Terrain")
        self.terrain = terrain if terrain is not None else (Terrain() if terrain_mode != "none" else None)
        # exact-terrain pieces, top first: (lateral bound [m], floor [m])
        self.pieces = _terrain.terrain_pieces(self.terrain) if self.terrain is not None else []
        self.solver = check_solver(solver)
        self.solver_options = default_solver_options(self.solver) | dict(solver_options or {})
        self.fuel_tol = positive("fuel_tol", fuel_tol)
        self.max_iterations = integer("max_iterations", max_iterations, 1)
        self.compact_terrain = bool(compact_terrain)
        self.m_ref = self.vehicle.m0
        self._build()

    # ---------------------------------------------------------------- build
    def _build(self) -> None:
        n = self.n
        self.p_r0 = cp.Parameter(3, name="r0")
        self.p_v0 = cp.Parameter(3, name="v0")
        self.p_q0 = cp.Parameter(name="ln_m0")  # ln(m0 / m_ref)
        self.p_dt = cp.Parameter(nonneg=True, name="dt")
        self.p_h2 = cp.Parameter(nonneg=True, name="half_dt2")
        self.p_adt = cp.Parameter(nonneg=True, name="alpha_dt")
        self.p_mu2 = cp.Parameter(n, nonneg=True, name="mu2")  # rho2 e^-z0
        self.p_c2 = cp.Parameter(n, name="c2")  # mu2 (1 + q0)
        self.p_qlo = cp.Parameter(n + 1, name="q_lo")
        self.p_qhi = cp.Parameter(n + 1, name="q_hi")
        r = cp.Variable((n + 1, 3), name="r")
        v = cp.Variable((n + 1, 3), name="v")
        q = cp.Variable(n + 1, name="q")  # ln(m / m_ref)
        u = cp.Variable((n, 3), name="u")
        s = cp.Variable(n, name="sigma")
        self.r, self.v, self.q, self.u, self.s = r, v, q, u, s
        acc = u + np.tile(np.array(self.planet.gravity) / ACC_SCALE, (n, 1))
        # final state: at rest at the site (0), unless lcvx.mpc sets another (a soft touchdown, G-FOLD's fallback)
        self.p_rf = cp.Parameter(3, name="r_f", value=np.zeros(3))
        self.p_vf = cp.Parameter(3, name="v_f", value=np.zeros(3))
        self.target_constraint = r[n] == self.p_rf
        cons = [r[0] == self.p_r0, v[0] == self.p_v0, q[0] == self.p_q0, self.target_constraint, v[n] == self.p_vf]
        cons += zoh_constraints(r, v, acc, self.p_dt, self.p_h2)  # exact zero-order hold of u, sigma (AP07 (34))
        self.thrust_ceiling = self.p_c2 - cp.multiply(self.p_mu2, q[:-1])  # tangent of rho2 e^-q, AP07 (37)
        self.thrust_upper = s <= self.thrust_ceiling
        self.mass_floor = q >= self.p_qlo  # the max-burn mass, AP07 (38)
        cons += [
            q[1:] == q[:-1] - self.p_adt * s,
            cp.norm(u, 2, axis=1) <= s,  # AP07 (35)
            self.thrust_upper,
            self.mass_floor,
            q <= self.p_qhi,
        ]
        cons += self._lower_bound_and_paths(r, v, q, s)
        self.problem = cp.Problem(cp.Maximize(q[n]), cons)

    def _lower_bound_and_paths(self, r, v, q, s) -> list:
        """Lower thrust bound, dry mass, glide slope, altitude floor and terrain constraints."""
        n = self.n
        cons = []
        if self.rho1 > 0:
            # mu1 (1 - dq + dq^2/2) <= sigma with dq = q - q0, expanded: a1 - b1 q + c1 q^2 (AP07 (36))
            self.p_a1 = cp.Parameter(n, name="a1")
            self.p_b1 = cp.Parameter(n, name="b1")
            self.p_c1 = cp.Parameter(n, nonneg=True, name="c1")
            self.thrust_lower = (
                self.p_a1 - cp.multiply(self.p_b1, q[1:]) + cp.multiply(self.p_c1, cp.square(q[1:])) <= s
            )
            cons.append(self.thrust_lower)
        else:
            cons.append(s >= 0)
        if self.pointing_deg < 180.0:  # n^T T >= cos(theta) Gamma; T = u m(t) on an interval keeps its direction
            cons.append(self.u[:, 2] >= math.cos(math.radians(self.pointing_deg)) * s)
        if self.vehicle.dry_mass is not None:
            cons.append(q[n] >= math.log(self.vehicle.dry_mass / self.m_ref))
        if self.glide_slope_deg is not None:
            cons.append(math.tan(math.radians(self.glide_slope_deg)) * cp.norm(r[:, :2], 2, axis=1) <= r[:, 2])
        if self.min_altitude is not None:
            cons.append(r[:, 2] >= self.min_altitude / LENGTH_SCALE)
        if self.terrain_mode == "convex":
            self.terrain_lines = _terrain.convex_terrain_lines(self.terrain)
            cons += _terrain.convex_constraints(self.terrain_lines, r)
        elif self.terrain_mode == "exact":
            params, more = _terrain.exact_constraints(r, v, n, compact=self.compact_terrain)
            self.p_wlat, self.p_floor, self.p_hdt = params["wlat"], params["floor"], params["hdt"]
            self.p_node_pieces = (params["wnode"], params["fnode"]) if self.compact_terrain else None
            # compact layout: the rows of the interval points, then of the nodes, 4 lateral and 1 floor each
            self.terrain_rows = more if self.compact_terrain else None
            cons += more
        return cons

    # ------------------------------------------------------------ parameters
    def _mass_profiles(self, m0: float, tf: float):
        t = np.linspace(0.0, tf, self.n + 1)
        m_maxburn = m0 - self.alpha * self.rho2 * t
        q_lo = np.where(m_maxburn > 0, np.log(np.maximum(m_maxburn, 1e-300) / self.m_ref), _Z_FLOOR)
        q_lo = np.maximum(q_lo, _Z_FLOOR)
        q_hi = (
            np.log((m0 - self.alpha * self.rho1 * t) / self.m_ref)
            if self.rho1 > 0
            else np.full(self.n + 1, math.log(m0 / self.m_ref))
        )
        return t, q_lo, q_hi

    def floor_slope(self, m0: float, tf: float) -> np.ndarray:
        """d q_lo / d rho2 [1/N] of the max-burn floor of :meth:`_mass_profiles` (N + 1,): -alpha t / (m0 - alpha rho2 t)
        where the floor is a mass, 0 where it stands in for no bound."""
        t, q_lo, _ = self._mass_profiles(m0, tf)
        m_burn = m0 - self.alpha * self.rho2 * t
        moves = (m_burn > 0) & (q_lo > _Z_FLOOR)
        return np.where(moves, -self.alpha * t / np.where(moves, m_burn, 1.0), 0.0)

    def _expansion(self, q0: np.ndarray) -> dict:
        """The thrust bounds' coefficients about the expansion point q0 (N + 1,) (AP07 (36)-(37)): ``mu2``, ``c2``
        and, with rho1 > 0, ``a1``, ``b1``, ``c1`` (the Parameters of the same names)."""
        emz = np.exp(-(q0 + math.log(self.m_ref)))
        mu2 = self.rho2 * emz[:-1] / ACC_SCALE
        out = dict(mu2=mu2, c2=mu2 * (1.0 + q0[:-1]))
        if self.rho1 > 0:
            ql = q0[1:]
            mu1 = self.rho1 * emz[1:] / ACC_SCALE
            out.update(a1=mu1 * (1.0 + ql + 0.5 * ql**2), b1=mu1 * (1.0 + ql), c1=0.5 * mu1)
        return out

    def _set_expansion(self, q0: np.ndarray) -> None:
        """Expansion point q0 (N + 1,) of the thrust bounds (AP07 (36)-(37))."""
        for name, value in self._expansion(q0).items():
            assign(getattr(self, "p_" + name), value)

    def _bound_room(self, coef: dict, q: np.ndarray, s: np.ndarray) -> list:
        """Room ``rhs - lhs`` of the thrust bounds with the coefficients ``coef`` (:meth:`_expansion`) at the point
        (q, sigma): the upper bound's, then (rho1 > 0) the lower bound's."""
        room = [coef["c2"] - coef["mu2"] * q[:-1] - s]
        if self.rho1 > 0:
            room.append(s - (coef["a1"] - coef["b1"] * q[1:] + coef["c1"] * q[1:] ** 2))
        return room

    def _predicted_change(self, q0: np.ndarray, m0: float) -> float:
        """Predicted fuel change [kg] of the next re-linearisation after a solve expanded about ``q0``.

        Expanding about the solution q1 instead moves each thrust bound at the solution by the change of its room
        (:meth:`_bound_room`); the bound's multiplier prices that move (first order): the prediction is
        ``|sum(multiplier x room change)|`` in ln-mass units, converted to kilograms at the final mass.
        """
        q1, s1 = self.q.value, self.s.value
        cons = [self.thrust_upper] + ([self.thrust_lower] if self.rho1 > 0 else [])
        old = self._bound_room(self._expansion(q0), q1, s1)
        new = self._bound_room(self._expansion(q1), q1, s1)
        dq = sum(float(np.dot(c.dual_value, b - a)) for c, a, b in zip(cons, old, new))
        return abs(dq) * self.m_ref * math.exp(float(q1[-1]))

    def _set_state(self, r0, v0, m0, tf) -> tuple[np.ndarray, np.ndarray]:
        dt = tf / self.n / TIME_SCALE
        assign(self.p_r0, np.asarray(r0) / LENGTH_SCALE)
        assign(self.p_v0, np.asarray(v0) / VEL_SCALE)
        assign(self.p_q0, math.log(m0 / self.m_ref))
        assign(self.p_dt, dt)
        assign(self.p_h2, 0.5 * dt * dt)
        assign(self.p_adt, self.alpha * ACC_SCALE * TIME_SCALE * dt)
        if self.terrain_mode == "exact":
            assign(self.p_hdt, 0.5 * dt)
        _, q_lo, q_hi = self._mass_profiles(m0, tf)
        assign(self.p_qlo, q_lo)
        assign(self.p_qhi, q_hi)
        return q_lo, q_hi

    # ----------------------------------------------------------------- solves
    def _solve_once(self) -> str:
        """One convex solve of this problem (:meth:`solve_problem`)."""
        return self.solve_problem(self.problem)

    def solve_problem(self, problem: cp.Problem) -> str:
        """One convex solve of ``problem`` (this problem's, or one built on its variables and Parameters, e.g.
        G-FOLD's landing-error problem); returns the cvxpy status (or "solver_error: ...").

        With :attr:`direct` (CLARABEL, and no search reading the multipliers), Clarabel on the canonical data
        (:class:`~mss_casadi.lcvx.canonical.CanonicalClarabel`, compiled once per problem); else ``problem.solve``.
        """
        if self.direct and self.solver == "CLARABEL" and not (self.screen_moves or self.predicted_stop_kg > 0):
            return self.canonical(problem).solve()
        try:
            with warnings.catch_warnings():  # "optimal_inaccurate" is reported in the result instead
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=self.solver, warm_start=self.reuse_solver, **self.solver_options)
        except cp.error.SolverError as exc:
            return f"{SOLVER_ERROR}: {exc}"
        return problem.status

    def canonical(self, problem: cp.Problem) -> CanonicalClarabel:
        """The :class:`~mss_casadi.lcvx.canonical.CanonicalClarabel` of ``problem`` (this problem's, or one built on
        its variables and Parameters, e.g. G-FOLD's landing-error problem) at this problem's solver options, built
        once and kept."""
        cache = self.__dict__.setdefault("_canonical", {})
        solver = cache.get(id(problem))
        if solver is None:
            solver = cache[id(problem)] = CanonicalClarabel(problem, self.solver_options)
        return solver

    def _fuel(self, m0: float) -> float:
        return m0 - self.m_ref * math.exp(float(self.q.value[-1]))

    def _snapshot(self) -> dict:
        snap = dict(
            r=self.r.value.copy(),
            v=self.v.value.copy(),
            q=self.q.value.copy(),
            u=self.u.value.copy(),
            s=self.s.value.copy(),
        )
        if self.screen_moves and getattr(self, "terrain_rows", None) is not None:  # they price a move of the pieces
            snap["terrain_duals"] = [np.array(c.dual_value, dtype=float) for c in self.terrain_rows]
        return snap

    def _relinearise(self, m0: float, q_guesses: list[np.ndarray]) -> tuple[dict | None, str, list]:
        """Re-linearisation loop from the first feasible guess; returns (snapshot, status, fuel history)."""
        status = cp.INFEASIBLE
        for guess in q_guesses:
            self._set_expansion(guess)
            status = self._solve_once()
            if status in SOLVED:
                break
        if status not in SOLVED:
            return None, status, []
        history = [self._fuel(m0)]
        change = math.inf
        best = self._snapshot()
        q0 = guess
        while len(history) < self.max_iterations and change >= self.fuel_tol:
            if self.predicted_stop_kg > 0 and self._predicted_change(q0, m0) < self.predicted_stop_kg:
                break  # the next solve would move the fuel by less than predicted_stop_kg (searches only)
            q0 = best["q"]
            self._set_expansion(q0)
            st = self._solve_once()
            if st not in SOLVED:
                break  # keep the last good iterate (it is feasible for the exact bounds' inner approximation)
            history.append(self._fuel(m0))
            change = abs(history[-1] - history[-2])
            best = self._snapshot()
            status = st
        return best, status, history

    def solve(
        self,
        r0,
        v0,
        m0=None,
        tf=None,
        *,
        verify: bool = True,
        q_guess: np.ndarray | None = None,
        switch_nodes: tuple[int, ...] | None = None,
        search_switches: bool = True,
        explain: bool = True,
        search_step: int | None = None,
        guess_only: bool = False,
    ) -> LCVXResult:
        """Fuel-optimal trajectory for a fixed final time ``tf`` [s].

        ``r0``, ``v0`` (3,): initial position [m] and velocity [m/s] (landing site at the origin, z up); ``m0``
        [kg] (default ``vehicle.m0``). ``verify``: re-integrate with CVODES and compute the diagnostics.
        ``q_guess`` (N + 1,): ln(m / m0_vehicle) profile to expand about first (warm start). Exact terrain:
        ``switch_nodes``, initial entry nodes of the lower pieces; ``search_switches``, coordinate search over
        them, first step ``search_step`` (default N // 50). Returns ``status == INFEASIBLE`` (with ``reason``)
        rather than an exception when no trajectory exists. ``explain``: when the solve fails, compare ``tf``
        with the minimum feasible final time (:func:`mss_casadi.lcvx.tfsearch.explain_failure`), so that a
        horizon too short for the thrust is reported as infeasible, not as a solver failure. ``guess_only``:
        expand about ``q_guess`` only, without AP07's max-burn profile after it (lcvx-mpc's re-plans: over 60
        flights the max-burn profile never made feasible a re-plan that its warm start did not, docs/lcvx-mpc.md).
        """
        if tf is None:
            raise ConfigError("tf is required for solve(); use solve_free_tf() for a free final time")
        r0, v0, m0, tf = self._check_inputs(r0, v0, m0, tf)
        t_start = time.perf_counter()
        why = self._precheck(r0)
        if why:
            return LCVXResult(
                status=INFEASIBLE, reason=why, tf_s=tf, solver=self.solver, terrain_mode=self.terrain_mode
            )
        q_lo, _ = self._set_state(r0, v0, m0, tf)
        # warm start (e.g. a neighbouring t_f of the golden-section search), then AP07's max-burn
        # profile; without a warm start the constant profile ln m0 is the fallback for long horizons
        if q_guess is not None:
            guesses = [array("q_guess", q_guess, self.n + 1)] + ([] if guess_only else [q_lo])
        else:
            guesses = [q_lo, np.full(self.n + 1, math.log(m0 / self.m_ref))]
        if self.terrain_mode == "exact":
            snap, status, hist, switch = _terrain.solve_exact(
                self, r0, v0, m0, tf, guesses, switch_nodes, search_switches, search_step
            )
        else:
            snap, status, hist = self._relinearise(m0, guesses)
            switch = None
        res = make_result(self, snap, status, hist, m0, tf, verify, switch, t_start)
        if explain and not res.ok:
            _tfsearch.explain_failure(self, res, r0, v0, m0)
        return res

    # ------------------------------------------------- terrain and final time
    def interval_switches(self, r, v, tf, *, tol: float = 1e-3) -> tuple[int, ...] | None:
        """Entry intervals of a descending piece assignment holding every interval's control points, or None.

        ``r`` (N + 1, 3) [m], ``v`` (N + 1, 3) [m/s] on this problem's grid of final time ``tf`` [s]
        (e.g. a terrain-free result). Not None means the trajectory is feasible for
        ``terrain_mode="exact"``: its whole path (not only its nodes) clears the terrain
        (:func:`mss_casadi.lcvx.terrain.interval_switches`).
        """
        return _terrain.interval_switches(self, r, v, tf, tol=tol)

    def is_feasible(self, r0, v0, m0, tf, *, max_burn_only: bool = False) -> bool:
        """Feasibility of one convex solve at ``tf`` (:func:`mss_casadi.lcvx.tfsearch.is_feasible`)."""
        return _tfsearch.is_feasible(self, r0, v0, m0, tf, max_burn_only=max_burn_only)

    def min_feasible_tf(
        self, r0, v0, m0=None, *, tol: float = 0.05, t_start: float = 10.0, t_cap: float = 2000.0
    ) -> float:
        """Smallest feasible final time [s] (:func:`mss_casadi.lcvx.tfsearch.min_feasible_tf`)."""
        return _tfsearch.min_feasible_tf(self, r0, v0, m0, tol=tol, t_start=t_start, t_cap=t_cap)

    def solve_free_tf(
        self,
        r0,
        v0,
        m0=None,
        bracket: tuple[float, float] | None = None,
        tol: float = 0.1,
        *,
        verify: bool = True,
        switch_search: str = "full",
        method: str = "golden",
    ) -> LCVXResult:
        """Fuel optimum over the final time (:func:`mss_casadi.lcvx.tfsearch.solve_free_tf`)."""
        return _tfsearch.solve_free_tf(
            self, r0, v0, m0, bracket, tol, verify=verify, switch_search=switch_search, method=method
        )

    # --------------------------------------------------------------- checks
    def _check_inputs(self, r0, v0, m0, tf):
        r0 = array("r0", r0, 3)
        v0 = array("v0", v0, 3)
        m0 = self.vehicle.m0 if m0 is None else positive("m0", m0)
        if self.vehicle.dry_mass is not None and m0 <= self.vehicle.dry_mass:
            raise ConfigError(f"m0 = {m0} kg must exceed the dry mass {self.vehicle.dry_mass} kg")
        tf = None if tf is None else positive("tf", tf)
        return r0, v0, m0, tf

    def _precheck(self, r0) -> str:
        """Readable reason when the problem is infeasible on its face (empty if not)."""
        return _precheck(self, r0)


def _precheck(prob: LCVXProblem, r0) -> str:
    """Glide slope, altitude floor and terrain at the initial position (empty if it passes)."""
    if prob.glide_slope_deg is not None:
        horiz = math.hypot(r0[0], r0[1])
        if r0[2] < math.tan(math.radians(prob.glide_slope_deg)) * horiz - 1e-9:
            elev = math.degrees(math.atan2(r0[2], horiz))
            return (
                f"the initial position is below the {prob.glide_slope_deg} deg glide slope "
                f"(its elevation seen from the target is {elev:.3g} deg)"
            )
    if prob.min_altitude is not None and r0[2] < prob.min_altitude:
        return f"the initial altitude {r0[2]} m is below min_altitude = {prob.min_altitude} m"
    if prob.terrain_mode != "none" and _terrain.start_piece(prob.pieces, r0) is None:
        return f"the initial position {tuple(r0)} is inside the terrain"
    if prob.terrain_mode == "convex":
        qn = max(abs(r0[0]), abs(r0[1]))
        f = max(sl * qn + b for sl, b in prob.terrain_lines)
        if r0[2] < f:
            return (
                f"the initial position is below the conservative convex terrain bound "
                f"(z = {r0[2]:.1f} m < {f:.1f} m); use terrain_mode='exact'"
            )
    return ""
