"""Fuel-optimal reference trajectory by lossless convexification (Acikmese & Ploen 2007).

The paper never compares its laws with the true fuel optimum; this module
computes it (README, section on the fuel-optimal reference). Labels "AP07 (n)" refer to the
equations of B. Acikmese and S. R. Ploen, "Convex programming approach to
powered descent guidance for Mars landing", JGCD 30(5), 2007.

Formulation (AP07 Problem 4, with the change of variables of AP07 (31)-(33))
----------------------------------------------------------------------------
Variables over ``N`` intervals and ``N + 1`` nodes ``t_k = k t_f / N``:
``u = T/m`` and ``sigma = Gamma/m`` (one per interval, held constant on it),
position ``r``, velocity ``v`` and ``z = ln m`` (one per node).

* Dynamics (AP07 (34)): r-dot = v, v-dot = u + g, z-dot = -alpha sigma,
  discretised by the **exact zero-order hold** of ``u`` and ``sigma``:
  ``r+ = r + dt v + dt^2/2 (u + g)``, ``v+ = v + dt (u + g)``,
  ``z+ = z - alpha dt sigma``. Holding ``u = T/m`` constant means the engine's
  thrust is ``T(t) = u_k m(t)``; re-integrating eq. (dynamics)
  (:func:`~mss_casadi.dynamics.point_mass_rhs`) with that thrust reproduces
  the nodes exactly when the relaxation is lossless (checked with CVODES on
  every result).
* Relaxed thrust constraint (AP07 (35)): ``||u_k|| <= sigma_k``.
* Thrust bounds (AP07 (36)) ``rho1 e^-z <= sigma <= rho2 e^-z`` by AP07's
  expansions about a mass profile ``z0``: the tangent (AP07 (37), upper) and
  the second-order expansion (AP07 (36), lower). Because the thrust is
  ``sigma_k m(t)`` and m decreases on an interval, the upper bound is imposed
  at the interval's first node and the lower bound at its last node, so the
  bounds hold on the whole interval. The tangent of the convex e^-z lies below
  it, so the upper bound is conservative about *any* z0; the quadratic lower
  bound is conservative where z >= z0.
* Mass bounds (AP07 (38)) ``ln(m0 - alpha rho2 t) <= z <= ln(m0 - alpha rho1 t)``,
  optional dry mass ``z_N >= ln m_dry``, optional glide slope (AP07 (9)),
  optional altitude floor, optional terrain (below). Objective: maximise z_N.

**Re-linearisation** (the first pitfall of AP07 on long horizons): AP07's single expansion
about the max-burn profile is very conservative on long horizons. The first
solve uses AP07's profile (falling back to the constant profile z0 = ln m0
when that is infeasible); each following solve expands about the previous
solution's z, until the fuel changes by less than ``fuel_tol`` (1e-3 kg). At
the fixed point z = z0 the expansions are exact, so the answer is the optimum
of the relaxed problem, not an artefact of the expansion point.

**Scaling**: lengths in km, time in units of 10 s (velocity 100 m/s,
acceleration 10 m/s^2), mass as ln(m / m_ref) with m_ref the vehicle's m0.

**DPP**: the initial state, ln m0, the step dt (and dt^2/2, alpha dt), the
expansion coefficients, the mass bounds and the terrain pieces are cvxpy
Parameters, so each re-solve reuses the compiled problem.

Terrain variants (``terrain_mode``)
-----------------------------------
``"none"``
    no terrain constraint;
``"convex"``
    ``z >= max_j (s_j ||(x, y)||_inf + b_j)``: the smallest convex
    piecewise-linear function through the origin lying on or above every step
    corner (w_j, h_j) (see :func:`convex_terrain_lines`); it lies above the
    stepped terrain everywhere, so the region is conservative;
``"exact"``
    the union of the convex pieces "above h_n", "||(x,y)||_inf <= w_n and
    z >= h_{n-1}", ..., "||(x,y)||_inf <= w_1 and z >= 0" visited in this
    order by a descending path; the interval at which the path enters each
    piece is chosen by coordinate search (each candidate one convex solve).
    Every *interval* is assigned a piece, and its whole arc is kept in it:
    with ``u`` held and constant gravity the position over an interval is a
    quadratic in time, the Bezier curve with control points ``r_k``,
    ``r_k + v_k dt/2``, ``r_{k+1}`` (:func:`_control_points`), and by the
    convex-hull property the arc lies in a convex piece when its three
    control points do. A switch node ends an interval of one piece and
    starts one of the next, so it lies in both. The path, not only the
    nodes, clears the terrain (:attr:`LCVXResult.min_path_clearance_m` >= 0
    up to the solver's tolerance).

The convex variant, the glide slope and the altitude floor are imposed at the nodes.

Free final time
---------------
:meth:`LCVXProblem.min_feasible_tf` bisects on feasibility (the paper's
t_f,min formula, Sec. 5.1, takes the square root of a negative number for the
nominal state and ignores the horizontal channels, so it is not used);
:meth:`LCVXProblem.solve_free_tf` runs a golden-section search on
[t_f,min, t_hi], extending the bracket upwards if the minimum sits at its top.

Energy-optimal problem
----------------------
:func:`energy_optimal` minimises the integral of a^T a on the double
integrator with the same zero-order-hold discretisation; without constraints
its solution converges (O(dt^2)) to the classical ZEM/ZEV (OGL) trajectory,
eq. (classical_acc).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import cvxpy as cp
import numpy as np

from .config import Planet, Terrain, Vehicle
from .dynamics import point_mass_rhs
from .errors import ConfigError

__all__ = [
    "LENGTH_SCALE",
    "TIME_SCALE",
    "TERRAIN_MODES",
    "PATH_SUBSTEPS",
    "LCVXResult",
    "LCVXProblem",
    "EnergyOptimalResult",
    "convex_terrain_lines",
    "solve_reference",
    "energy_optimal",
    "ap07_case",
]

#: Length unit of the scaled problem [m].
LENGTH_SCALE = 1000.0
#: Time unit of the scaled problem [s].
TIME_SCALE = 10.0
_VEL = LENGTH_SCALE / TIME_SCALE
_ACC = LENGTH_SCALE / TIME_SCALE**2

#: Terrain variants of :class:`LCVXProblem`.
TERRAIN_MODES = ("none", "convex", "exact")

_Z_FLOOR = math.log(1e-6)  # ln(m/m_ref) bound standing in for "no bound"
_LATERAL_FREE = 1.0e5  # [m] lateral bound of the top terrain piece (never active)
#: Points per interval at which :attr:`LCVXResult.min_path_clearance_m` checks the path.
PATH_SUBSTEPS = 8


# ------------------------------------------------------------------ helpers
def _finite(name: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {value!r} is not numeric; give {'a number' if not shape else f'{shape[0]} numbers'}") from None
    if shape is not None and arr.shape != shape:
        raise ConfigError(f"{name} = {value!r} has shape {arr.shape}; give exactly {shape[0]} numbers")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} = {value!r} contains NaN or inf; give finite numbers")
    return arr


def _positive(name: str, value: Any) -> float:
    x = float(_finite(name, value))
    if x <= 0:
        raise ConfigError(f"{name} = {value!r} must be > 0; give a positive value")
    return x


def _check_solver(solver: str) -> str:
    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise ConfigError(
            f"solver = {solver!r} is not an installed cvxpy solver; choose one of {sorted(cp.installed_solvers())}"
        )
    return solver.upper()


def _default_solver_options(solver: str) -> dict:
    if solver == "SCS":  # first-order: needs tight tolerances to agree with interior-point solvers
        return dict(eps_abs=1e-9, eps_rel=1e-9, max_iters=200000)
    if solver == "CLARABEL":
        return dict(tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9)
    return {}


def convex_terrain_lines(terrain: Terrain) -> list[tuple[float, float]]:
    """Lines ``(s_j, b_j)`` of the conservative convex terrain bound ``z >= max_j (s_j q + b_j)``.

    ``q = ||(x, y)||_inf``. The bound is the smallest convex piecewise-linear
    function through the landing site (0, 0) lying on or above every step
    corner (w_j, h_j): walking from the origin, each line runs to the
    remaining corner of steepest slope, and lines that would make the slope
    decrease are dropped (the previous line already covers the corners
    beyond). Every slope is positive, so the bound is nondecreasing in q and
    lies above the height h_j of every step for q >= w_j: the region is
    conservative. Lines pass through the origin or below it, so the target is
    feasible.
    """
    pts = [(0.0, 0.0)] + list(zip(terrain.widths, terrain.heights))
    lines: list[tuple[float, float]] = []
    i = 0
    while i < len(pts) - 1:
        q0, h0 = pts[i]
        slopes = [(h - h0) / (q - q0) for q, h in pts[i + 1 :]]
        s = max(slopes)
        j = i + 1 + max(k for k, sl in enumerate(slopes) if sl == s)  # farthest corner of that slope
        if not lines or s > lines[-1][0]:
            lines.append((s, h0 - s * q0))
        i = j
    return lines


def _control_points(r, v, half_dt):
    """Quadratic Bezier control points ``(P0, P1, P2)`` of the position over every interval.

    With ``u`` held and constant gravity, ``r(t_k + s dt) = r_k + s dt v_k + s^2 dt^2/2 (u_k + g)``,
    ``s in [0, 1]``, is the Bezier curve ``(1-s)^2 P0 + 2 s (1-s) P1 + s^2 P2`` with ``P0 = r_k``,
    ``P1 = r_k + v_k dt/2`` (the derivative at s = 0 is ``2 (P1 - P0) = dt v_k``) and
    ``P2 = r_{k+1}`` (the zero-order-hold update): the arc lies in the convex hull of the three.
    ``r`` (N + 1, 3), ``v`` (N + 1, 3): cvxpy expressions or arrays in consistent units.
    """
    return r[:-1], r[:-1] + half_dt * v[:-1], r[1:]


# ------------------------------------------------------------------ results
@dataclass
class LCVXResult:
    """Outcome of one lossless-convexification solve (all arrays in SI units).

    Arrays are ``None`` when ``status != "optimal"``.
    """

    status: str
    """``"optimal"``, ``"infeasible"`` or ``"solver_error"``."""
    reason: str = ""
    """Readable explanation when not optimal (and notes when optimal)."""
    fuel_used_kg: float = math.nan
    tf_s: float = math.nan
    max_thrust_n: float = math.nan
    """max_k sigma_k m_k: the largest thrust magnitude (at an interval start)."""
    lossless_gap: float = math.nan
    """max over burning intervals of sigma - ||u|| [m/s^2] (0 when the relaxation is lossless)."""
    iterations: int = 0
    """Number of convex solves in the re-linearisation loop."""
    fuel_change_kg: float = math.nan
    """|fuel change| at the last re-linearisation (converged when < fuel_tol)."""
    converged: bool = False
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
    """max over nodes of the CVODES re-integration error: max(|dr| [m], |dv| [m/s], |dm| [kg])."""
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
    solver_status: str = ""
    terrain_mode: str = "none"
    switch_nodes: tuple[int, ...] | None = None
    """Exact terrain: node (first interval) at which the path enters each lower piece (start piece at 0)."""
    fuel_history: list = field(default_factory=list)
    solve_time_s: float = math.nan
    tf_search: dict | None = None
    """Free final time: tf_min_s, bracket and the evaluated (t_f, fuel) pairs."""

    @property
    def ok(self) -> bool:
        return self.status == "optimal"

    def to_dict(self, arrays: bool = False) -> dict:
        """JSON-able summary (``arrays=True`` adds the trajectories as lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            val = getattr(self, f.name)
            if isinstance(val, np.ndarray):
                if arrays:
                    out[f.name] = val.tolist()
                continue
            if val is None and f.name in ("t", "r", "v", "m", "thrust", "sigma"):
                continue
            out[f.name] = _jsonable(val)
        return out


def _jsonable(val):
    if isinstance(val, dict):
        return {str(k): _jsonable(v) for k, v in val.items()}
    if isinstance(val, (list, tuple)):
        return [_jsonable(v) for v in val]
    if isinstance(val, (np.floating, float)):
        x = float(val)
        return x if math.isfinite(x) else None
    if isinstance(val, np.integer):
        return int(val)
    if isinstance(val, np.ndarray):
        return val.tolist()
    return val


# ------------------------------------------------------------------ problem
class LCVXProblem:
    """Fuel-optimal powered descent by lossless convexification (AP07 Problem 4), compiled once.

    Parameters
    ----------
    vehicle, planet : Vehicle, Planet
        Isp, T_max, m0 and the optional dry mass; gravity g and g_e.
    n_nodes : int
        Number of intervals N (N + 1 nodes).
    rho1, rho2 : float
        Thrust bounds [N] (AP07 (5)); ``rho2`` defaults to ``vehicle.t_max``.
    glide_slope_deg : float, optional
        Glide-slope angle gamma from the horizontal (AP07 (9)):
        ``tan(gamma) ||(x, y)|| <= z`` at every node.
    min_altitude : float, optional
        Altitude floor ``z >= min_altitude`` at every node (<= 0, the target's altitude).
    terrain_mode : {"none", "convex", "exact"}
        Terrain variant (module docstring).
    terrain : Terrain, optional
        The stepped terrain (default: the paper's) for ``"convex"``/``"exact"``.
    alpha : float, optional
        Mass-flow coefficient [s/m] (AP07 (2)); default ``1 / (Isp g_e)``. AP07's
        canted engines use ``1 / (Isp g_e cos 27 deg)``.
    solver : str
        cvxpy solver name (default CLARABEL).
    solver_options : dict, optional
        Options passed to the solver (defaults: tight tolerances).
    fuel_tol : float
        Re-linearisation stops when the fuel changes by less than this [kg].
    max_iterations : int
        Cap on the re-linearisation solves.

    Examples
    --------
    >>> from mss_casadi.config import Vehicle, Planet
    >>> prob = LCVXProblem(Vehicle(), Planet(), n_nodes=50)
    >>> res = prob.solve((1051.86, 562.15, 2459.07), (-165.0, -26.91, 9.45), 1905.0, 100.0)
    >>> res.status
    'optimal'
    """

    def __init__(
        self,
        vehicle: Vehicle | None = None,
        planet: Planet | None = None,
        *,
        n_nodes: int = 100,
        rho1: float = 0.0,
        rho2: float | None = None,
        glide_slope_deg: float | None = None,
        min_altitude: float | None = None,
        terrain_mode: str = "none",
        terrain: Terrain | None = None,
        alpha: float | None = None,
        solver: str = "CLARABEL",
        solver_options: dict | None = None,
        fuel_tol: float = 1e-3,
        max_iterations: int = 40,
    ) -> None:
        self.vehicle = vehicle if vehicle is not None else Vehicle()
        self.planet = planet if planet is not None else Planet()
        if not isinstance(self.vehicle, Vehicle) or not isinstance(self.planet, Planet):
            raise ConfigError("vehicle and planet must be mss_casadi.config.Vehicle and Planet instances")
        if isinstance(n_nodes, bool) or not isinstance(n_nodes, (int, np.integer)) or n_nodes < 2:
            raise ConfigError(f"n_nodes = {n_nodes!r} must be an integer >= 2; e.g. 100")
        self.n = int(n_nodes)
        self.rho2 = self.vehicle.t_max if rho2 is None else _positive("rho2", rho2)
        self.rho1 = float(_finite("rho1", rho1))
        if self.rho1 < 0:
            raise ConfigError(f"rho1 = {rho1!r} must be >= 0 [N]; give 0 for an engine that can shut down")
        if self.rho1 > self.rho2:
            raise ConfigError(f"rho1 = {self.rho1} N exceeds rho2 = {self.rho2} N; need 0 <= rho1 <= rho2")
        self.alpha = 1.0 / (self.vehicle.isp * self.planet.g_e) if alpha is None else _positive("alpha", alpha)
        self.glide_slope_deg = None
        if glide_slope_deg is not None:
            gs = float(_finite("glide_slope_deg", glide_slope_deg))
            if not 0.0 <= gs < 90.0:
                raise ConfigError(f"glide_slope_deg = {gs} must be in [0, 90) degrees from the horizontal; e.g. 4")
            self.glide_slope_deg = gs
        self.min_altitude = None
        if min_altitude is not None:
            ma = float(_finite("min_altitude", min_altitude))
            if ma > 0:
                raise ConfigError(
                    f"min_altitude = {ma} m must be <= 0 (the landing target is at altitude 0); "
                    f"use terrain_mode or glide_slope_deg to keep the path high"
                )
            self.min_altitude = ma
        if terrain_mode not in TERRAIN_MODES:
            raise ConfigError(f"terrain_mode = {terrain_mode!r} is unknown; choose one of {list(TERRAIN_MODES)}")
        self.terrain_mode = terrain_mode
        if terrain is not None and not isinstance(terrain, Terrain):
            raise ConfigError(f"terrain = {terrain!r} must be a mss_casadi.config.Terrain")
        self.terrain = terrain if terrain is not None else (Terrain() if terrain_mode != "none" else None)
        self.solver = _check_solver(solver)
        self.solver_options = _default_solver_options(self.solver) | dict(solver_options or {})
        self.fuel_tol = _positive("fuel_tol", fuel_tol)
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) or max_iterations < 1:
            raise ConfigError(f"max_iterations = {max_iterations!r} must be a positive integer")
        self.max_iterations = max_iterations
        self.m_ref = self.vehicle.m0
        self._build()
        self._integrators: dict[int, ca.Function] = {}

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

        G = np.tile(np.array(self.planet.gravity) / _ACC, (n, 1))
        acc = u + G
        cons = [
            r[0] == self.p_r0,
            v[0] == self.p_v0,
            q[0] == self.p_q0,
            r[n] == 0,
            v[n] == 0,
            # exact zero-order hold of u, sigma (AP07 (34))
            r[1:] == r[:-1] + self.p_dt * v[:-1] + self.p_h2 * acc,
            v[1:] == v[:-1] + self.p_dt * acc,
            q[1:] == q[:-1] - self.p_adt * s,
            cp.norm(u, 2, axis=1) <= s,  # AP07 (35)
            s <= self.p_c2 - cp.multiply(self.p_mu2, q[:-1]),  # tangent upper bound, AP07 (37)
            q >= self.p_qlo,  # AP07 (38)
            q <= self.p_qhi,
        ]
        if self.rho1 > 0:
            # mu1 (1 - dq + dq^2/2) <= sigma with dq = q - q0, expanded: a1 - b1 q + c1 q^2 (AP07 (36))
            self.p_a1 = cp.Parameter(n, name="a1")
            self.p_b1 = cp.Parameter(n, name="b1")
            self.p_c1 = cp.Parameter(n, nonneg=True, name="c1")
            cons.append(self.p_a1 - cp.multiply(self.p_b1, q[1:]) + cp.multiply(self.p_c1, cp.square(q[1:])) <= s)
        else:
            cons.append(s >= 0)
        if self.vehicle.dry_mass is not None:
            cons.append(q[n] >= math.log(self.vehicle.dry_mass / self.m_ref))
        if self.glide_slope_deg is not None:
            cons.append(math.tan(math.radians(self.glide_slope_deg)) * cp.norm(r[:, :2], 2, axis=1) <= r[:, 2])
        if self.min_altitude is not None:
            cons.append(r[:, 2] >= self.min_altitude / LENGTH_SCALE)
        if self.terrain_mode == "convex":
            self.terrain_lines = convex_terrain_lines(self.terrain)
            for sl, b in self.terrain_lines:
                bs = b / LENGTH_SCALE
                for col in (0, 1):
                    cons += [sl * r[:, col] + bs <= r[:, 2], -sl * r[:, col] + bs <= r[:, 2]]
        elif self.terrain_mode == "exact":
            # each interval's Bezier control points in that interval's piece (module docstring)
            self.p_wlat = cp.Parameter(n, nonneg=True, name="lateral_bound")
            self.p_floor = cp.Parameter(n, name="floor")
            self.p_hdt = cp.Parameter(nonneg=True, name="half_dt")
            for pt in _control_points(r, v, self.p_hdt):
                cons += [cp.abs(pt[:, 0]) <= self.p_wlat, cp.abs(pt[:, 1]) <= self.p_wlat, pt[:, 2] >= self.p_floor]
        self.problem = cp.Problem(cp.Maximize(q[n]), cons)

    # ------------------------------------------------------------ internals
    def _pieces(self) -> list[tuple[float, float]]:
        """Exact-terrain pieces, top first: (lateral bound [m], floor [m])."""
        h = self.terrain.heights
        w = self.terrain.widths
        nstep = self.terrain.n
        pieces = [(_LATERAL_FREE, h[-1])]
        for j in range(nstep - 1, -1, -1):
            pieces.append((w[j], h[j - 1] if j > 0 else 0.0))
        return pieces

    def _interval_inside(self, r, v, tf, *, floors: bool = True, tol: float = 1e-3) -> np.ndarray:
        """(N, pieces) bool: the three control points of interval k lie in piece i (``r`` [m], ``v`` [m/s]).

        ``floors=False`` checks the lateral bounds only; ``tol`` [m] absorbs the solver's tolerance.
        """
        pts = np.stack(_control_points(np.asarray(r), np.asarray(v), 0.5 * tf / self.n))  # (3, N, 3)
        qn = np.max(np.abs(pts[..., :2]), axis=(0, 2))
        zmin = np.min(pts[..., 2], axis=0)
        return np.array([(qn <= lat + tol) & ((zmin >= flo - tol) | (not floors)) for lat, flo in self._pieces()]).T

    def interval_switches(self, r, v, tf, *, tol: float = 1e-3) -> tuple[int, ...] | None:
        """Entry intervals of a descending piece assignment holding every interval's control points, or None.

        ``r`` (N + 1, 3) [m], ``v`` (N + 1, 3) [m/s] on this problem's grid of final time ``tf`` [s]
        (e.g. a terrain-free result). Not None means the trajectory is feasible for
        ``terrain_mode="exact"``: its whole path (not only its nodes) clears the terrain. Greedy: each
        interval goes to the highest piece at or below the previous interval's piece that holds it,
        which leaves the most pieces open for the following intervals.
        """
        inside = self._interval_inside(r, v, tf, tol=tol)
        start = self._start_piece(np.asarray(r)[0])
        if start is None:
            return None
        piece = np.empty(self.n, dtype=int)
        lo = start
        for k in range(self.n):
            ok = np.nonzero(inside[k, lo:])[0]
            if ok.size == 0:
                return None
            lo = piece[k] = lo + ok[0]
        npieces = len(self._pieces())
        return tuple(int(np.searchsorted(piece, p)) for p in range(start + 1, npieces))

    def _set_pieces(self, switch: tuple[int, ...], start_piece: int) -> None:
        pieces = self._pieces()
        lat = np.empty(self.n)
        flo = np.empty(self.n)
        bounds = [0] + list(switch) + [self.n]
        # intervals bounds[i]..bounds[i+1]-1 are in piece start_piece + i; the switch node bounds[i]
        # ends an interval of the piece above and starts one of its own, so it lies in both
        for i in range(len(bounds) - 1):
            lat[bounds[i] : bounds[i + 1]], flo[bounds[i] : bounds[i + 1]] = pieces[start_piece + i]
        self.p_wlat.value = lat / LENGTH_SCALE
        self.p_floor.value = flo / LENGTH_SCALE

    def _mass_profiles(self, m0: float, tf: float):
        t = np.linspace(0.0, tf, self.n + 1)
        m_maxburn = m0 - self.alpha * self.rho2 * t
        q_lo = np.where(m_maxburn > 0, np.log(np.maximum(m_maxburn, 1e-300) / self.m_ref), _Z_FLOOR)
        q_lo = np.maximum(q_lo, _Z_FLOOR)
        q_hi = np.log((m0 - self.alpha * self.rho1 * t) / self.m_ref) if self.rho1 > 0 else np.full(self.n + 1, math.log(m0 / self.m_ref))
        return t, q_lo, q_hi

    def _set_expansion(self, q0: np.ndarray) -> None:
        """Expansion point q0 (N + 1,) of the thrust bounds (AP07 (36)-(37))."""
        emz = np.exp(-(q0 + math.log(self.m_ref)))
        qu = q0[:-1]
        mu2 = self.rho2 * emz[:-1] / _ACC
        self.p_mu2.value = mu2
        self.p_c2.value = mu2 * (1.0 + qu)
        if self.rho1 > 0:
            ql = q0[1:]
            mu1 = self.rho1 * emz[1:] / _ACC
            self.p_a1.value = mu1 * (1.0 + ql + 0.5 * ql**2)
            self.p_b1.value = mu1 * (1.0 + ql)
            self.p_c1.value = 0.5 * mu1

    def _set_state(self, r0, v0, m0, tf) -> tuple[np.ndarray, np.ndarray]:
        dt = tf / self.n / TIME_SCALE
        self.p_r0.value = np.asarray(r0) / LENGTH_SCALE
        self.p_v0.value = np.asarray(v0) / _VEL
        self.p_q0.value = math.log(m0 / self.m_ref)
        self.p_dt.value = dt
        self.p_h2.value = 0.5 * dt * dt
        self.p_adt.value = self.alpha * _ACC * TIME_SCALE * dt
        if self.terrain_mode == "exact":
            self.p_hdt.value = 0.5 * dt
        t, q_lo, q_hi = self._mass_profiles(m0, tf)
        self.p_qlo.value = q_lo
        self.p_qhi.value = q_hi
        return q_lo, q_hi

    def _solve_once(self) -> str:
        """One convex solve; returns the cvxpy status (or "solver_error: ...")."""
        try:
            with warnings.catch_warnings():  # "optimal_inaccurate" is reported in the result instead
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=self.solver, warm_start=True, **self.solver_options)
        except cp.error.SolverError as exc:
            return f"solver_error: {exc}"
        return self.problem.status

    def _fuel(self, m0: float) -> float:
        return m0 - self.m_ref * math.exp(float(self.q.value[-1]))

    def _relinearise(self, m0: float, q_guesses: list[np.ndarray], t0: float) -> tuple[LCVXResult | None, str, list]:
        """Re-linearisation loop from the first feasible guess; returns (partial result, status, history)."""
        status = "infeasible"
        for guess in q_guesses:
            self._set_expansion(guess)
            status = self._solve_once()
            if status in ("optimal", "optimal_inaccurate"):
                break
        if status not in ("optimal", "optimal_inaccurate"):
            return None, status, []
        history = [self._fuel(m0)]
        change = math.inf
        best = self._snapshot()
        while len(history) < self.max_iterations and change >= self.fuel_tol:
            self._set_expansion(best["q"])
            st = self._solve_once()
            if st not in ("optimal", "optimal_inaccurate"):
                break  # keep the last good iterate (it is feasible for the exact bounds' inner approximation)
            history.append(self._fuel(m0))
            change = abs(history[-1] - history[-2])
            best = self._snapshot()
            status = st
        return best, status, history

    def _snapshot(self) -> dict:
        return dict(r=self.r.value.copy(), v=self.v.value.copy(), q=self.q.value.copy(),
                    u=self.u.value.copy(), s=self.s.value.copy())

    # --------------------------------------------------------------- checks
    def _check_inputs(self, r0, v0, m0, tf):
        r0 = _finite("r0", r0, (3,))
        v0 = _finite("v0", v0, (3,))
        m0 = self.vehicle.m0 if m0 is None else _positive("m0", m0)
        if self.vehicle.dry_mass is not None and m0 <= self.vehicle.dry_mass:
            raise ConfigError(f"m0 = {m0} kg must exceed the dry mass {self.vehicle.dry_mass} kg")
        tf = None if tf is None else _positive("tf", tf)
        return r0, v0, m0, tf

    def _precheck(self, r0, m0, tf) -> str:
        """Readable reason when the problem is infeasible on its face (empty if not)."""
        if self.glide_slope_deg is not None:
            horiz = math.hypot(r0[0], r0[1])
            if r0[2] < math.tan(math.radians(self.glide_slope_deg)) * horiz - 1e-9:
                elev = math.degrees(math.atan2(r0[2], horiz))
                return (f"the initial position is below the {self.glide_slope_deg} deg glide slope "
                        f"(its elevation seen from the target is {elev:.3g} deg)")
        if self.min_altitude is not None and r0[2] < self.min_altitude:
            return f"the initial altitude {r0[2]} m is below min_altitude = {self.min_altitude} m"
        if self.terrain_mode != "none" and self._start_piece(r0) is None:
            return f"the initial position {tuple(r0)} is inside the terrain"
        if self.terrain_mode == "convex":
            qn = max(abs(r0[0]), abs(r0[1]))
            f = max(sl * qn + b for sl, b in self.terrain_lines)
            if r0[2] < f:
                return (f"the initial position is below the conservative convex terrain bound "
                        f"(z = {r0[2]:.1f} m < {f:.1f} m); use terrain_mode='exact'")
        if self.rho2 / m0 <= self.planet.g and tf is not None:
            pass  # a weak engine may still be feasible with a downward start; the solver decides
        return ""

    def _start_piece(self, r0) -> int | None:
        qn = max(abs(r0[0]), abs(r0[1]))
        for i, (lat, flo) in enumerate(self._pieces()):
            if qn <= lat and r0[2] >= flo:
                return i
        return None

    def _infeasible_reason(self, r0, m0, tf) -> str:
        a_max = self.rho2 / m0
        text = (f"the convex problem is infeasible at t_f = {tf:g} s: no trajectory meets the thrust bounds "
                f"[{self.rho1:g}, {self.rho2:g}] N")
        if a_max <= self.planet.g:
            text += f"; the engine cannot hover (rho2/m0 = {a_max:.3g} m/s^2 <= g = {self.planet.g} m/s^2)"
        else:
            text += "; t_f may be shorter than the minimum feasible final time (see min_feasible_tf / solve_free_tf)"
        if self.rho1 > 0:
            text += " or too long for the minimum thrust and the fuel"
        return text

    def _verify(self, snap: dict, m0: float, tf: float) -> dict:
        """Re-integrate with CVODES on eq. (dynamics); lossless gap; thrust-bound violation."""
        n = self.n
        dt = tf / n
        r = snap["r"] * LENGTH_SCALE
        v = snap["v"] * _VEL
        m = self.m_ref * np.exp(snap["q"])
        u = snap["u"] * _ACC
        sig = snap["s"] * _ACC
        F = self._get_integrator()
        x0 = np.concatenate([r[0], v[0], [m0]])
        pars = np.vstack([u.T, np.full((1, n), dt)])
        xs = np.asarray(F(x0, pars)).T  # (n, 7): nodes 1..n
        dr = np.max(np.abs(xs[:, 0:3] - r[1:]))
        dv = np.max(np.abs(xs[:, 3:6] - v[1:]))
        dm = np.max(np.abs(xs[:, 6] - m[1:]))
        unorm = np.linalg.norm(u, axis=1)
        burning = sig > 1e-6 * self.rho2 / m0
        gap = float(np.max(sig[burning] - unorm[burning])) if np.any(burning) else 0.0
        t_start = sig * m[:-1]
        t_end = sig * m[1:]
        viol = max(0.0, float(np.max(t_start - self.rho2)), float(np.max(self.rho1 - t_end)) if self.rho1 > 0 else 0.0)
        clearance = path_clearance = math.nan
        if self.terrain is not None and self.terrain_mode != "none":
            from .barriers import terrain_height

            qn = np.max(np.abs(r[:, :2]), axis=1)
            clearance = float(np.min(r[:, 2] - terrain_height(qn, self.terrain)))
            k = PATH_SUBSTEPS
            sub = np.asarray(self._get_integrator(k)(x0, np.repeat(pars, k, axis=1) / [[1], [1], [1], [k]])).T
            qs = np.max(np.abs(sub[:, :2]), axis=1)
            path_clearance = min(clearance, float(np.min(sub[:, 2] - terrain_height(qs, self.terrain))))
        return dict(
            t=np.linspace(0.0, tf, n + 1), r=r, v=v, m=m, thrust=u * m[:-1, None], sigma=sig,
            residuals=dict(position_m=float(dr), velocity_mps=float(dv), mass_kg=float(dm)),
            dynamics_residual=float(max(dr, dv, dm)), lossless_gap=max(gap, 0.0),
            thrust_bound_violation=viol, max_thrust_n=float(np.max(t_start)),
            min_terrain_clearance_m=clearance, min_path_clearance_m=path_clearance,
        )

    def _get_integrator(self, substeps: int = 1) -> ca.Function:
        """CVODES over N intervals of ``substeps`` steps each, state [r, v, m], parameters [u (held T/m), dt]
        per step: thrust = u m."""
        if substeps not in self._integrators:
            x = ca.MX.sym("x", 7)
            p = ca.MX.sym("p", 4)
            u, dt = p[0:3], p[3]
            g = ca.DM(self.planet.gravity)
            isp_eff = 1.0 / (self.alpha * self.planet.g_e)  # alpha = 1 / (Isp_eff g_e)
            rdot, vdot, mdot = point_mass_rhs(x[0:3], x[3:6], x[6], u * x[6], g, isp_eff, self.planet.g_e)
            dae = {"x": x, "p": p, "ode": dt * ca.vertcat(rdot, vdot, mdot)}  # normalised time on [0, 1]
            step = ca.integrator("lcvx_step", "cvodes", dae, 0.0, 1.0,
                                 {"abstol": 1e-10, "reltol": 1e-12, "max_num_steps": 100000})
            xf = step(x0=x, p=p)["xf"]
            one = ca.Function("one", [x, p], [xf])
            self._integrators[substeps] = one.mapaccum("lcvx_traj", self.n * substeps)
        return self._integrators[substeps]

    # ----------------------------------------------------------------- solve
    def solve(self, r0, v0, m0=None, tf=None, *, verify: bool = True, q_guess: np.ndarray | None = None,
              switch_nodes: tuple[int, ...] | None = None, search_switches: bool = True) -> LCVXResult:
        """Fuel-optimal trajectory for a fixed final time ``tf`` [s].

        Parameters
        ----------
        r0, v0 : array_like (3,)
            Initial position [m] and velocity [m/s] (landing site at the origin, z up).
        m0 : float, optional
            Initial mass [kg] (default ``vehicle.m0``).
        tf : float
            Final time [s].
        verify : bool
            Re-integrate with CVODES and compute the diagnostics (default True).
        q_guess : ndarray (N + 1,), optional
            ln(m / m0_vehicle) profile to expand about first (warm start).
        switch_nodes : tuple of int, optional
            Exact terrain: initial entry nodes of the lower pieces.
        search_switches : bool
            Exact terrain: coordinate search over the entry nodes (default True).

        Returns
        -------
        LCVXResult
            ``status == "infeasible"`` (with ``reason``) rather than an exception
            when no trajectory exists.
        """
        if tf is None:
            raise ConfigError("tf is required for solve(); use solve_free_tf() for a free final time")
        r0, v0, m0, tf = self._check_inputs(r0, v0, m0, tf)
        t_start = time.perf_counter()
        why = self._precheck(r0, m0, tf)
        if why:
            return LCVXResult(status="infeasible", reason=why, tf_s=tf, solver=self.solver, terrain_mode=self.terrain_mode)
        q_lo, _ = self._set_state(r0, v0, m0, tf)
        # warm start (e.g. a neighbouring t_f of the golden-section search), then AP07's max-burn
        # profile; without a warm start the constant profile ln m0 is the fallback for long horizons
        if q_guess is not None:
            guesses = [_finite("q_guess", q_guess, (self.n + 1,)), q_lo]
        else:
            guesses = [q_lo, np.full(self.n + 1, math.log(m0 / self.m_ref))]
        if self.terrain_mode == "exact":
            snap, status, hist, switch = self._solve_exact(r0, v0, m0, tf, guesses, switch_nodes, search_switches)
        else:
            snap, status, hist = self._relinearise(m0, guesses, t_start)
            switch = None
        return self._finish(snap, status, hist, r0, m0, tf, verify, switch, t_start)

    def _finish(self, snap, status, hist, r0, m0, tf, verify, switch, t_start) -> LCVXResult:
        if snap is None:
            if status.startswith("solver_error"):
                return LCVXResult(status="solver_error", reason=status, tf_s=tf, solver=self.solver,
                                  solver_status=status, terrain_mode=self.terrain_mode,
                                  solve_time_s=time.perf_counter() - t_start)
            return LCVXResult(status="infeasible", reason=self._infeasible_reason(r0, m0, tf), tf_s=tf,
                              solver=self.solver, solver_status=status, terrain_mode=self.terrain_mode,
                              solve_time_s=time.perf_counter() - t_start)
        change = abs(hist[-1] - hist[-2]) if len(hist) > 1 else math.inf
        res = LCVXResult(
            status="optimal",
            fuel_used_kg=hist[-1],
            tf_s=tf,
            iterations=len(hist),
            fuel_change_kg=change,
            converged=change < self.fuel_tol,
            solver=self.solver,
            solver_status=status,
            terrain_mode=self.terrain_mode,
            switch_nodes=switch,
            fuel_history=list(hist),
        )
        if not res.converged:
            res.reason = f"re-linearisation stopped after {len(hist)} solves with a fuel change of {change:.3g} kg"
        if status == "optimal_inaccurate":
            res.reason = (res.reason + "; " if res.reason else "") + "solver reported optimal_inaccurate"
        if verify:
            for k, val in self._verify(snap, m0, tf).items():
                setattr(res, k, val)
        else:
            res.t = np.linspace(0.0, tf, self.n + 1)
            res.r = snap["r"] * LENGTH_SCALE
            res.v = snap["v"] * _VEL
            res.m = self.m_ref * np.exp(snap["q"])
            res.sigma = snap["s"] * _ACC
            res.thrust = snap["u"] * _ACC * res.m[:-1, None]
            res.max_thrust_n = float(np.max(res.sigma * res.m[:-1]))
        res.solve_time_s = time.perf_counter() - t_start
        return res

    # -------------------------------------------------------- exact terrain
    def _solve_exact(self, r0, v0, m0, tf, guesses, switch0, search):
        start = self._start_piece(r0)
        npieces = len(self._pieces())
        nfree = npieces - 1 - start  # entry nodes of the pieces below the start piece
        if nfree == 0:
            self._set_pieces((), start)
            snap, status, hist = self._relinearise(m0, guesses, 0.0)
            return snap, status, hist, ()
        cache: dict[tuple[int, ...], tuple] = {}

        def evaluate(sw, gs):
            if sw not in cache:
                self._set_pieces(sw, start)
                cache[sw] = self._relinearise(m0, gs, 0.0)
            return cache[sw]

        def fuel_of(entry):
            snap, _, hist = entry
            return hist[-1] if snap is not None else math.inf

        candidates = []
        if switch0 is not None and len(switch0) == nfree:
            candidates.append(tuple(int(k) for k in switch0))
        # assignments read off the conservative convex solution and a uniform split
        if switch0 is None:
            candidates += self._twin_assignments(r0, v0, m0, tf, start, nfree)
        candidates.append(tuple(int(round(self.n * (i + 1) / (nfree + 1))) for i in range(nfree)))
        candidates.append(tuple(range(1, nfree + 1)))  # leave the start piece at once
        best_sw, best = None, None
        for sw in candidates:
            sw = self._clip_switch(sw)
            entry = evaluate(sw, guesses)
            if entry[0] is not None and (best is None or fuel_of(entry) < fuel_of(best)):
                best_sw, best = sw, entry
                if not search:
                    break
        if best is None:
            return None, "infeasible", [], None
        if search:
            step = max(1, self.n // 16) if switch0 is None else max(1, self.n // 50)
            while step >= 1:
                improved = True
                while improved:
                    improved = False
                    for i in range(nfree):
                        for d in (-step, step):
                            sw = list(best_sw)
                            sw[i] += d
                            sw = tuple(sw)
                            if sw != self._clip_switch(sw) or sw in cache and cache[sw][0] is None:
                                continue
                            entry = evaluate(sw, [best[0]["q"]] + guesses)
                            if entry[0] is not None and fuel_of(entry) < fuel_of(best) - 1e-6:
                                best_sw, best, improved = sw, entry, True
                step //= 2
        self._set_pieces(best_sw, start)
        return best[0], best[1], best[2], best_sw

    def _clip_switch(self, sw):
        out, lo = [], 1
        for k in sw:
            k = min(max(int(k), lo), self.n)
            out.append(k)
            lo = k
        return tuple(out)

    def _twin_assignments(self, r0, v0, m0, tf, start, nfree):
        """Candidate entry nodes read off the convex-terrain and the terrain-free solutions.

        From the convex solution: the lowest piece holding each interval's control
        points. From the terrain-free solution: the piece matching the control
        points' lateral distance. Both made monotone (descending).
        """
        out = []
        for mode in ("convex", "none"):
            twin = _twin(self, mode)
            res = twin.solve(r0, v0, m0, tf, verify=False)
            if not res.ok:
                continue
            inside = self._interval_inside(res.r, res.v, tf, floors=mode != "none", tol=1e-6)
            lowest = np.array([max(np.nonzero(row)[0], default=start) for row in inside])
            lowest = np.maximum.accumulate(np.maximum(lowest, start))
            sw = []
            for p in range(start + 1, start + 1 + nfree):
                idx = np.nonzero(lowest >= p)[0]
                sw.append(int(idx[0]) if idx.size else self.n)
            out.append(tuple(sw))
        self._set_state(r0, v0, m0, tf)  # the twins share no parameters, but keep ours current
        return out

    # ------------------------------------------------------- free final time
    def is_feasible(self, r0, v0, m0, tf, *, max_burn_only: bool = False) -> bool:
        """Whether one convex solve (AP07's max-burn or the constant expansion) is feasible at ``tf``.

        Both expansions give inner approximations of the thrust bounds, so
        True means feasible. ``max_burn_only`` tries AP07's profile only (tight
        near the minimum final time, where the engine burns at full thrust).
        """
        r0, v0, m0, tf = self._check_inputs(r0, v0, m0, tf)
        if self._precheck(r0, m0, tf):
            return False
        q_lo, _ = self._set_state(r0, v0, m0, tf)
        if self.terrain_mode == "exact":
            snap, _, _, _ = self._solve_exact(r0, v0, m0, tf, [q_lo, np.full(self.n + 1, math.log(m0 / self.m_ref))],
                                              None, False)
            return snap is not None
        profiles = [q_lo] if max_burn_only else [q_lo, np.full(self.n + 1, math.log(m0 / self.m_ref))]
        for guess in profiles:
            self._set_expansion(guess)
            if self._solve_once() in ("optimal", "optimal_inaccurate"):
                return True
        return False

    def min_feasible_tf(self, r0, v0, m0=None, *, tol: float = 0.05, t_start: float = 10.0, t_cap: float = 2000.0):
        """Smallest feasible final time [s] by bisection on feasibility (``nan`` if none below ``t_cap``).

        An upward scan (x1.5 from ``t_start``) finds a feasible time, then bisection
        narrows [last infeasible, first feasible] to ``tol``. Feasibility is that
        of the convex inner approximation about AP07's max-burn mass profile
        (conservative, and tight at the minimum time, where the engine burns
        at full thrust).
        """
        r0, v0, m0, _ = self._check_inputs(r0, v0, m0, None)
        lo, hi = 0.0, _positive("t_start", t_start)
        while not self.is_feasible(r0, v0, m0, hi, max_burn_only=True):
            lo, hi = hi, hi * 1.5
            if hi > t_cap:
                return math.nan
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            if self.is_feasible(r0, v0, m0, mid, max_burn_only=True):
                hi = mid
            else:
                lo = mid
        return hi

    def solve_free_tf(self, r0, v0, m0=None, bracket: tuple[float, float] | None = None, tol: float = 0.1,
                      *, verify: bool = True) -> LCVXResult:
        """Fuel-optimal trajectory with the final time chosen by golden-section search.

        Parameters
        ----------
        bracket : (float, float), optional
            Search interval [s]; default ``[t_f,min, max(2 t_f,min, t_f,min + 30)]`` with
            t_f,min from :meth:`min_feasible_tf`, extended upwards while the
            minimum sits at its top end.
        tol : float
            Width of the final t_f interval [s].

        Notes
        -----
        Golden section assumes the fuel is unimodal in t_f on the bracket;
        infeasible times count as infinite fuel.
        """
        r0, v0, m0, _ = self._check_inputs(r0, v0, m0, None)
        tol = _positive("tol", tol)
        t0 = time.perf_counter()
        tf_min = math.nan
        if bracket is None:
            why = self._precheck(r0, m0, None)
            if why:
                return LCVXResult(status="infeasible", reason=why, solver=self.solver, terrain_mode=self.terrain_mode)
            tf_min = self.min_feasible_tf(r0, v0, m0, tol=min(tol, 0.05))
            if not math.isfinite(tf_min):
                return LCVXResult(status="infeasible", solver=self.solver, terrain_mode=self.terrain_mode,
                                  reason="no feasible final time up to 2000 s (thrust too weak or start state unreachable)")
            a, b = tf_min, max(2.0 * tf_min, tf_min + 30.0)
        else:
            a, b = sorted(float(x) for x in _finite("bracket", bracket, (2,)))
            if a <= 0:
                raise ConfigError(f"bracket = {bracket!r} must be two positive times [s]")
        evals: dict[float, LCVXResult] = {}

        def f(tf):
            if tf not in evals:
                near = min(evals.values(), key=lambda rr: abs(rr.tf_s - tf), default=None)
                qg = sw = None
                if near is not None and near.ok:
                    qg = np.log(near.m / self.m_ref)
                    sw = near.switch_nodes
                evals[tf] = self.solve(r0, v0, m0, tf, verify=False, q_guess=qg, switch_nodes=sw)
            rr = evals[tf]
            return rr.fuel_used_kg if rr.ok else math.inf

        invphi = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(6):  # bracket extensions
            lo, hi = a, b
            c, d = hi - invphi * (hi - lo), lo + invphi * (hi - lo)
            fc, fd = f(c), f(d)
            while hi - lo > tol:
                if fc <= fd:
                    hi, d, fd = d, c, fc
                    c = hi - invphi * (hi - lo)
                    fc = f(c)
                else:
                    lo, c, fc = c, d, fd
                    d = lo + invphi * (hi - lo)
                    fd = f(d)
            if bracket is not None or b - hi > tol or not math.isfinite(min(fc, fd)):
                break
            a, b = hi - tol, hi + (b - a)  # the minimum sat at the top end: slide the bracket up
        feasible = [rr for rr in evals.values() if rr.ok]
        if not feasible:
            return LCVXResult(status="infeasible", solver=self.solver, terrain_mode=self.terrain_mode,
                              reason=f"no feasible final time found in the bracket [{a:g}, {b:g}] s")
        best = min(feasible, key=lambda rr: rr.fuel_used_kg)
        res = self.solve(r0, v0, m0, best.tf_s, verify=verify, q_guess=np.log(best.m / self.m_ref),
                         switch_nodes=best.switch_nodes)
        res.tf_search = dict(tf_min_s=tf_min, bracket=[a, b],
                             evaluations=sorted((float(k), v.fuel_used_kg if v.ok else None) for k, v in evals.items()))
        res.solve_time_s = time.perf_counter() - t0
        return res


def _twin(prob: LCVXProblem, mode: str) -> LCVXProblem:
    """The same problem with another terrain variant (cached on ``prob``)."""
    twins = prob.__dict__.setdefault("_twins", {})
    twin = twins.get(mode)
    if twin is None:
        twin = LCVXProblem(prob.vehicle, prob.planet, n_nodes=prob.n, rho1=prob.rho1, rho2=prob.rho2,
                           glide_slope_deg=prob.glide_slope_deg, min_altitude=prob.min_altitude,
                           terrain_mode=mode, terrain=prob.terrain, alpha=prob.alpha, solver=prob.solver,
                           solver_options=prob.solver_options, fuel_tol=prob.fuel_tol,
                           max_iterations=prob.max_iterations)
        twins[mode] = twin
    return twin


# ------------------------------------------------------------------ one-shot
def solve_reference(r0, v0, m0=None, tf=None, *, vehicle: Vehicle | None = None, planet: Planet | None = None,
                    **options) -> LCVXResult:
    """One-shot fuel-optimal reference: fixed ``tf`` [s], or free final time when ``tf is None``.

    ``options`` are the keyword arguments of :class:`LCVXProblem` (``n_nodes``,
    ``rho1``, ``terrain_mode``, ...).
    """
    prob = LCVXProblem(vehicle, planet, **options)
    if tf is None:
        return prob.solve_free_tf(r0, v0, m0)
    return prob.solve(r0, v0, m0, tf)


def ap07_case() -> dict:
    """The classic test case of AP07 (README, section on the fuel-optimal reference), x downrange and z up.

    Returns a dict with ``vehicle`` (dry mass 1505 kg, T_max = 6 x 3100 cos 27 deg),
    ``planet``, ``r0``, ``v0``, ``m0`` and ``options`` (rho1 = 0.3 T_max,
    rho2 = 0.8 T_max, alpha = 1 / (Isp g_e cos 27 deg), 4 deg glide slope) to
    pass as ``LCVXProblem(vehicle, planet, **options)``.
    """
    cant = math.radians(27.0)
    t_max = 6 * 3100.0 * math.cos(cant)
    vehicle = Vehicle(isp=225.0, t_max=t_max, m0=1905.0, dry_mass=1505.0)
    planet = Planet(g=3.7114, g_e=9.807)
    options = dict(rho1=0.3 * t_max, rho2=0.8 * t_max, alpha=1.0 / (225.0 * 9.807 * math.cos(cant)),
                   glide_slope_deg=4.0)
    return dict(vehicle=vehicle, planet=planet, r0=(2000.0, 0.0, 1500.0), v0=(100.0, 0.0, -75.0), m0=1905.0,
                options=options)


# ------------------------------------------------------------ energy optimum
@dataclass
class EnergyOptimalResult:
    """Minimum-energy (integral of a^T a) double-integrator trajectory."""

    status: str
    reason: str = ""
    cost: float = math.nan
    """Integral of a^T a [m^2/s^3]."""
    tf_s: float = math.nan
    t: np.ndarray | None = None
    r: np.ndarray | None = None
    v: np.ndarray | None = None
    accel: np.ndarray | None = None
    """Thrust acceleration a (N, 3), held on each interval [m/s^2]."""
    solver: str = ""

    def to_dict(self) -> dict:
        return dict(status=self.status, reason=self.reason, cost=_jsonable(self.cost), tf_s=self.tf_s,
                    solver=self.solver)


def energy_optimal(r0, v0, tf, *, planet: Planet | None = None, n_nodes: int = 100, a_max: float | None = None,
                   solver: str = "CLARABEL") -> EnergyOptimalResult:
    """Energy-optimal landing on the double integrator r-dot = v, v-dot = a + g, same ZOH as :class:`LCVXProblem`.

    Minimises sum_k ||a_k||^2 dt (the exact integral for a held on each
    interval) with r(t_f) = v(t_f) = 0. Unconstrained (``a_max=None``) its
    solution tends, as O(dt^2), to the ZEM/ZEV (OGL) trajectory of
    eq. (classical_acc), the open-loop energy optimum.
    """
    planet = planet if planet is not None else Planet()
    r0 = _finite("r0", r0, (3,))
    v0 = _finite("v0", v0, (3,))
    tf = _positive("tf", tf)
    if isinstance(n_nodes, bool) or not isinstance(n_nodes, (int, np.integer)) or n_nodes < 2:
        raise ConfigError(f"n_nodes = {n_nodes!r} must be an integer >= 2; e.g. 100")
    solver = _check_solver(solver)
    n = int(n_nodes)
    dt = tf / n / TIME_SCALE
    r = cp.Variable((n + 1, 3))
    v = cp.Variable((n + 1, 3))
    a = cp.Variable((n, 3))
    acc = a + np.tile(np.array(planet.gravity) / _ACC, (n, 1))
    cons = [r[0] == r0 / LENGTH_SCALE, v[0] == v0 / _VEL, r[n] == 0, v[n] == 0,
            r[1:] == r[:-1] + dt * v[:-1] + 0.5 * dt * dt * acc, v[1:] == v[:-1] + dt * acc]
    if a_max is not None:
        cons.append(cp.norm(a, 2, axis=1) <= _positive("a_max", a_max) / _ACC)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(a) * dt), cons)
    try:
        prob.solve(solver=solver, **_default_solver_options(solver))
    except cp.error.SolverError as exc:
        return EnergyOptimalResult(status="solver_error", reason=str(exc), tf_s=tf, solver=solver)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return EnergyOptimalResult(status="infeasible", tf_s=tf, solver=solver,
                                   reason=f"the energy-optimal problem is {prob.status} at t_f = {tf:g} s")
    return EnergyOptimalResult(
        status="optimal", cost=float(prob.value) * _ACC**2 * TIME_SCALE, tf_s=tf,
        t=np.linspace(0.0, tf, n + 1), r=r.value * LENGTH_SCALE, v=v.value * _VEL, accel=a.value * _ACC,
        solver=solver,
    )
