"""Closed-loop simulation with CVODES (through CasADi), touchdown detection and terminal summary.

Each thrust-error draw is held over ``scenario.thrust_error_interval`` seconds
(docs/deviations.md, deviation 7), so CVODES is restarted at each interval
boundary (:mod:`mss_casadi.integrate.cvodes`); continuous guidance integrates the whole
flight in one call, sampled guidance one call per guidance segment. The first
touchdown (r_z = ``simulation.touchdown_altitude``) and the terrain clearance
are found between the output samples, on a 5 ms event grid
(:mod:`mss_casadi.integrate.events`); the touchdown is located to 1e-9 s by
:func:`~mss_casadi.integrate.events.locate_touchdown`, each iterate an integrator call."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.integrate.closedloop import closed_loop_functions
from mss_casadi.laws.runparams import RuntimeModel
from mss_casadi.model.barriers import terrain_model
from mss_casadi.model.config import Config
from mss_casadi.model.mapsite import map_site
from mss_casadi.model.plant import STATE
from mss_casadi.status import FAILED, LANDED, classify_flight

__all__ = [
    "flight_time",
    "Summary",
    "Trajectory",
    "SimulationResult",
    "thrust_error_draws",
    "summarize",
    "interval_layout",
    "trajectory_from_states",
]


@dataclass(frozen=True)
class Summary:
    """Terminal summary of one run (docs/deviations.md, deviation 9).

    Attributes
    ----------
    law : str
        The law's name.
    fuel_used_kg : float
        Fuel used, m0 - m(t_end) [kg].
    final_position_m : tuple of float
        Position at the stop (the touchdown, t_f or the failure) [m].
    final_velocity_mps : tuple of float
        Velocity at the stop [m/s].
    horizontal_miss_m : float
        Horizontal distance of the final position from the landing site [m].
    terrain_violated : bool
        The smallest terrain clearance is below zero (a terrain contact).
    peak_thrust_n : float
        Largest applied thrust magnitude ||T|| [N] over the flight's samples.
    seed : int
        The run's thrust-error seed (``scenario.seed``).
    perturbation : bool
        a_p != 0 (``scenario.perturbation``).
    wall_time_s : float
        Wall time of the run [s] (NaN if not measured).
    t_f_s : float
        The final time flown [s] (the choice of :mod:`mss_casadi.lcvx.autotf` for ``t_f = "auto"``).
    controller_stats : dict or None
        A controller law's per-run record, its ``stats()`` (lcvx-mpc: re-plans, fallbacks, solve times); None for
        the others (:func:`mss_casadi.integrate.held.with_controller_stats`).
    """

    law: str
    status: str
    """The outcome, one of :data:`~mss_casadi.status.FLIGHT_OUTCOMES`: ``landed`` (safely, within the
    ``[touchdown]`` limits), ``terrain``, ``crashed``, ``missed``, ``timeout`` or ``failed``
    (:func:`~mss_casadi.status.classify_flight`)."""
    reason: str
    """What happened, in words ("" for a safe landing)."""
    fuel_used_kg: float
    touchdown_time_s: float
    """Time the touchdown altitude was reached (NaN for a timeout or a failure)."""
    final_position_m: tuple[float, float, float]
    final_velocity_mps: tuple[float, float, float]
    miss_distance_m: float
    """3-D distance of the final position from the landing site (includes the touchdown altitude)."""
    horizontal_miss_m: float
    min_terrain_clearance_m: float
    """Smallest height above the step under the lander over the flight (the touchdown itself included)."""
    min_step_clearance_m: float
    """Smallest clearance while over a step (||(x, y)||_inf >= w_1); inf if never over a step."""
    terrain_violated: bool
    peak_thrust_n: float
    min_thrust_n: float
    """Smallest applied thrust magnitude ||T|| [N] over the flight's samples, the touchdown included."""
    max_thrust_tilt_deg: float
    """Largest angle between the applied thrust and +z [deg] over the same samples (0 for a zero thrust)."""
    seed: int
    perturbation: bool
    wall_time_s: float = float("nan")
    t_f_s: float = float("nan")
    controller_stats: dict | None = None

    @property
    def dx_m(self) -> float:
        return self.final_position_m[0]

    @property
    def dy_m(self) -> float:
        return self.final_position_m[1]

    @property
    def dvz_mps(self) -> float:
        return self.final_velocity_mps[2]

    @property
    def touchdown_speed_mps(self) -> float:
        """abs(v) at the end of the flight [m/s] (the target velocity is 0; as :func:`mss_casadi.analyses.pareto.touchdown_speed`)."""
        return float(np.linalg.norm(np.asarray(self.final_velocity_mps, dtype=float)))

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["final_position_m"] = list(self.final_position_m)
        d["final_velocity_mps"] = list(self.final_velocity_mps)
        return d


@dataclass
class Trajectory:
    """Trajectory on a uniform output grid, with all guidance diagnostics (arrays of N rows).

    A diagnostic is also an attribute: ``traj.thrust`` is ``traj.diagnostics["thrust"]``.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s], shape (N,).
    r : numpy.ndarray
        Position [m], shape (N, 3).
    v : numpy.ndarray
        Velocity [m/s], shape (N, 3).
    m : numpy.ndarray
        Mass [kg], shape (N,).
    a_lag : numpy.ndarray
        The lagged thrust acceleration [m/s^2], shape (N, 3).
    diagnostics : dict of str to numpy.ndarray
        Every output of the law's diagnostics function (a_cmd, thrust, ...), N rows each.
    """

    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    m: np.ndarray
    a_lag: np.ndarray
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_states(cls, t: np.ndarray, X: np.ndarray, diagnostics: dict | None = None) -> Trajectory:
        """The trajectory of states ``X`` (one per row, laid out by :data:`~mss_casadi.model.plant.STATE`) at ``t``."""
        r, v, m, a_lag = STATE.split(X)
        return cls(t=t, r=r, v=v, m=m, a_lag=a_lag, diagnostics=diagnostics or {})

    def __getattr__(self, name):  # a_cmd, zem_zev, divert, sliding, s1, s2, Phi, p, d, thrust, a_p
        diag = self.__dict__.get("diagnostics", {})
        if name in diag:
            return diag[name]
        raise AttributeError(name)


@dataclass
class SimulationResult:
    """What :func:`simulate` (or :func:`~mss_casadi.integrate.fastsim.simulate_fast`) returns.

    Attributes
    ----------
    summary : Summary
        The terminal summary.
    trajectory : Trajectory
        The trajectory on the output grid, with its diagnostics.
    config : Config
        The configuration of the run.
    """

    summary: Summary
    trajectory: Trajectory
    config: Config


def flight_time(cfg: Config | RuntimeModel) -> float:
    """The flight's final time t_f [s]; the integrators take a number, never ``"auto"``.

    ``t_f = "auto"`` is a policy chosen per law and initial state above the integrators, in one place,
    :func:`mss_casadi.lcvx.autotf.resolve_tf` (which the commands and the campaign planner call).

    Parameters
    ----------
    cfg : Config or RuntimeModel
        The flight's configuration.

    Returns
    -------
    float
        ``scenario.t_f`` [s].

    Raises
    ------
    ConfigError
        If ``scenario.t_f`` is ``"auto"``.

    Examples
    --------
    >>> from mss_casadi import Config
    >>> flight_time(Config())
    100.0
    """
    t_f = cfg.scenario.t_f
    if isinstance(t_f, str):
        raise ConfigError(
            f'scenario.t_f = "{t_f}" reached an integrator; resolve it first with '
            f"mss_casadi.lcvx.resolve_tf(law, cfg), or give a number of seconds"
        )
    return float(t_f)


def interval_layout(cfg: Config | RuntimeModel) -> tuple[float, int, int]:
    """(interval length, number of intervals, outputs per interval) for one flight.

    Parameters
    ----------
    cfg : Config or RuntimeModel
        The flight's configuration (``scenario.thrust_error_interval``, ``scenario.t_f``, ``simulation.output_dt``).

    Returns
    -------
    tuple of (float, int, int)
        The thrust-error hold interval [s], the intervals up to t_f and the output samples per interval.

    Raises
    ------
    ConfigError
        ``simulation.output_dt`` does not divide the thrust-error interval into a whole number of steps, or
        ``scenario.t_f`` is still ``"auto"`` (a policy, resolved above the integrators).
    """
    sc, so = cfg.scenario, cfg.simulation
    dt_e = sc.thrust_error_interval
    n_int = math.ceil(flight_time(cfg) / dt_e - 1e-9)
    k = dt_e / so.output_dt
    if abs(k - round(k)) > 1e-9 or round(k) < 1:
        raise ConfigError(
            f"simulation.output_dt = {so.output_dt} s must divide scenario.thrust_error_interval = {dt_e} s "
            f"into a whole number of steps; e.g. output_dt = {dt_e / max(1, round(k))}"
        )
    return dt_e, n_int, int(round(k))


def thrust_error_draws(cfg: Config, n_intervals: int | None = None) -> np.ndarray:
    """Per-interval, per-axis thrust error e in [-b, b] (rows: intervals), from ``scenario.seed``.

    Zero when ``scenario.thrust_error`` is off. Drawn with numpy's PCG64 so a
    seed gives the same draws on every platform.

    Parameters
    ----------
    cfg : Config
        The flight's configuration (``scenario.seed``, ``thrust_error``, ``thrust_error_bound``).
    n_intervals : int or None, optional
        Number of intervals; None: :func:`interval_layout`'s.

    Returns
    -------
    numpy.ndarray
        Shape (n_intervals, 3) [m/s^2].
    """
    if n_intervals is None:
        n_intervals = interval_layout(cfg)[1]
    sc = cfg.scenario
    if not sc.thrust_error:
        return np.zeros((n_intervals, 3))
    rng = np.random.Generator(np.random.PCG64(sc.seed))
    return rng.uniform(-sc.thrust_error_bound, sc.thrust_error_bound, size=(n_intervals, 3))


def trajectory_from_states(law: str, cfg: Config, t: np.ndarray, X: np.ndarray, P: np.ndarray) -> Trajectory:
    """A :class:`Trajectory` with every guidance diagnostic, from states X (N, 10) and parameters P at t.

    Parameters
    ----------
    law : str
        A registered law's name.
    cfg : Config
        The configuration of the closed loop.
    t : numpy.ndarray
        Times [s], shape (N,).
    X : numpy.ndarray
        States, shape (N, 10), by :data:`~mss_casadi.model.plant.STATE`.
    P : numpy.ndarray
        Parameters of the closed loop at each row, shape (N, 4), or (N, 7) when sampled.

    Returns
    -------
    Trajectory
    """
    _, diag = closed_loop_functions(law, cfg)
    n = t.size
    out = diag.map(n)(t[None, :], X.T, P.T)
    names = diag.name_out()
    diagnostics = {name: np.asarray(val).T for name, val in zip(names, out)}
    return Trajectory.from_states(t, X, diagnostics)


def _thrust_extremes(thrust: np.ndarray | None) -> dict:
    """peak_thrust_n, min_thrust_n and max_thrust_tilt_deg of applied thrust samples (N, 3); NaN without them."""
    if thrust is None or not len(thrust):
        return dict(peak_thrust_n=math.nan, min_thrust_n=math.nan, max_thrust_tilt_deg=math.nan)
    size = np.linalg.norm(thrust, axis=1)
    tilt = np.degrees(np.arctan2(np.hypot(thrust[:, 0], thrust[:, 1]), thrust[:, 2]))
    return dict(
        peak_thrust_n=float(np.max(size)), min_thrust_n=float(np.min(size)), max_thrust_tilt_deg=float(np.max(tilt))
    )


def _left_map(cfg: Config, traj: Trajectory) -> tuple[str, str] | None:
    """(FAILED, why) if a sample of the flight is off its terrain map (the ground there is unknown), else None."""
    ms = map_site(cfg.terrain)
    q = np.max(np.abs(traj.r[:, :2]), axis=1)
    off = np.flatnonzero(q > ms.room_m)
    if not off.size:
        return None
    k = int(off[0])
    x, y = traj.r[k, :2]
    return FAILED, (
        f"left the terrain map at t = {traj.t[k]:.1f} s, ({x:.0f}, {y:.0f}) m from the site (the map holds "
        f"{ms.room_m:.0f} m around it): the ground there is unknown; use a larger map or an initial state nearer the site"
    )


def _clearances(cfg: Config, traj: Trajectory, path_clearance: tuple[float, float] | None) -> tuple[float, float]:
    """The summary's terrain clearances: (smallest, smallest over a step) of the samples and ``path_clearance``.

    Over a terrain map the clearance is the height above the map, and "over a step" is outside the envelope's
    landing pad (q >= w_1)."""
    if cfg.terrain.map is None:
        clearance = terrain_model(cfg.terrain, cfg.barrier).clearance_np(traj.r)
    else:  # the ground is the map (the law flew its step envelope)
        ground = map_site(cfg.terrain).ground  # as the integrators' events take it (mss_casadi.integrate.events)
        clearance = traj.r[:, 2] - np.asarray(ground.map(len(traj.r))(traj.r[:, :2].T)).ravel()
    q = np.max(np.abs(traj.r[:, :2]), axis=1)
    over = q >= cfg.terrain.widths[0]
    c_min = float(np.min(clearance))
    s_min = float(np.min(clearance[over])) if np.any(over) else math.inf
    if path_clearance is not None:
        c_min, s_min = min(c_min, float(path_clearance[0])), min(s_min, float(path_clearance[1]))
    return c_min, s_min


def summarize(
    law: str,
    cfg: Config,
    traj: Trajectory,
    status: str,
    reason: str,
    wall: float,
    path_clearance: tuple[float, float] | None = None,
) -> Summary:
    """Terminal summary from a trajectory whose last row is the stop event.

    ``path_clearance`` = (smallest terrain clearance, smallest clearance over a
    step) over the whole path between the samples, from the integrator
    (:func:`mss_casadi.integrate.events.segment_minima`); the clearances of the summary
    are the smaller of those and the samples' (None: the samples only).

    ``status`` is how the integration stopped (``LANDED``: at the touchdown
    altitude, ``TIMEOUT`` or ``FAILED``, with its ``reason``); the summary's
    status is the flight's outcome under ``cfg.touchdown``
    (:func:`~mss_casadi.status.classify_flight`).

    Parameters
    ----------
    law : str
        The law's name.
    cfg : Config
        The run's configuration.
    traj : Trajectory
        The trajectory; its last row is the stop event.
    status : str
        How the integration stopped: ``LANDED``, ``TIMEOUT`` or ``FAILED``.
    reason : str
        What happened, in words ("" for a touchdown).
    wall : float
        Wall time of the run [s].
    path_clearance : tuple of float or None, optional
        (smallest terrain clearance, smallest clearance over a step) over the path [m]; None: the samples only.

    Returns
    -------
    Summary
    """
    c_min, s_min = _clearances(cfg, traj, path_clearance)
    if cfg.terrain.map is not None and status != FAILED:
        status, reason = _left_map(cfg, traj) or (status, reason)
    rf, vf = traj.r[-1], traj.v[-1]
    thrust = traj.diagnostics.get("thrust")
    s = Summary(
        law=law,
        status=status,
        reason=reason,
        fuel_used_kg=float(cfg.vehicle.m0 - traj.m[-1]),
        touchdown_time_s=float(traj.t[-1]) if status == LANDED else float("nan"),
        final_position_m=cast("tuple[float, float, float]", tuple(float(x) for x in rf)),
        final_velocity_mps=cast("tuple[float, float, float]", tuple(float(x) for x in vf)),
        miss_distance_m=float(np.linalg.norm(rf)),
        horizontal_miss_m=float(np.linalg.norm(rf[:2])),
        min_terrain_clearance_m=c_min,
        min_step_clearance_m=s_min,
        terrain_violated=c_min < 0,
        **_thrust_extremes(thrust),
        seed=cfg.scenario.seed,
        perturbation=cfg.scenario.perturbation,
        wall_time_s=float(wall),
        t_f_s=float(cfg.scenario.t_f),
    )
    outcome, why = classify_flight(
        status,
        reason,
        terrain_violated=s.terrain_violated,
        min_terrain_clearance_m=s.min_terrain_clearance_m,
        final_velocity_mps=s.final_velocity_mps,
        horizontal_miss_m=s.horizontal_miss_m,
        limits=cfg.touchdown,
    )
    return dataclasses.replace(s, status=outcome, reason=why)
