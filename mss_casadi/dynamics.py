"""Lander dynamics as CasADi expressions: eq. (dynamics) with thruster lag, thrust clip and error.

State ``x = [r (3), v (3), m, a_lag (3)]``: position, velocity, mass and the lagged
thrust acceleration, laid out once by :data:`STATE` (every module slices the
state through it). Parameters ``p = [e (3), amp]``: the per-axis thrust
error of the current hold interval and the perturbation amplitude; a sampled
closed loop (``[guidance] rate_hz`` or a controller law, :func:`sampled`) has
``p = [e (3), amp, a_hold (3)]``, the held command in place of the law's a_cmd.

* Lag (Sec. 5.1): a-dot = (a_cmd - a) / tau (``vehicle.lag = false``: a = a_cmd).
* Thrust (docs/deviations.md, deviation 7): T = m a with each axis scaled by (1 + e_i), e_i uniform
  in [-b, b] and held over an interval, then limited by the engine (:func:`limited_thrust`):
  pointed into the cone of ``vehicle.pointing_max_deg`` about +z, raised to the floor
  ``vehicle.thrust_min_n`` and norm clipped at T_max (unless ``vehicle.clip`` is false).
  The paper perturbs the thrust *command* (Sec. 5.1), so the applied thrust is inside
  every limit; ``scenario.thrust_error_point = "thrust"`` perturbs the limited thrust instead.
* Perturbation (Sec. 5.3.2): a_p = amp * a_c * sin(omega t) with a_c the applied
  thrust acceleration T / m by default (``scenario.perturbation_reference``:
  "applied", "lagged" or "commanded"; docs/deviations.md, deviation 14).
* Mass flow from the actual thrust: m-dot = -||T|| / (I_sp g_e).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from .config import Config, Vehicle
from .guidance import get_law, guidance_expressions
from .runparams import RuntimeModel, runtime_size, runtime_values, symbolic_view

__all__ = [
    "STATE",
    "StateLayout",
    "STATE_SIZE",
    "PARAM_SIZE",
    "HELD_PARAM_SIZE",
    "HOLD",
    "sampled",
    "param_size",
    "point_mass_rhs",
    "clipped_thrust",
    "limited_thrust",
    "closed_loop_expressions",
    "closed_loop_functions",
    "runtime_arguments",
    "initial_state",
]

class StateLayout:
    """Names of the closed-loop state's parts and where each sits in ``x``.

    ``STATE.r``, ``STATE.v``, ``STATE.a_lag`` are slices and ``STATE.m`` an
    index, so ``x[STATE.r]`` reads a CasADi or numpy state vector and
    ``X[:, STATE.r]`` a history with one state per row.
    """

    r = slice(0, 3)
    """Position [m] (ENU, landing site at the origin)."""
    v = slice(3, 6)
    """Velocity [m/s]."""
    m = 6
    """Mass [kg]."""
    a_lag = slice(7, 10)
    """Lagged thrust acceleration [m/s^2] (thruster lag of Sec. 5.1)."""
    size = 10
    """Length of the state vector."""
    names = ("r", "v", "m", "a_lag")
    """The parts, in their order in ``x``."""

    def split(self, x):
        """``(r, v, m, a_lag)`` of a state vector (CasADi or 1-D numpy) or, along the last axis, a history.

        Parameters
        ----------
        x : casadi.SX or casadi.DM or numpy.ndarray
            A state vector, or a history of shape (N, 10) with one state per row.
        """
        if isinstance(x, np.ndarray) and x.ndim == 2:
            return x[:, self.r], x[:, self.v], x[:, self.m], x[:, self.a_lag]
        return x[self.r], x[self.v], x[self.m], x[self.a_lag]

    def altitude(self, x):
        """r_z of a state vector.

        Parameters
        ----------
        x : casadi.SX or casadi.DM or numpy.ndarray
            A state vector.
        """
        return x[self.r.start + 2]

    def vertical_speed(self, x):
        """v_z of a state vector.

        Parameters
        ----------
        x : casadi.SX or casadi.DM or numpy.ndarray
            A state vector.
        """
        return x[self.v.start + 2]

    def pack(self, r, v, m, a_lag):
        """The state vector from its parts (CasADi if any part is symbolic or a DM, else numpy).

        Parameters
        ----------
        r, v : array_like or casadi.SX
            Position [m] and velocity [m/s].
        m : float or casadi.SX
            Mass [kg].
        a_lag : array_like or casadi.SX
            Lagged thrust acceleration [m/s^2].
        """
        parts = (r, v, m, a_lag)
        if any(isinstance(p, (ca.SX, ca.MX, ca.DM)) for p in parts):
            return ca.vertcat(*parts)
        return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)) for p in parts])


#: The state layout of every closed loop of the package.
STATE = StateLayout()
STATE_SIZE = STATE.size
PARAM_SIZE = 4
#: Parameters of a sampled closed loop (a guidance rate or a controller law): ``p = [e (3), amp, a_hold (3)]``.
HELD_PARAM_SIZE = 7
#: Where the held command a_hold sits in the parameters of a sampled closed loop.
HOLD = slice(4, 7)


def sampled(law: str, cfg: Config) -> bool:
    """True when ``law`` flies a held command under ``cfg``: ``[guidance] rate_hz`` is set or the law is a controller.

    Parameters
    ----------
    law : str
        Registered law name (:func:`mss_casadi.guidance.get_law`).
    cfg : Config
        The run's configuration.

    Returns
    -------
    bool
        Whether the closed loop is sampled (zero-order hold).
    """
    return cfg.guidance.rate_hz is not None or get_law(law).controller is not None


def param_size(law: str, cfg: Config) -> int:
    """Length of the closed loop's parameters: :data:`HELD_PARAM_SIZE` when :func:`sampled`, else :data:`PARAM_SIZE`.

    Parameters
    ----------
    law : str
        Registered law name (:func:`mss_casadi.guidance.get_law`).
    cfg : Config
        The run's configuration.

    Returns
    -------
    int
        Length of ``p`` (plus ``theta``, the run-time t_f and gains, for a :class:`~mss_casadi.runparams.RuntimeModel`).
    """
    return (HELD_PARAM_SIZE if sampled(law, cfg) else PARAM_SIZE) + runtime_size(cfg)


def point_mass_rhs(r, v, m, thrust, g, isp, g_e, a_p=0.0):
    """Eq. (dynamics): r-dot = v, v-dot = T/m + g + a_p, m-dot = -||T|| / (I_sp g_e).

    Parameters
    ----------
    r : casadi.SX
        Position [m] (not used by the right-hand side; kept for the equation's form).
    v : casadi.SX
        Velocity [m/s].
    m : casadi.SX
        Mass [kg].
    thrust : casadi.SX
        Applied thrust T [N], a 3-vector.
    g : casadi.DM
        Gravity vector [m/s^2].
    isp : float
        Specific impulse I_sp [s].
    g_e : float
        Earth's standard gravity [m/s^2].
    a_p : casadi.SX or float, optional
        Perturbation acceleration [m/s^2] (default 0).

    Returns
    -------
    r_dot, v_dot, m_dot : casadi.SX
        The time derivatives of position, velocity and mass.
    """
    return v, thrust / m + g + a_p, -safe_norm(thrust) / (isp * g_e)


def safe_norm(x):
    """Euclidean norm, with a smooth floor so that its derivative exists at 0."""
    return ca.sqrt(ca.sumsqr(x) + 1e-300)


def clipped_thrust(a, m, t_max):
    """T = m a with its norm clipped at T_max (one gimballed engine, docs/deviations.md, deviation 7).

    Parameters
    ----------
    a : casadi.SX
        Thrust acceleration [m/s^2], a 3-vector.
    m : casadi.SX or float
        Mass [kg].
    t_max : float
        Largest thrust magnitude T_max [N].

    Returns
    -------
    casadi.SX
        Thrust [N].
    """
    thrust = m * a
    return thrust * ca.fmin(1.0, t_max / safe_norm(thrust))


def limited_thrust(thrust, veh: Vehicle):
    """The applied thrust: ``thrust`` (the command, N) within the engine's floor, cone and T_max.

    T_min = ``veh.thrust_min_n`` (AP07's rho1), theta = ``veh.pointing_max_deg`` (AP07's
    thrust-pointing cone about +z), T_max = ``veh.t_max`` (only when ``veh.clip``). Without a
    floor and a cone this is the norm clip of :func:`clipped_thrust` (the same expression,
    bit for bit). Otherwise (docs/model.md, "Thrust limits"):

    1. direction: d = T / ||T|| inside the cone; a command at tilt phi > theta (from +z) keeps
       its azimuth and is folded back to tilt theta (180 - phi) / (180 - theta), so that it is
       on the cone's edge just outside it and along +z when it points straight down (a
       clamp to the edge would make the thrust jump by 2 T_min sin(theta) where a downward
       command's horizontal part changes sign, and the sliding laws chatter on that jump);
       a zero command points along +z;
    2. magnitude: the command's component along d, max(T . d, 0) (||T|| inside the cone),
       raised to T_min, then clipped at T_max.

    Parameters
    ----------
    thrust : casadi.SX
        Commanded thrust [N], a 3-vector.
    veh : Vehicle
        Vehicle section with ``thrust_min_n``, ``pointing_max_deg``, ``t_max`` and ``clip``.

    Returns
    -------
    casadi.SX
        Applied thrust [N].
    """
    t_min, cone = veh.thrust_min_n, veh.pointing_max_deg
    if t_min <= 0 and cone >= 180:
        return thrust * ca.fmin(1.0, veh.t_max / safe_norm(thrust)) if veh.clip else thrust
    e_z = ca.DM([0.0, 0.0, 1.0])
    d = ca.if_else(ca.sumsqr(thrust) > 0, thrust / safe_norm(thrust), e_z)
    if cone < 180:
        theta = math.radians(cone)
        h = ca.sqrt(thrust[0] ** 2 + thrust[1] ** 2 + 1e-300)
        phi = ca.atan2(h, thrust[2])
        folded = theta * (math.pi - phi) / (math.pi - theta)
        edge = ca.vertcat(ca.sin(folded) * thrust[0] / h, ca.sin(folded) * thrust[1] / h, ca.cos(folded))
        d = ca.if_else(ca.logic_and(phi > theta, ca.sumsqr(thrust) > 0), edge, d)
    size = ca.fmax(ca.dot(thrust, d), t_min)  # max(T . d, 0) raised to T_min >= 0
    return (ca.fmin(size, veh.t_max) if veh.clip else size) * d


def closed_loop_expressions(law: str, cfg: Config, t, x, p) -> dict:
    """Right-hand side and outputs of the closed loop at (t, x, p).

    The law's command (or, when :func:`sampled`, the held command ``p[HOLD]``) goes through the lag, the
    thrust error at ``scenario.thrust_error_point``, :func:`limited_thrust`, the perturbation and
    :func:`point_mass_rhs`.

    Parameters
    ----------
    law : str
        Registered law name (:func:`mss_casadi.guidance.get_law`).
    cfg : Config
        The run's configuration.
    t : casadi.SX
        Time [s].
    x : casadi.SX
        State, laid out by :data:`STATE`.
    p : casadi.SX
        Parameters ``[e (3), amp]``, or ``[e (3), amp, a_hold (3)]`` when sampled (:func:`param_size`), followed by
        ``theta`` (the run-time t_f and gains) when ``cfg`` is a :class:`~mss_casadi.runparams.RuntimeModel`.

    Returns
    -------
    dict
        The guidance outputs of :func:`~mss_casadi.guidance.guidance_expressions` with ``ode`` (x-dot),
        ``thrust`` [N] and ``a_p`` [m/s^2] added.
    """
    r, v, m, a = STATE.split(x)
    err, amp = p[0:3], p[3]
    out = guidance_expressions(law, symbolic_view(cfg, p), t, r, v, m)  # theta = p[-10:] for a RuntimeModel
    if sampled(law, cfg):  # zero-order hold: the command of the last guidance update (mss_casadi.sampled)
        out["a_cmd"] = p[HOLD]
    veh, sc = cfg.vehicle, cfg.scenario
    a_act = a if veh.lag else out["a_cmd"]
    if sc.thrust_error_point == "command":  # the paper: the command is perturbed, the engine limits it
        thrust = limited_thrust(m * (a_act * (1.0 + err)), veh)
    else:  # the limited thrust is perturbed: the delivered thrust may leave the limits by the error bound
        thrust = limited_thrust(m * a_act, veh) * (1.0 + err)
    a_ref = {"commanded": out["a_cmd"], "lagged": a_act, "applied": thrust / m}[sc.perturbation_reference]
    a_p = amp * a_ref * ca.sin(sc.perturbation_omega * t)
    g = ca.DM(cfg.planet.gravity)
    rdot, vdot, mdot = point_mass_rhs(r, v, m, thrust, g, veh.isp, cfg.planet.g_e, a_p)
    adot = (out["a_cmd"] - a) / veh.tau if veh.lag else ca.DM.zeros(3)
    out.update(ode=ca.vertcat(rdot, vdot, mdot, adot), thrust=thrust, a_p=a_p)
    return out


@functools.lru_cache(maxsize=64)
def closed_loop_functions(law: str, cfg: Config) -> tuple[ca.Function, ca.Function]:
    """``(f, diag)``: ``f(t, x, p) -> x_dot`` and ``diag(t, x, p) -> guidance outputs, thrust, a_p``.

    Cached per (law, configuration).

    Parameters
    ----------
    law : str
        Registered law name (:func:`mss_casadi.guidance.get_law`).
    cfg : Config
        The run's configuration.

    Returns
    -------
    f, diag : casadi.Function
        The right-hand side and the diagnostics of :func:`closed_loop_expressions`.
    """
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", STATE_SIZE)
    p = ca.SX.sym("p", param_size(law, cfg))
    e = closed_loop_expressions(law, cfg, t, x, p)
    f = ca.Function("f", [t, x, p], [e["ode"]], ["t", "x", "params"], ["ode"])
    names = ["a_cmd", "zem_zev", "divert", "sliding", "s1", "s2", "Phi", "p", "d", "thrust", "a_p"]
    diag = ca.Function("diag", [t, x, p], [e[k] for k in names], ["t", "x", "params"], names)
    return f, diag


def runtime_arguments(law: str, cfg: Config, model) -> list:
    """``[theta]`` of a run of ``law`` under ``cfg`` if ``model`` is a :class:`~mss_casadi.runparams.RuntimeModel`, else [].

    The extra argument of the functions built from ``model`` (:func:`mss_casadi.runparams.runtime_values` of the
    run's configuration; a_pmax NaN instead of an error where it cannot be computed and the law is not MSS-OTALG's).

    Parameters
    ----------
    law : str
        Registered law name.
    cfg : Config
        The run's configuration.
    model : Config or RuntimeModel or None
        The configuration the functions are built from.
    """
    if not isinstance(model, RuntimeModel):
        return []
    return [runtime_values(cfg, get_law(law).gains == "mss")]


def initial_state(law: str, cfg: Config, model: Config | None = None):
    """x(0) as a DM: the scenario's r0, v0, the vehicle's m0, and the lag state at the t = 0 command.

    ``model`` is the configuration whose guidance function is evaluated (default
    ``cfg``); the campaign integrator passes its shared model configuration, so
    that one compiled law serves every initial state.

    Parameters
    ----------
    law : str
        Registered law name (:func:`mss_casadi.guidance.get_law`).
    cfg : Config
        The run's configuration.
    model : Config or RuntimeModel or None, optional
        Configuration of the guidance function evaluated at t = 0 (default None: ``cfg``; a
        :class:`~mss_casadi.runparams.RuntimeModel`: with ``cfg``'s t_f and gains as its ``theta``).

    Returns
    -------
    casadi.DM
        The initial state, laid out by :data:`STATE`.
    """
    from .guidance import guidance_function

    r0 = ca.DM(cfg.scenario.r0)
    v0 = ca.DM(cfg.scenario.v0)
    a0 = guidance_function(law, model or cfg)(0.0, r0, v0, cfg.vehicle.m0, *runtime_arguments(law, cfg, model))[0]
    return STATE.pack(r0, v0, cfg.vehicle.m0, a0)
