"""Closed-loop simulation with CVODES (through CasADi), touchdown detection and terminal summary.

Each thrust-error draw is held over ``scenario.thrust_error_interval`` seconds
(docs/deviations.md, deviation 7), so CVODES is restarted at each interval
boundary (:mod:`mss_casadi.integrate.cvodes`); continuous guidance integrates the whole
flight in one call, sampled guidance one call per guidance segment. The first
touchdown (r_z = ``simulation.touchdown_altitude``) and the terrain clearance
are found between the output samples, on a 5 ms event grid
(:mod:`mss_casadi.integrate.events`); the touchdown is located to 1e-9 s by
:func:`~mss_casadi.integrate.events.locate_touchdown`, each iterate an integrator call. One Ctrl-C stops a
flight at once, even inside one long CVODES call (:mod:`mss_casadi.integrate.interrupt`)."""

from __future__ import annotations

import math
import time

import numpy as np

from mss_casadi.integrate.closedloop import initial_state
from mss_casadi.integrate.cvodes import _event_substeps, _integrator, _loop_flight, _one_call_flight
from mss_casadi.integrate.events import EVENT_DT, path_minima
from mss_casadi.integrate.held import flight_guide, hold_grid, with_controller_stats
from mss_casadi.integrate.interrupt import interruptible
from mss_casadi.integrate.results import (
    SimulationResult,
    interval_layout,
    summarize,
    thrust_error_draws,
    trajectory_from_states,
)
from mss_casadi.laws.registry import check_law
from mss_casadi.model.barriers import check_config
from mss_casadi.model.config import Config

__all__ = [
    "simulate",
]


def simulate(law: str, cfg: Config | None = None) -> SimulationResult:
    """Run one closed-loop flight of ``law`` under ``cfg`` with CVODES; returns its :class:`SimulationResult`.

    Stops at the first touchdown (r_z = ``simulation.touchdown_altitude``) or at t_f. CVODES reports the state on an
    event grid of at most :data:`~mss_casadi.integrate.events.EVENT_DT` inside each output period (its own interpolant, no
    extra steps); the touchdown and the terrain clearance are taken over the path between those points
    (:mod:`mss_casadi.integrate.events`), the trajectory keeps the output grid. Same configuration (seed included), same
    result, bit for bit. Continuous guidance is integrated in one call per run (every thrust-error interval's
    CVODES call chained in CasADi), sampled guidance one call per guidance segment. Called from the main thread,
    the flight runs in a helper thread so that one Ctrl-C raises ``KeyboardInterrupt`` here within about 0.1 s,
    even inside one CVODES call (:func:`mss_casadi.integrate.interrupt.interruptible`).

    Parameters
    ----------
    law : str
        A registered law's name.
    cfg : Config or None, optional
        The configuration; None: the default ``Config()``. An invalid one, or an unknown law, raises a ConfigError.

    Returns
    -------
    SimulationResult
        The terminal summary (``.summary``), the trajectory on the output grid (``.trajectory``) and ``cfg``.

    Examples
    --------
    The paper's nominal case (Sec. 5.2) flown by MSS-OTALG; a changed setting is a new configuration:

    >>> from mss_casadi.model.config import Config
    >>> s = simulate("mss-otalg", Config()).summary
    >>> s.status, round(s.fuel_used_kg, 2), round(s.horizontal_miss_m, 2)
    ('landed', 380.43, 0.01)
    >>> simulate("mss-otalg", Config().with_(scenario={"perturbation": True})).summary.status
    'landed'
    """
    return interruptible(_simulate, law, cfg, one_call=True)  # one Ctrl-C stops even one long CVODES call


def _simulate(law: str, cfg: Config | None, one_call: bool) -> SimulationResult:
    """:func:`simulate`; ``one_call=False``: the loop of one CVODES call per interval from Python (the baseline)."""
    check_law(law)
    cfg = check_config(cfg or Config())
    wall0 = time.perf_counter()
    dt_e, n_int, k = interval_layout(cfg)
    guide = flight_guide(law, cfg, n_int, k)  # None: continuous guidance (the paper's model)
    grid = guide.grid if guide else hold_grid(cfg, None, n_int, k)
    n_g = grid.per_interval  # segments per thrust-error interval (1 unless the guidance period is shorter)
    sub = _event_substeps(cfg, k) if n_g == 1 else max(1, math.ceil(dt_e / n_g / EVENT_DT - 1e-9))
    n_pts = k * sub if n_g == 1 else sub  # event-grid points per segment
    draws = thrust_error_draws(cfg, n_int)
    amp = cfg.scenario.perturbation_amplitude if cfg.scenario.perturbation else 0.0
    F1 = _integrator(law, cfg, 1)
    x, hold = (np.asarray(initial_state(law, cfg)).ravel(), np.zeros(0)) if guide is None else guide.initial_state(cfg)
    flight = None
    if one_call and guide is None:
        flight = _one_call_flight(law, cfg, F1, x, draws, amp, dt_e, n_int, n_pts, sub)
    if flight is None:  # sampled guidance, the baseline, or a failure somewhere up to t_f: segment by segment
        F = _integrator(law, cfg, n_pts)
        flight = _loop_flight(law, cfg, guide, grid, F, F1, x, hold, draws, amp, dt_e, n_pts, sub)
    ts, xs, ps, grid_t, grid_x, status, reason = flight
    minima = path_minima(cfg.terrain, np.concatenate(grid_t), np.vstack(grid_x))
    path = tuple(minima[:, 1:].min(axis=0)) if minima.size else None
    traj = trajectory_from_states(law, cfg, ts, xs, ps)
    summary = summarize(law, cfg, traj, status, reason, time.perf_counter() - wall0, path_clearance=path)
    summary = with_controller_stats(summary, guide)
    return SimulationResult(summary=summary, trajectory=traj, config=cfg)
