"""Flight conditions of the flight software: the guidance rate and the navigation errors (all off by default).

Two configuration sections, TOML tables of the same names:

``[guidance] rate_hz``
    The command is computed at this rate from the state at the update and held between updates
    (zero-order hold), as flight software does; not set (the default): continuous guidance, the
    paper's model. The guidance period 1 / rate_hz must divide ``simulation.output_dt`` (10, 20, 40,
    50, 100 Hz ... at the default 0.1 s) or be a whole multiple of ``scenario.thrust_error_interval``
    (10, 5, 2, 1, 0.5 Hz ...), so that guidance updates, thrust-error draws and output samples share
    one grid in both integrators.
``[navigation]``
    Per-axis standard deviations of the errors of the state the law sees: r + b_r + w_r and
    v + b_v + w_v, the biases b drawn once per run and the white noise w at each guidance update,
    from the run's seed (:func:`navigation_draws`). ``preset = "trn"`` fills the four values of
    :data:`NAVIGATION_PRESETS` (keys given next to it win). Errors are sampled at guidance updates, so
    they need a guidance rate: ``[guidance] rate_hz`` or a controller law's own rate (checked where a
    run starts, :func:`check_navigation`).
``[lcvx_mpc]``
    The settings of the on-board convex guidance ``lcvx-mpc`` (:class:`LCVXMPCOptions`, read by
    :mod:`mss_casadi.lcvx.mpc`; docs/lcvx-mpc.md). A configuration whose ``[lcvx_mpc]`` is the default
    writes no such table, so the campaigns of the other laws keep their identity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.sections import Section
from mss_casadi.validate import integer, nonneg, number, positive

__all__ = [
    "GuidanceRate",
    "GUIDANCE_RATE_RANGE_HZ",
    "guidance_rate",
    "Navigation",
    "NAVIGATION_PRESETS",
    "NAVIGATION_STREAM",
    "navigation_preset",
    "guidance_period",
    "check_navigation",
    "navigation_draws",
    "LCVXMPCOptions",
    "MPC_SOLVERS",
]

#: Spawn key of the navigation errors' random stream, apart from the thrust-error draws of the same seed.
NAVIGATION_STREAM = 12

#: Named navigation grades (docs/model.md, "Flight conditions", with the sources of the numbers).
#: "trn": terrain-relative navigation with a Doppler velocimeter. Position bias: the Mars 2020 Lander
#: Vision System's 40 m position-estimation requirement (Johnson et al., AAS GN&C 2020, 600 field-test
#: runs), read as a 3-sigma bound per axis (our reading): 40 / 3 = 13 m. Position and velocity noise:
#: ALHAT's Navigation Doppler Lidar, "a few meters" range and "a few cm/s" velocity precision
#: (Amzajerdian et al., NASA Langley), read as 3 m and 0.03 m/s (our reading of "a few"). No published
#: velocity bias was found: 0.
NAVIGATION_PRESETS: dict[str, dict[str, float]] = {
    "trn": {
        "position_bias_sd_m": 13.0,
        "position_noise_sd_m": 3.0,
        "velocity_bias_sd_mps": 0.0,
        "velocity_noise_sd_mps": 0.03,
    },
}


#: Allowed guidance rates [Hz], both ends included: a flight computer's. The slow end is the Apollo lunar module's
#: 2 s landing-guidance cycle (0.5 Hz); the fast end, 100 Hz (a 10 ms cycle), is the fastest rate whose period divides
#: the default output sample of 0.1 s ten times. Beyond it the flight only gets slower: CVODES restarts at every update
#: and the held command approaches continuous guidance (50 Hz already moves MSS-OTALG's fuel by 0.07 kg); 10^9 Hz would
#: allocate terabytes. Below 0.5 Hz the first command is held for seconds on a 100 s descent (0.001 Hz: all flight).
GUIDANCE_RATE_RANGE_HZ = (0.5, 100.0)


def guidance_rate(name: str, value: object, flag: str = "--guidance-rate", *, optional: bool = True) -> float:
    """``value`` as a guidance rate [Hz], checked to lie in :data:`GUIDANCE_RATE_RANGE_HZ`.

    The one check of every guidance rate: ``[guidance] rate_hz`` (and so ``--guidance-rate``), a controller law's
    own ``rate_hz`` and ``[lcvx_mpc] rate_hz``.

    Parameters
    ----------
    name : str
        The rate's name in the message, e.g. ``"guidance.rate_hz"``.
    value : object
        The rate [Hz].
    flag : str, optional
        How the user sets it besides ``name``, named in the fix (default ``"--guidance-rate"``; "" for none).
    optional : bool, optional
        The rate may be left out (continuous guidance), said in the fix (default True).

    Returns
    -------
    float
        The rate [Hz].

    Raises
    ------
    ConfigError
        If ``value`` is not a number in the range, naming the value, the range and a fix.
    """
    lo, hi = GUIDANCE_RATE_RANGE_HZ
    rate = number(name, value)
    if not lo <= rate <= hi:  # NaN too
        also = f" ({flag} {rate:g})" if flag else ""
        raise ConfigError(
            f"{name} = {rate:g} Hz{also} is outside [{lo:g}, {hi:g}] Hz, a flight computer's guidance rates; "
            f"give a rate in that range, e.g. 50" + (", or omit it for continuous guidance" if optional else "")
        )
    return rate


@dataclass(frozen=True)
class GuidanceRate(Section):
    """The rate of the guidance command (``[guidance]``); not set: continuous guidance (the paper)."""

    rate_hz: float | None = None
    """Guidance updates per second [Hz], in :data:`GUIDANCE_RATE_RANGE_HZ` ([0.5, 100] Hz); the command is held
    between updates (zero-order hold). Its period must divide ``simulation.output_dt`` or be a multiple of
    ``scenario.thrust_error_interval``."""

    _section = "guidance"

    def __post_init__(self) -> None:
        if self.rate_hz is not None:
            object.__setattr__(self, "rate_hz", guidance_rate("guidance.rate_hz", self.rate_hz))


@dataclass(frozen=True)
class Navigation(Section):
    """Errors of the state the guidance law sees (``[navigation]``), per axis, standard deviations; all 0: none."""

    position_bias_sd_m: float = 0.0
    """Bias b_r of the position [m], drawn once per run."""
    position_noise_sd_m: float = 0.0
    """White noise w_r of the position [m], drawn at each guidance update."""
    velocity_bias_sd_mps: float = 0.0
    """Bias b_v of the velocity [m/s], drawn once per run."""
    velocity_noise_sd_mps: float = 0.0
    """White noise w_v of the velocity [m/s], drawn at each guidance update."""

    _section = "navigation"

    def __post_init__(self) -> None:
        for n in ("position_bias_sd_m", "position_noise_sd_m", "velocity_bias_sd_mps", "velocity_noise_sd_mps"):
            value = nonneg(f"navigation.{n}", getattr(self, n))
            if not math.isfinite(value):
                raise ConfigError(f"navigation.{n} = {value} must be a finite standard deviation; e.g. 0 or 3")
            object.__setattr__(self, n, value)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Navigation:
        """The section of a TOML table; ``preset = "NAME"`` fills the preset's values, keys given with it win.

        Parameters
        ----------
        data : dict
            The ``[navigation]`` table.
        """
        if isinstance(data, dict) and "preset" in data:
            data = dict(data)
            data = {**navigation_preset(data.pop("preset")).to_dict(), **data}
        return super().from_dict(data)

    @property
    def active(self) -> bool:
        """True when any error is on."""
        return any(v > 0 for v in self.sds)

    @property
    def sds(self) -> np.ndarray:
        """Standard deviations (bias r, noise r, bias v, noise v) as an array."""
        return np.array(
            [self.position_bias_sd_m, self.position_noise_sd_m, self.velocity_bias_sd_mps, self.velocity_noise_sd_mps]
        )


def navigation_preset(name: str) -> Navigation:
    """The :class:`Navigation` of a named grade (:data:`NAVIGATION_PRESETS`) or ``"none"`` (no errors).

    Parameters
    ----------
    name : str
        Preset name: ``"none"`` or a key of :data:`NAVIGATION_PRESETS` (``"trn"``).

    Returns
    -------
    Navigation
        The preset's standard deviations (all 0 for ``"none"``).

    Raises
    ------
    ConfigError
        If ``name`` is not a known preset.
    """
    if name == "none":
        return Navigation()
    if name not in NAVIGATION_PRESETS:
        raise ConfigError(
            f"navigation preset {name!r} is unknown; choose one of {['none', *NAVIGATION_PRESETS]} "
            f"or give the four standard deviations in [navigation]"
        )
    return Navigation(**NAVIGATION_PRESETS[name])


def guidance_period(rate_hz: float, output_dt: float, error_interval: float, where: str = "guidance.rate_hz") -> float:
    """The guidance period 1 / rate_hz [s], checked to divide ``output_dt`` or to be a multiple of ``error_interval``.

    Parameters
    ----------
    rate_hz : float
        Guidance rate [Hz], > 0.
    output_dt : float
        Output sample interval ``simulation.output_dt`` [s].
    error_interval : float
        Thrust-error draw interval ``scenario.thrust_error_interval`` [s].
    where : str, optional
        Name of the rate in the error message (default ``"guidance.rate_hz"``).

    Returns
    -------
    float
        The period 1 / rate_hz [s].

    Raises
    ------
    ConfigError
        If the period neither divides ``output_dt`` nor is a whole multiple of ``error_interval`` (the message
        lists rates that fit).
    """
    period = 1.0 / rate_hz
    for base, divides in ((output_dt, True), (error_interval, False)):
        ratio = base / period if divides else period / base
        if abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1:
            return period
    fast = [f"{j / output_dt:g}" for j in (1, 2, 4, 5, 10)]
    slow = [f"{1 / (j * error_interval):g}" for j in (1, 2, 5, 10)]
    raise ConfigError(
        f"{where} = {rate_hz:g} Hz: its period {period:g} s must divide simulation.output_dt = {output_dt:g} s or be a "
        f"whole multiple of scenario.thrust_error_interval = {error_interval:g} s (one grid for the updates, the "
        f"thrust-error draws and the samples); e.g. {', '.join(fast)} Hz or {', '.join(slow)} Hz"
    )


def check_navigation(navigation: Navigation, rate_hz: float | None, law: str) -> None:
    """A ConfigError when navigation errors are on without a guidance rate (they are drawn at guidance updates).

    Parameters
    ----------
    navigation : Navigation
        The run's navigation errors.
    rate_hz : float or None
        The run's guidance rate [Hz] (``[guidance] rate_hz`` or the controller law's own); None: continuous.
    law : str
        Name of the law, for the message.

    Raises
    ------
    ConfigError
        If ``navigation.active`` and ``rate_hz`` is None.
    """
    if navigation.active and rate_hz is None:
        raise ConfigError(
            f"navigation errors are drawn at each guidance update, but law {law!r} is continuous (no guidance rate); "
            f"set [guidance] rate_hz (e.g. 50) or --guidance-rate 50, or turn the errors off (--navigation none)"
        )


def navigation_draws(navigation: Navigation, seed: int, n_updates: int) -> tuple[np.ndarray, np.ndarray]:
    """``(bias (6,), noise (n_updates, 6))`` of one run: [r (3), v (3)] errors from ``seed``.

    Standard normal draws of numpy's PCG64 on the stream (``seed``, :data:`NAVIGATION_STREAM`), scaled
    by the standard deviations: the bias first (6 draws), then the noise of each update in turn, so a
    seed gives the same errors on every platform whatever the errors' sizes (zero sizes give zeros).

    Parameters
    ----------
    navigation : Navigation
        Standard deviations of the errors.
    seed : int
        The run's seed.
    n_updates : int
        Number of guidance updates (rows of the noise).

    Returns
    -------
    bias : numpy.ndarray
        Bias [b_r (m), b_v (m/s)], shape (6,).
    noise : numpy.ndarray
        White noise [w_r (m), w_v (m/s)] of each update, shape (n_updates, 6).
    """
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(NAVIGATION_STREAM,))))
    b_r, w_r, b_v, w_v = navigation.sds
    bias = rng.standard_normal(6) * np.repeat([b_r, b_v], 3)
    noise = rng.standard_normal((n_updates, 6)) * np.repeat([w_r, w_v], 3)
    return bias, noise


#: cvxpy solvers the controller accepts (second-order cone solvers; CLARABEL is the measured default).
MPC_SOLVERS = ("CLARABEL", "ECOS", "SCS")


@dataclass(frozen=True)
class LCVXMPCOptions(Section):
    """Settings of the ``lcvx-mpc`` and ``lcvx-mpc-free`` laws (``[lcvx_mpc]``)."""

    replan_s: float = 1.0
    """Re-plan period [s], > 0: the fixed-final-time problem is re-solved from the seen state this often."""
    rate_hz: float = 10.0
    """The controller's guidance rate [Hz], in :data:`GUIDANCE_RATE_RANGE_HZ` (its ``rate_hz``; ``[guidance] rate_hz``
    wins when set): the
    command is the planned thrust acceleration of the interval holding the time of the call."""
    n_nodes: int = 30
    """Intervals N of every plan, in [4, 400]; the horizon shrinks with N fixed, so dt = t_go / N."""
    thrust_margin: float = 0.65
    """Fraction of ``vehicle.t_max`` the plans may use, in (0, 1]: the rest is the closed loop's reserve."""
    free_thrust_margin: float = 0.6
    """The same fraction for ``lcvx-mpc-free``, in (0, 1]: its shorter flight needs a larger reserve."""
    terminal_s: float = 2.0
    """Minimum horizon [s], > 0: with t_go below it the law hands over to ZEM/ZEV (eq. classical_acc)."""
    touchdown_speed_mps: float = 0.2
    """Descent speed [m/s], >= 0, of the plans and the terminal law at the touchdown altitude
    (``simulation.touchdown_altitude``)."""
    touchdown_lead_s: float = 1.0
    """The plans reach the touchdown altitude this long [s], >= 0, before ``scenario.t_f`` (the flight ends at t_f)."""
    solver: str = "CLARABEL"
    """cvxpy solver of the re-plans, one of :data:`MPC_SOLVERS` (it must be installed)."""
    tolerance: float = 1e-6
    """Gap and feasibility tolerance of the re-plans' solver, in (0, 1e-3]."""

    _section = "lcvx_mpc"

    def __post_init__(self) -> None:
        for name in ("replan_s", "terminal_s", "tolerance"):
            object.__setattr__(self, name, positive(f"lcvx_mpc.{name}", getattr(self, name)))
        object.__setattr__(self, "rate_hz", guidance_rate("lcvx_mpc.rate_hz", self.rate_hz, "", optional=False))
        for name in ("touchdown_speed_mps", "touchdown_lead_s"):
            object.__setattr__(self, name, nonneg(f"lcvx_mpc.{name}", getattr(self, name)))
        if self.tolerance > 1e-3:
            raise ConfigError(f"lcvx_mpc.tolerance = {self.tolerance} must be in (0, 1e-3]; e.g. 1e-6")
        object.__setattr__(
            self, "n_nodes", integer("lcvx_mpc.n_nodes", self.n_nodes, 4, "must be an integer in [4, 400]; e.g. 30")
        )
        if self.n_nodes > 400:
            raise ConfigError(f"lcvx_mpc.n_nodes = {self.n_nodes} must be an integer in [4, 400]; e.g. 30")
        for name in ("thrust_margin", "free_thrust_margin"):
            margin = positive(f"lcvx_mpc.{name}", getattr(self, name))
            if margin > 1.0:
                raise ConfigError(
                    f"lcvx_mpc.{name} = {margin} must be in (0, 1] (a fraction of vehicle.t_max); e.g. 0.65"
                )
            object.__setattr__(self, name, margin)
        if not isinstance(self.solver, str) or self.solver.upper() not in MPC_SOLVERS:
            raise ConfigError(f"lcvx_mpc.solver = {self.solver!r} is unknown; choose one of {list(MPC_SOLVERS)}")
        object.__setattr__(self, "solver", self.solver.upper())
