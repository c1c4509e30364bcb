"""Terrain, barrier polynomials and the divert term, as CasADi expressions.

Paper equations implemented here (labels of ``mss-otalg.tex``):

* eq. (rho_ij): horizontal barrier polynomials rho_{i,j}(r_z), with the linear
  top barrier above h_n;
* eq. (rho_z) (unlabelled, Sec. 2.2): vertical barrier, by one of the named
  rules of :data:`~mss_casadi.model.config.VERTICAL_RULES` (docs/deviations.md, deviation 5);
* eq. (p_i): divert term p_i(d_i);
* eq. (d_crit): d*, the maximiser of |p_i|.

Each is written once, symbolically; numeric values come from evaluating the
CasADi functions of :class:`TerrainModel`.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Barrier, Config, Terrain

__all__ = [
    "divert_term",
    "critical_distance",
    "horizontal_barrier",
    "vertical_barrier",
    "terrain_height",
    "barrier_distances",
    "TerrainModel",
    "terrain_model",
    "critical_distances",
    "vertical_margin",
    "check_initial_state",
    "check_config",
    "check_thrust_floor",
]


def divert_term(d, l1, l2, l3):
    """Divert term p_i of eq. (p_i): l2 l3 d e^{-psi} / (d^2 + l1)^2, psi = l2 / (d^2 + l1).

    Works elementwise on CasADi or numpy arguments.

    Parameters
    ----------
    d : casadi.SX or numpy.ndarray or float
        Distance d_i to the barrier [m].
    l1, l2, l3 : casadi.DM or numpy.ndarray or float
        Divert constants l_1, l_2, l_3 (per axis, or scalars).

    Returns
    -------
    casadi.SX or casadi.DM
        p_i [m/s^2], the shape of ``d``.
    """
    den = d * d + l1
    psi = l2 / den
    return l2 * l3 * d * ca.exp(-psi) / (den * den)


def critical_distance(l1, l2):
    """d* of eq. (d_crit): the positive stationary point of p_i (``|p_i|`` is largest there).

    Parameters
    ----------
    l1, l2 : float or casadi.DM
        Divert constants l_1 and l_2 of one axis (or elementwise).

    Returns
    -------
    casadi.DM or casadi.SX
        d* [m].
    """
    return ca.sqrt(ca.sqrt(l2 * l2 - 2 * l1 * l2 + 4 * l1 * l1) + l2 - l1) / math.sqrt(3.0)


def critical_distances(barrier: Barrier) -> tuple[float, float, float]:
    """d* per axis, eq. (d_crit), from the barrier's l1 and l2.

    Parameters
    ----------
    barrier : Barrier
        Barrier section with the divert constants.

    Returns
    -------
    tuple of float
        d* on x, y, z [m].
    """
    return tuple(float(critical_distance(a, b)) for a, b in zip(barrier.l1, barrier.l2))  # type: ignore[return-value]


def vertical_margin(barrier: Barrier) -> float:
    """delta [m]: ``barrier.delta`` if given, else 1.2 d* (eq. d_crit, z-axis constants).

    Parameters
    ----------
    barrier : Barrier
        Barrier section.

    Returns
    -------
    float
        Vertical margin delta [m].
    """
    return barrier.delta if barrier.delta is not None else 1.2 * critical_distances(barrier)[2]


def _fractional_power(x, a):
    """max(x, 0)^a with derivative 0 for x <= 0 (the "double where" guard): ``fmax(x, 0) ** a`` has inf * 0 = NaN
    there, which breaks CVODES' Newton iteration at touchdown."""
    pos = x > 0
    return ca.if_else(pos, ca.if_else(pos, x, 1.0) ** a, 0.0)


def horizontal_barrier(r_z, terrain: Terrain, barrier: Barrier):
    """``|rho_{i,j}(r_z)|`` of eq. (rho_ij), the same on x and y.

    Piecewise in r_z: on [h_{j-1}, h_j] the polynomial
    beta_j (r_z - h_{j-1})^{1/lambda_j} + w_{j-1}, above h_n the linear barrier
    beta_{n+1} (r_z - h_n) + w_n with beta_{n+1} = tan(pi/2 - theta_{n+1}).
    The fractional power is taken of max(r_z - h_{j-1}, 0), so the barrier is
    0 below ground and finite (no NaN, in value or derivative) at every step
    height (docs/deviations.md, deviation 6).

    Parameters
    ----------
    r_z : casadi.SX or float
        Altitude r_z [m].
    terrain : Terrain
        Step heights and widths.
    barrier : Barrier
        Barrier exponents, top-barrier slope, divert constants and vertical margin.

    Returns
    -------
    casadi.SX or casadi.DM
        Horizontal offset of the barrier from the landing site's vertical axis [m], on x and y.
    """
    h = (0.0,) + terrain.heights
    w = (0.0,) + terrain.widths
    n = terrain.n
    beta_top = math.tan(math.pi / 2 - math.radians(barrier.theta_top_deg))
    expr = beta_top * (r_z - h[n]) + w[n]
    for j in range(n, 0, -1):
        lam = barrier.lambdas[j - 1]
        beta = (w[j] - w[j - 1]) / (h[j] - h[j - 1]) ** (1.0 / lam)
        seg = beta * _fractional_power(r_z - h[j - 1], 1.0 / lam) + w[j - 1]
        expr = ca.if_else(r_z <= h[j], seg, expr)
    return expr


def terrain_height(q, terrain: Terrain):
    """Height of the step under a point at infinity-norm horizontal distance q (h_0 = 0).

    Parameters
    ----------
    q : casadi.SX or float
        Infinity-norm horizontal distance from the landing site, ``max(|r_x|, |r_y|)`` [m].
    terrain : Terrain
        Step heights and widths.

    Returns
    -------
    casadi.SX or casadi.DM
        Terrain height [m].
    """
    h = (0.0,) + terrain.heights
    expr = 0.0
    for j in range(1, terrain.n + 1):
        expr = expr + (h[j] - h[j - 1]) * (q >= terrain.widths[j - 1])
    return expr


def vertical_barrier(r, terrain: Terrain, barrier: Barrier, rule: str | None = None):
    """Vertical barrier rho_z (Sec. 2.2, docs/deviations.md, deviation 5).

    ``"footprint"``: the height of the step under the lander plus delta.
    ``"gated"`` (the authors' rule): h_j + delta when the lander is inside the
    band h_j <= r_z <= h_{j+1} *and* w_j <= ||(r_x, r_y)||_inf <= w_{j+1}
    (h_{n+1} = w_{n+1} = infinity); delta otherwise.

    Parameters
    ----------
    r : casadi.SX
        Position (r_x, r_y, r_z) [m].
    terrain : Terrain
        Step heights and widths.
    barrier : Barrier
        Barrier exponents, top-barrier slope, divert constants and vertical margin.
    rule : str or None, optional
        ``"gated"`` or ``"footprint"``; None (default) takes ``barrier.vertical_rule``.

    Returns
    -------
    casadi.SX
        rho_z [m].

    Raises
    ------
    ConfigError
        If ``rule`` is not one of the named rules.
    """
    rule = rule or barrier.vertical_rule
    delta = vertical_margin(barrier)
    q = ca.fmax(ca.fabs(r[0]), ca.fabs(r[1]))
    if rule == "footprint":
        return terrain_height(q, terrain) + delta
    if rule == "gated":
        h = terrain.heights + (math.inf,)
        w = terrain.widths + (math.inf,)
        expr = delta
        for j in range(terrain.n):  # lower bands first, higher bands take precedence
            inside = ca.logic_and(
                ca.logic_and(r[2] >= h[j], r[2] <= h[j + 1]) if j + 1 < terrain.n else r[2] >= h[j],
                ca.logic_and(q >= w[j], q <= w[j + 1]) if j + 1 < terrain.n else q >= w[j],
            )
            expr = ca.if_else(inside, h[j] + delta, expr)
        return expr
    raise ConfigError(f"unknown vertical barrier rule {rule!r}; choose one of ['gated', 'footprint']")


def barrier_distances(r, terrain: Terrain, barrier: Barrier, rule: str | None = None):
    """d = r - rho (Sec. 2.2): the sign of rho_x, rho_y follows the sign of r_x, r_y (docs/deviations.md, deviation 6).

    Parameters
    ----------
    r : casadi.SX
        Position (r_x, r_y, r_z) [m].
    terrain : Terrain
        Step heights and widths.
    barrier : Barrier
        Barrier exponents, top-barrier slope, divert constants and vertical margin.
    rule : str or None, optional
        ``"gated"`` or ``"footprint"``; None (default) takes ``barrier.vertical_rule``.

    Returns
    -------
    casadi.SX
        The distances (d_x, d_y, d_z) [m], a 3-vector.
    """
    rho_h = horizontal_barrier(r[2], terrain, barrier)
    sx = ca.if_else(r[0] >= 0, 1.0, -1.0)
    sy = ca.if_else(r[1] >= 0, 1.0, -1.0)
    return ca.vertcat(r[0] - sx * rho_h, r[1] - sy * rho_h, r[2] - vertical_barrier(r, terrain, barrier, rule))


class TerrainModel:
    """Numeric CasADi functions of one terrain/barrier configuration.

    Attributes are :class:`casadi.Function` objects: ``rho_h(r_z)``,
    ``rho_z(r)``, ``distances(r)`` (d), ``divert(r)`` (p), ``height(q)``,
    ``clearance(r)`` (r_z minus the height of the step under the lander).

    Parameters
    ----------
    terrain : Terrain
        Step heights and widths.
    barrier : Barrier
        Barrier exponents, top-barrier slope, divert constants and vertical margin.
    """

    def __init__(self, terrain: Terrain, barrier: Barrier):
        self.terrain = terrain
        self.barrier = barrier
        r = ca.SX.sym("r", 3)
        z = ca.SX.sym("z")
        q = ca.SX.sym("q")
        d = barrier_distances(r, terrain, barrier)
        l1, l2, l3 = (ca.DM(barrier.l1), ca.DM(barrier.l2), ca.DM(barrier.l3))
        self.rho_h = ca.Function("rho_h", [z], [horizontal_barrier(z, terrain, barrier)], ["r_z"], ["rho"])
        self.rho_z = ca.Function("rho_z", [r], [vertical_barrier(r, terrain, barrier)], ["r"], ["rho_z"])
        self.distances = ca.Function("distances", [r], [d], ["r"], ["d"])
        self.divert = ca.Function("divert", [r], [divert_term(d, l1, l2, l3)], ["r"], ["p"])
        self.height = ca.Function("height", [q], [terrain_height(q, terrain)], ["q"], ["h"])
        qq = ca.fmax(ca.fabs(r[0]), ca.fabs(r[1]))
        self.clearance = ca.Function("clearance", [r], [r[2] - terrain_height(qq, terrain)], ["r"], ["clearance"])

    def clearance_np(self, r: np.ndarray) -> np.ndarray:
        """Clearance of each row of an (N, 3) array of positions.

        Parameters
        ----------
        r : numpy.ndarray
            Positions, shape (N, 3) or (3,) [m].

        Returns
        -------
        numpy.ndarray
            Clearance of each position [m], shape (N,).
        """
        r = np.atleast_2d(np.asarray(r, float))
        return np.asarray(self.clearance.map(r.shape[0])(r.T)).ravel()


@functools.lru_cache(maxsize=32)
def terrain_model(terrain: Terrain, barrier: Barrier) -> TerrainModel:
    """Cached :class:`TerrainModel` (configurations are frozen and hashable).

    Parameters
    ----------
    terrain : Terrain
        Step heights and widths.
    barrier : Barrier
        Barrier exponents, top-barrier slope, divert constants and vertical margin.

    Returns
    -------
    TerrainModel
        The model, shared between calls with equal arguments.
    """
    return TerrainModel(terrain, barrier)


def check_config(cfg: Config) -> Config:
    """The checks of a configuration that need its terrain model; returns ``cfg``.

    Called where a run starts (the simulators, the campaigns, the command line):
    ``barrier.delta`` must exceed d* (eq. d_crit, z-axis), and the initial
    position must lie above the touchdown altitude and outside the terrain.

    Parameters
    ----------
    cfg : Config
        Configuration to check.

    Returns
    -------
    Config
        ``cfg`` unchanged.

    Raises
    ------
    ConfigError
        If ``barrier.delta`` does not exceed d*, or the initial position fails :func:`check_initial_state`.
    """
    d = cfg.barrier.delta
    if d is not None:
        dstar = critical_distances(cfg.barrier)[2]
        if d <= dstar:
            raise ConfigError(
                f"barrier.delta = {d} m must exceed d* = {dstar:.4g} m (eq. d_crit, z-axis); "
                f"give a larger margin or omit it for 1.2 d*"
            )
    check_initial_state(cfg)
    return cfg


def check_thrust_floor(cfg: Config) -> Config:
    """Refuse a throttle floor at or above the lander's weight at ignition, m0 g; returns ``cfg``.

    The engine can then never thrust less than the lander weighs (its weight only falls as fuel burns), so the
    lander cannot hover and the laws, which slow it to rest over the pad, cannot land it: such a flight times out, or, without a pointing cone, keeps CVODES busy for minutes in
    one call (``--thrust-min 30999`` took over 10 minutes). Every command checks a user's configuration with it
    (:func:`mss_casadi.cli.common.config_from_args`, after :func:`check_config`). :func:`check_config`, the check
    of every run, does not: the realism study flies the issue's 0.3 T_max = 9,300 N floor on purpose, to show that
    every run times out (:mod:`mss_casadi.analyses.realism`).

    Parameters
    ----------
    cfg : Config
        Configuration whose ``vehicle.thrust_min_n``, ``vehicle.m0`` and ``planet.g`` are checked.

    Returns
    -------
    Config
        ``cfg`` unchanged.

    Raises
    ------
    ConfigError
        If ``vehicle.thrust_min_n`` >= ``vehicle.m0 * planet.g``, naming the floor, the weight and the fix.
    """
    v, g = cfg.vehicle, cfg.planet.g
    weight = v.m0 * g
    if v.thrust_min_n >= weight:
        raise ConfigError(
            f"vehicle.thrust_min_n = {v.thrust_min_n:g} N is not below the lander's weight, at most m0 g = "
            f"{v.m0:g} kg x {g:g} m/s^2 = {weight:.1f} N (at ignition; less as fuel burns): it cannot hover, "
            f"and the laws cannot settle it on the pad (such flights time out); give a floor in [0, {weight:.1f}) N (--thrust-min or [vehicle] thrust_min_n), e.g. 0"
        )
    return cfg


def check_initial_state(cfg: Config) -> None:
    """Reject an initial position below the ground or inside the terrain.

    Parameters
    ----------
    cfg : Config
        Configuration whose ``scenario.r0`` is checked.

    Raises
    ------
    ConfigError
        If ``scenario.r0`` starts at or below ``simulation.touchdown_altitude`` or inside the terrain.
    """
    r0 = cfg.scenario.r0
    if r0[2] <= cfg.simulation.touchdown_altitude:
        raise ConfigError(
            f"scenario.r0 = {list(r0)} starts at or below the touchdown altitude "
            f"{cfg.simulation.touchdown_altitude} m; give r0[2] above it"
        )
    clearance = float(terrain_model(cfg.terrain, cfg.barrier).clearance(ca.DM(r0)))
    if clearance <= 0:
        raise ConfigError(
            f"scenario.r0 = {list(r0)} lies inside the terrain ({-clearance:.1f} m below the step under it); "
            f"start above the terrain"
        )
