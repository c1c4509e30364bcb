"""Campaign integrator: error-controlled RK4 on the same CasADi closed loop, compiled and batched.

:func:`mss_casadi.integrate.simulate.simulate` (CVODES) is the reference integrator; this module integrates the very same model,
``f(t, x, p)`` of :func:`mss_casadi.integrate.closedloop.closed_loop_functions`, for Monte Carlo campaigns:

* RK4 steps ``h`` divide the output period (``simulation.output_dt``, which divides the 0.1 s thrust-error hold
  interval): every step sees one thrust-error draw, the output grid is the one :func:`simulate` uses. A step across a
  switch of the model (thrust clip, sat, barrier gates, signs) or with a large embedded error estimate is halved, again
  and again where needed (:mod:`mss_casadi.integrate.stepper`), so the result does not carry the first-order error of a fixed
  step across a jump.
* One output period is one CasADi function (a flat SX function of checked steps, and the halving levels behind
  ``Function.if_else`` for the periods that need them). It is turned into C by CasADi's code generator and compiled
  once with the system C compiler (flags: -O1, no fast-math, no FMA contraction) into a shared library cached on disk
  (``MSS_CASADI_CACHE``, default ``~/.cache/mss-casadi``, named by a hash of the source: a changed model or integrator
  gets a new library); worker processes load the cached library. Without a compiler (or with
  ``MSS_CASADI_NO_COMPILE=1``) the same function runs in CasADi's virtual machine, slower but with the same model.
* The period function is mapped over a batch of runs (:meth:`casadi.Function.map`); each lane is independent
  arithmetic, so a run gives the same bits in any batch, on any executor. Lanes that stop leave the batch.
* Ten output periods are integrated per call (``mapaccum`` around the compiled period function, so the arithmetic is
  that of one period at a time). Each period also returns its path minima between the steps (:mod:`mss_casadi.integrate.events`)
  and which step first reaches the touchdown altitude; the first touchdown is located inside that step by
  :func:`mss_casadi.integrate.events.locate_touchdown` on the length of the last period (whose n steps shrink with it).
* A sampled flight (:mod:`mss_casadi.integrate.held`) of a CasADi law whose guidance period divides the output period has its
  updates computed inside each period's call (:func:`mss_casadi.integrate.stepper.updating_period_function`, the navigation
  errors as parameters; a period with a possible touchdown is replayed one guidance period at a time); slower rates and
  controller laws get the held command from Python between calls of one guidance period.
* The terminal summary is :func:`mss_casadi.integrate.results.summarize` of the output grid and the path clearance, the same
  function the reference uses.

Accuracy against CVODES: ``python benchmarks/bench_campaign.py --accuracy`` measures it over a campaign (every law and
case) and prints the worst and the 99th percentile differences of the terminal summary.
"""

from __future__ import annotations

import functools
import os
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import cast

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.integrate.batchgrid import BatchPeriods, batch_periods, call_params, navigation_errors
from mss_casadi.integrate.closedloop import PARAMS, initial_state, runtime_arguments, sampled
from mss_casadi.integrate.compiled import compile_function, compile_functions
from mss_casadi.integrate.events import locate_touchdown
from mss_casadi.integrate.held import Guide, HoldGrid, batch_commands, flight_guide, hold_grid, with_controller_stats
from mss_casadi.integrate.results import (
    SimulationResult,
    Summary,
    Trajectory,
    interval_layout,
    summarize,
    thrust_error_draws,
    trajectory_from_states,
)
from mss_casadi.integrate.stepper import period_function, thrust_function, updating_period_function
from mss_casadi.laws.registry import check_law, get_law, law_cache, law_names, runtime_fields
from mss_casadi.laws.runparams import RuntimeModel
from mss_casadi.model.barriers import check_config
from mss_casadi.model.config import Config
from mss_casadi.model.navigation import Navigation
from mss_casadi.model.plant import STATE
from mss_casadi.status import FAILED, LANDED, TIMEOUT
from mss_casadi.validate import integer

__all__ = [
    "DEFAULT_STEPS_PER_PERIOD",
    "DEFAULT_BATCH",
    "model_config",
    "compile_models",
    "integrator_compiled",
    "simulate_fast",
    "simulate_many",
]

#: Placeholder initial state of the shared model: above the landing site, valid for any terrain.
MODEL_R0 = (0.0, 0.0, 2500.0)
MODEL_V0 = (0.0, 0.0, 0.0)
#: RK4 steps per output period (0.1 s by default): h = 5 ms.
DEFAULT_STEPS_PER_PERIOD = 20
#: Runs integrated together by one mapped call.
DEFAULT_BATCH = 32
#: Output periods integrated per call (fewer Python round trips; results do not depend on it).
PERIODS_PER_CALL = 10


# ------------------------------------------------------------------ model
#: Placeholder final time of the shared model: each run passes its own t_f at run time.
MODEL_T_F = 100.0
#: Environment variable: "1" compiles t_f and the gains into the model as before this version (one library per gain
#: set and t_f; the baseline of ``benchmarks/bench_sweep.py``); unset or "0": they are run-time parameters.
COMPILED_GAINS_ENV = "MSS_CASADI_COMPILED_GAINS"
#: Environment variable: "1" names every sampled flight's period function by its law, as before this version (one
#: library per law where the code is the same; the baseline of ``benchmarks/bench_compile.py``'s cold start).
PER_LAW_ENV = "MSS_CASADI_PER_LAW_LIBRARIES"


def _runtime(law: str | None) -> bool:
    """True when ``law``'s t_f and gains are run-time parameters: a law given by terms (a user's function or
    controller law may read any field of the configuration, so its model keeps them), unless
    :data:`COMPILED_GAINS_ENV` is set."""
    if os.environ.get(COMPILED_GAINS_ENV, "") not in ("", "0"):
        return False
    return law is None or get_law(law).terms is not None


def model_config(cfg: Config, law: str | None = None) -> Config:
    """``cfg`` with the per-run fields reset: the compiled model's configuration, the cache key of its functions.

    The scenario fields (r0, v0, seed, perturbation and thrust-error flags) and the navigation errors enter the
    integrator only as numbers (initial state, thrust draws, perturbation amplitude, the held command), and so do
    the final time t_f and every registered law's gains (:attr:`~mss_casadi.laws.registry.Law.gains`: the run-time parameters ``theta`` of
    :mod:`mss_casadi.laws.runparams`), so every run of a campaign or a gain sweep shares one compiled model.

    Parameters
    ----------
    cfg : Config
        A run's configuration.
    law : str or None, optional
        The law flown (None: a law given by terms, as the built-in laws). A user's function or controller law
        keeps t_f and the gains in its model, and so does every law when :data:`COMPILED_GAINS_ENV` is set.
    """
    scenario = {"r0": MODEL_R0, "v0": MODEL_V0, "seed": 0, "perturbation": False, "thrust_error": True}
    if not _runtime(law):
        return cfg.with_(scenario=scenario, navigation=Navigation())
    defaults = {cast(str, law.section): law.gains() for law in map(get_law, law_names()) if law.gains is not None}
    return cfg.with_(scenario={**scenario, "t_f": MODEL_T_F}, navigation=Navigation(), **defaults)


def _model(law: str, cfg: Config) -> Config | RuntimeModel:
    """The model the functions of a run of ``law`` under ``cfg`` are built from (:func:`model_config`)."""
    mcfg = model_config(cfg, law)
    return RuntimeModel(mcfg, runtime_fields()) if _runtime(law) else mcfg


_BUILD_LOCK = threading.Lock()  # SX graph construction is not thread-safe (threaded Dask workers)


@law_cache(32)
def _period(law: str, mcfg: Config | RuntimeModel, n_steps: int) -> ca.Function:
    """The period function of one model, named for its library (before compilation).

    A sampled flight's period function (a controller law, or a guidance rate) integrates the plant under the held
    command, an input: its code is the same for every law of the same model (the OTBU laws and lcvx-mpc over a
    map, the four laws at one guidance rate), so it is named ``period_held_<n>`` and they share one library (the
    library's name also hashes the code, so a model whose code differs still gets its own).
    """
    F = period_function(law, mcfg, n_steps)
    shared = sampled(law, mcfg) and os.environ.get(PER_LAW_ENV, "") in ("", "0")
    label = "held" if shared else law.replace("-", "_")
    return ca.Function(f"period_{label}_{n_steps}", F.mx_in(), F.call(F.mx_in()), F.name_in(), F.name_out())


@law_cache(32)
def _model_functions(law: str, mcfg: Config | RuntimeModel, n_steps: int):
    """(period function, compiled or not; thrust function) of one model."""
    Fc, compiled = compile_function(_period(law, mcfg, n_steps))
    return Fc, compiled, thrust_function(law, mcfg)


def compile_models(runs: Iterable[tuple[str, Config]], steps_per_period: int = DEFAULT_STEPS_PER_PERIOD) -> int:
    """Build the campaign integrator's models of ``(law, cfg)`` runs and compile the missing ones side by side.

    One model per law and :func:`model_config` (t_f and the gains are run-time parameters), one C compiler per core
    (:func:`mss_casadi.integrate.compiled.compile_functions`), so that worker processes then load the cached libraries instead
    of compiling the same one each. Continuous guidance only (a sampled flight's updating function is compiled
    where it is first flown; with :data:`COMPILED_GAINS_ENV` set, nothing is compiled here: each gain set's model is
    compiled where it is first flown, as before).

    Parameters
    ----------
    runs : iterable of (str, Config)
        Law names and configurations of the runs to come.
    steps_per_period : int, optional
        RK4 steps per output period, default 20.

    Returns
    -------
    int
        The number of distinct models.
    """
    with _BUILD_LOCK:
        keys = list(dict.fromkeys((law, _model(law, cfg)) for law, cfg in runs))
        if not _runtime(None):
            return len(keys)
        funs = [_period(law, m, steps_per_period) for law, m in keys]
    compile_functions(funs)
    return len(keys)


def integrator_compiled(law: str, cfg: Config, steps_per_period: int | None = None) -> bool:
    """True when the campaign integrator of ``law`` under ``cfg`` runs as compiled C code.

    Parameters
    ----------
    law : str
        A registered law's name.
    cfg : Config
        The run's configuration (its model, :func:`model_config`).
    steps_per_period : int or None, optional
        RK4 steps per output period; None: ``DEFAULT_STEPS_PER_PERIOD`` (20).
    """
    with _BUILD_LOCK:
        return _model_functions(law, _model(law, cfg), steps_per_period or DEFAULT_STEPS_PER_PERIOD)[1]


@law_cache(32)
def _updating_function(law: str, mcfg: Config | RuntimeModel, n_steps: int, updates: int) -> ca.Function:
    """The compiled (or not) :func:`mss_casadi.integrate.stepper.updating_period_function` of one model."""
    G = updating_period_function(law, mcfg, n_steps, updates)
    name = f"updating_{law.replace('-', '_')}_{n_steps}_{updates}"
    return compile_function(ca.Function(name, G.mx_in(), G.call(G.mx_in()), G.name_in(), G.name_out()))[0]


def _batch_function(
    law: str, mcfg: Config | RuntimeModel, n_steps: int, batch: int, periods: int = PERIODS_PER_CALL, updates: int = 0
) -> ca.Function:
    """``periods`` periods of ``batch`` lanes per call (``updates`` > 0: output periods with that many guidance
    updates in each, :func:`_updating_function`)."""
    with _BUILD_LOCK:
        F = _updating_function(law, mcfg, n_steps, updates) if updates else _model_functions(law, mcfg, n_steps)[0]
        return _accumulated(F, periods, batch)


@functools.lru_cache(maxsize=256)
def _accumulated(F: ca.Function, periods: int, batch: int) -> ca.Function:
    """``periods`` chained calls of F (mapaccum) mapped over ``batch`` lanes in CasADi's core, the arithmetic of one
    period at a time; inputs x0 (10 x B), t0, p, L (each x P B, lane-major)."""
    x = ca.MX.sym("x", STATE.size)
    t0, p, L = ca.MX.sym("t0"), ca.MX.sym("p", F.size1_in(2)), ca.MX.sym("L")
    # casadi's stubs type a call of a function of several outputs as one MX (it is a tuple of them)
    G = ca.Function("period_x_first", [x, t0, p, L], F(t0, x, p, L))  # type: ignore[call-overload]
    return G.mapaccum(periods).map(batch, "serial")


# ----------------------------------------------------------------- running
def _layout(cfg: Config | RuntimeModel, steps_per_period: int):
    dt_e, n_int, k = interval_layout(cfg)
    fix = f"must be a positive integer (RK4 steps per output period); e.g. {DEFAULT_STEPS_PER_PERIOD}"
    integer("steps_per_period", steps_per_period, 1, fix)
    return dt_e, n_int, k


@dataclass
class _Lane:
    cfg: Config
    draws: np.ndarray
    amp: float
    x0: np.ndarray
    grid: HoldGrid
    """The flight's hold grid (its own t_f: its own number of thrust-error intervals)."""
    guide: Guide | None = None
    """The flight's guidance computer when it is sampled (a guidance rate or a controller law)."""
    hold: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """The command of its first guidance update (none for continuous guidance)."""
    theta: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Its run-time t_f and gains (:mod:`mss_casadi.laws.runparams`; none when they are compiled in)."""


def _lane(law: str, cfg: Config, mcfg: Config | RuntimeModel, k: int) -> _Lane:
    sc = cfg.scenario
    n_int = interval_layout(cfg)[1]  # the run's own t_f
    # the guidance function of the shared model, compiled once per campaign
    with _BUILD_LOCK:
        guide = flight_guide(law, cfg, n_int, k, model=mcfg)
        if guide is None:
            x0, hold = np.asarray(initial_state(law, cfg, model=mcfg), dtype=float).ravel(), np.zeros(0)
        else:
            x0, hold = guide.initial_state(cfg)
    theta = runtime_arguments(law, cfg, mcfg)
    return _Lane(
        cfg=cfg,
        draws=thrust_error_draws(cfg, n_int),
        amp=sc.perturbation_amplitude if sc.perturbation else 0.0,
        x0=x0,
        grid=guide.grid if guide is not None else hold_grid(cfg, None, n_int, k),
        guide=guide,
        hold=hold,
        theta=theta[0] if theta else np.zeros(0),
    )


def _locate_touchdown(F, xa, param, ta, L_per, first, n_steps, z_td):
    """First touchdown in the period from ``ta`` whose step ``first`` (of ``n_steps``) first reaches ``z_td``:
    (t, x, minima over [ta, t]) or None (:func:`mss_casadi.integrate.events.locate_touchdown` on ``F``)."""

    def run(L):
        return np.asarray(F(ta, xa, param, L)[0], dtype=float).ravel()

    h = L_per / n_steps
    L0 = first * h
    x0 = run(L0) if first else xa
    found = None
    if STATE.altitude(x0) > z_td:
        found = locate_touchdown(lambda L: run(L0 + L), x0, h, z_td, pieces=2)
        found = found and (L0 + found[0], found[1])
    if found is None and first:  # the step grid of a shorter period differs: search the whole period
        found = locate_touchdown(run, xa, L_per, z_td, pieces=n_steps)
    if found is None:
        return None
    L, x = found
    return ta + L, x, np.asarray(F(ta, xa, param, L)[2], dtype=float).ravel()


def _batch_grid(lanes: Sequence[_Lane], mcfg: Config | RuntimeModel) -> tuple[HoldGrid, int, int]:
    """The first lane's hold grid, the periods per call and the guidance updates per output period computed
    inside the compiled call (0: none, or between calls in Python: one guidance period per call). Sampled
    lanes share their grid (:func:`simulate_many` groups them by t_f)."""
    guides = [ln.guide for ln in lanes]
    if guides[0] is None:
        return lanes[0].grid, PERIODS_PER_CALL, 0
    grid = guides[0].grid
    if any(g.grid != grid for g in cast("list[Guide]", guides)):  # a batch's lanes are all sampled
        raise ConfigError(
            "the runs of one batch fly at different guidance rates (a controller's rate_hz); "
            "give the rate in [guidance] rate_hz"
        )
    assert grid.period is not None  # a sampled flight's grid: its guidance period
    if guides[0].controller is None and grid.period <= mcfg.simulation.output_dt * (1 + 1e-9):
        return grid, PERIODS_PER_CALL, grid.segments_per_output or 1  # a CasADi law's updates in the graph
    k = interval_layout(mcfg)[2]
    return grid, grid.update_every * k if grid.per_interval == 1 else 1, 0


@dataclass
class _Flight:
    """What the batch loop keeps of one lane: output rows, stop, path minima."""

    end: int
    status: str
    reason: str
    minima: np.ndarray
    touch: tuple | None = None
    param: np.ndarray | None = None
    """Parameters of the period it stopped in (the touchdown row's)."""


@dataclass(frozen=True)
class _Single:
    """The single-run functions a lane's stop is handled with (:func:`_event`, :func:`_replay`)."""

    F1: ca.Function
    """The period function of one run (``n_steps`` RK4 steps)."""
    thrust: ca.Function
    """The applied thrust ``thrust(t, x, p)``."""
    n_steps: int
    """RK4 steps per period."""
    z_td: float
    """Touchdown altitude [m]."""


@dataclass
class _Batch:
    """The per-lane arrays of a batch in flight, lane j in column j (the last axis; ``draws``: row j)."""

    draws: np.ndarray
    """(n, intervals, 3): the thrust errors, each lane its own number of intervals."""
    amp: np.ndarray
    """(n,): the perturbation amplitudes."""
    hold: np.ndarray
    """(0 or 3, n): the held commands."""
    theta: np.ndarray
    """(0 or n_theta, n): the run-time parameters."""
    nav: np.ndarray | None
    """(n, periods, 6 ku): the navigation errors of the updates inside the calls (None: no such updates)."""
    X: np.ndarray
    """(10, n): the states at the start of the next call."""
    buf: np.ndarray
    """(rows, 10, n): the state of every output row."""
    tbuf: np.ndarray
    """(rows, 3, n): the applied thrust of every output row."""
    pbuf: np.ndarray
    """(rows, len(p), n): the parameters of every output row, laid out by :data:`PARAMS`."""
    flights: list
    """The lanes' :class:`_Flight`."""
    act: np.ndarray
    """Indices of the lanes still flying."""


@dataclass
class _Call:
    """One mapped call of K periods of the m lanes still flying: its outputs (axes: row, lane, period) and inputs."""

    q0: int
    """Index of its first period."""
    X: np.ndarray
    """(10, m, K): the state at each period's end."""
    T: np.ndarray
    """(3, m, K): the applied thrust there."""
    M: np.ndarray
    """(3, m, K): the period's path minima [zmin, cmin, smin]."""
    F: np.ndarray
    """(1, m K): steps before the first touchdown step; with updates in the graph (3, m K): the last command."""
    P: np.ndarray
    """The call's parameters, lane-major (:func:`~mss_casadi.integrate.batchgrid.call_params`)."""
    rowp: np.ndarray
    """(len(p), m K): the parameters of each period's output row."""
    live: np.ndarray
    """(m, K): the periods before the lane's t_f."""
    event: np.ndarray
    """(m, K): the live periods with a non-finite state or a possible touchdown."""


def _start(lanes: Sequence[_Lane], pr: BatchPeriods, ku: int, thrust_fn: ca.Function) -> _Batch:
    """The batch's arrays, row 0 of every lane filled (initial state, its thrust and parameters)."""
    n = len(lanes)
    draws = np.zeros((n, max(ln.draws.shape[0] for ln in lanes), 3))
    for j, ln in enumerate(lanes):
        draws[j, : ln.draws.shape[0]] = ln.draws
    hold, theta = np.stack([ln.hold for ln in lanes], axis=1), np.stack([ln.theta for ln in lanes], axis=1)
    n_rows, n_p = int(pr.n_out.max()) + 1, PARAMS.length(hold.shape[0] > 0, theta.shape[0])
    b = _Batch(
        draws=draws,
        amp=np.array([ln.amp for ln in lanes]),
        hold=hold,
        theta=theta,
        nav=navigation_errors(lanes, pr, ku) if ku else None,
        X=np.stack([ln.x0 for ln in lanes], axis=1),
        buf=np.full((n_rows, STATE.size, n), np.nan),
        tbuf=np.full((n_rows, 3, n), np.nan),
        pbuf=np.full((n_rows, n_p, n), np.nan),
        flights=[
            _Flight(pr.n_out[j], TIMEOUT, f"no touchdown before t_f = {ln.cfg.scenario.t_f} s", np.full(2, np.inf))
            for j, ln in enumerate(lanes)
        ],
        act=np.arange(n),
    )
    b.buf[0] = b.X
    for j, ln in enumerate(lanes):
        b.pbuf[0, :, j] = p0 = PARAMS.pack(ln.draws[0], ln.amp, ln.hold, ln.theta)
        b.tbuf[0, :, j] = np.asarray(thrust_fn(0.0, ln.x0, p0)).ravel()
    return b


def _call(
    law: str,
    mcfg: Config | RuntimeModel,
    b: _Batch,
    lanes: Sequence[_Lane],
    pr: BatchPeriods,
    c: int,
    K: int,
    ku: int,
    one: _Single,
) -> _Call:
    """Call ``c``: the guidance update before it (updates between calls), then its K periods of the flying lanes."""
    act, m, sl = b.act, b.act.size, slice(c * K, (c + 1) * K)
    if c and b.hold.size and not ku:  # guidance update c, from the lanes' states now (one t_f per sampled batch)
        b.hold[:, act] = batch_commands(
            cast("list[Guide]", [lanes[j].guide for j in act]), c, pr.t[act[0], c * K], b.X[:, act]
        )
    P = call_params(pr, sl, act, b.draws, b.amp, cast(np.ndarray, b.nav) if ku else b.hold, b.theta)
    T0, Lm = pr.t[act, sl].reshape(1, -1), pr.L[act, sl].reshape(1, -1)
    Xn, Tn, Mn, Fn = _batch_function(law, mcfg, one.n_steps, m, K, ku)(b.X[:, act], T0, P, Lm)
    Xn, Tn, Mn = (np.asarray(A).reshape(A.shape[0], m, K) for A in (Xn, Tn, Mn))
    Fn = np.asarray(Fn)
    # each row's [e, amp, a_hold, theta]: updates in the graph return the last command for the navigation errors
    rowp = np.vstack([P[PARAMS.plant], Fn, P[PARAMS.theta(P.shape[0], b.theta.shape[0])]]) if ku else P
    live = np.arange(c * K, (c + 1) * K)[None, :] < pr.n_out[act][:, None]
    event = (~np.all(np.isfinite(Xn), axis=0) | (Mn[0] <= one.z_td)) & live
    return _Call(c * K, Xn, Tn, Mn, Fn, P, rowp, live, event)


def _lane_stop(
    b: _Batch, call: _Call, a: int, j: int, lanes: Sequence[_Lane], pr: BatchPeriods, ku: int, one: _Single
) -> int | None:
    """The period of ``call`` in which lane j (its a-th lane) stops (:func:`_replay`, :func:`_event`); None: none."""
    K = call.X.shape[2]
    for kk in np.nonzero(call.event[a])[0]:
        x_prev = (b.X[:, j] if kk == 0 else call.X[:, a, kk - 1]).copy()
        col, q = a * K + kk, int(call.q0 + kk)
        if ku:
            plant = call.P[PARAMS.plant, col]
            done = _replay(
                b.flights[j], cast(Guide, lanes[j].guide), x_prev, q, ku, pr.seg[j], plant, lanes[j].theta, one
            )
        else:
            xq, param = call.X[:, a, kk], call.P[:, col].copy()
            done = _event(b.flights[j], xq, x_prev, q, pr.t[j], pr.L[j], param, call.F[0, col], one)
        if done:
            return int(kk)
    return None


def _keep_rows(b: _Batch, call: _Call, a: int, j: int, n_rows: int) -> None:
    """Lane j's (the call's a-th lane's) first ``n_rows`` output rows of ``call`` and their path minima."""
    K = call.X.shape[2]
    rows, cols = slice(call.q0 + 1, call.q0 + 1 + n_rows), slice(a * K, a * K + n_rows)
    b.buf[rows, :, j], b.tbuf[rows, :, j] = call.X[:, a, :n_rows].T, call.T[:, a, :n_rows].T
    b.pbuf[rows, :, j] = call.rowp[:, cols].T
    if n_rows:
        b.flights[j].minima = np.minimum(b.flights[j].minima, call.M[1:, a, :n_rows].min(axis=1))


def _run_batch(law: str, lanes: Sequence[_Lane], mcfg: Config | RuntimeModel, n_steps: int) -> list[tuple]:
    """Integrate lanes together (module docstring); per lane (t, X, thrust, status, reason, path minima [cmin, smin], P)
    on the output grid."""
    grid, K, ku = _batch_grid(lanes, mcfg)
    if grid.per_interval > 1:
        n_steps = -(-n_steps // grid.segments_per_output)
    with _BUILD_LOCK:
        F1, _, thrust_fn = _model_functions(law, mcfg, n_steps)
    one = _Single(F1, thrust_fn, n_steps, mcfg.simulation.touchdown_altitude)
    pr = batch_periods(lanes, K, ku)
    b = _start(lanes, pr, ku, thrust_fn)
    for c in range(pr.n_calls):
        if b.act.size == 0:
            break
        call = _call(law, mcfg, b, lanes, pr, c, K, ku, one)
        stopped = np.zeros(b.act.size, dtype=bool)
        for a, j in enumerate(b.act):
            kk = _lane_stop(b, call, a, j, lanes, pr, ku, one)
            stopped[a] = kk is not None
            _keep_rows(b, call, a, j, int(call.live[a].sum()) if kk is None else kk)
        b.X[:, b.act] = call.X[:, :, K - 1]
        b.act = b.act[~stopped]
    return _outputs(b.flights, pr.tgrid, pr.keep, b.buf, b.tbuf, b.pbuf)


def _replay(fl: _Flight, guide: Guide, x: np.ndarray, qo: int, ku: int, seg, plant, theta, one: _Single) -> bool:
    """A possible touchdown or a non-finite state in output period ``qo`` of a lane updated in the graph: its
    ``ku`` guidance periods again one at a time (command, period function; the arithmetic of the compiled
    call), each handled by :func:`_event`. True if the flight stops in it. ``plant``: its ``[e, amp]``."""
    t_s, L_s, _ = seg
    for s in range(qo * ku, (qo + 1) * ku):
        param = PARAMS.pack(plant[PARAMS.e], plant[PARAMS.amp], guide.command(s, t_s[s], x), theta)
        xf, _, mn, first = (np.asarray(o, dtype=float).ravel() for o in one.F1(t_s[s], x, param, L_s[s]))
        if (not np.all(np.isfinite(xf)) or mn[0] <= one.z_td) and _event(fl, xf, x, s, t_s, L_s, param, first[0], one):
            fl.end, fl.param = qo, param
            return True
        fl.minima = np.minimum(fl.minima, mn[1:])
        x = xf
    return False


def _outputs(flights: Sequence[_Flight], tgrid, keep, buf, tbuf, pbuf) -> list[tuple]:
    """Per lane (t, X, thrust, status, reason, path minima, P): its rows ``keep[j]`` (the output grid, times
    ``tgrid[j]``) up to its stop."""
    out = []
    for j, fl in enumerate(flights):
        rows = np.nonzero(keep[j][: fl.end + 1])[0]
        t, Xs, Ts, Ps = tgrid[j][rows], buf[rows, :, j], tbuf[rows, :, j], pbuf[rows, :, j]
        if fl.touch is not None:
            t_td, x_td, th = fl.touch
            t, Xs, Ts = np.append(t, t_td), np.vstack([Xs, x_td]), np.vstack([Ts, th])
            assert fl.param is not None  # set with touch (_event)
            Ps = np.vstack([Ps, fl.param])
        out.append((t, Xs, Ts, fl.status, fl.reason, tuple(fl.minima), Ps))
    return out


def _event(fl: _Flight, xq, x_prev, q, t_start, L_per, param, first, one: _Single) -> bool:
    """Handle a non-finite state or a possible touchdown in period ``q`` of one lane; True if it stops."""
    if not np.all(np.isfinite(xq)):
        fl.status = FAILED
        fl.reason = f"integration failed: non-finite state in [{t_start[q]:.3f}, {t_start[q] + L_per[q]:.3f}] s"
        fl.end, fl.param = q, param
        return True
    found = _locate_touchdown(one.F1, x_prev.copy(), param, t_start[q], L_per[q], int(first), one.n_steps, one.z_td)
    if found is None:  # the path dips below the touchdown altitude only between samples of the cubic
        return False
    t_td, x_td, mn = found
    fl.minima = np.minimum(fl.minima, mn[1:])
    fl.touch = (t_td, x_td, np.asarray(one.thrust(t_td, x_td, param)).ravel())
    fl.status, fl.reason, fl.end, fl.param = LANDED, "", q, param
    return True


def simulate_many(
    law: str,
    cfgs: Sequence[Config],
    *,
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
    batch: int = DEFAULT_BATCH,
) -> list[Summary]:
    """Terminal summaries of many runs of ``law``, integrated in batches by the compiled RK4 scheme.

    The configurations may differ in their per-run scenario fields (r0, v0, seed, perturbation, thrust error), their
    final time t_f and their gains (run-time parameters of one compiled model, :func:`model_config`); runs that differ
    in anything else are grouped by model. A run's summary does not depend on the other runs in
    the call. ``wall_time_s`` is the run's share of its batch's wall time.

    Parameters
    ----------
    law : str
        A registered law's name.
    cfgs : sequence of Config
        One configuration per run.
    steps_per_period : int, optional
        RK4 steps per output period (before halving), default 20.
    batch : int, optional
        Runs integrated together in one mapped call (lanes), default 32.

    Returns
    -------
    list of Summary
        One per configuration, in the order of ``cfgs``.

    Raises
    ------
    ConfigError
        An unknown law, an invalid configuration, or ``batch`` or ``steps_per_period`` below 1.
    """
    check_law(law)
    batch = integer("batch", batch, 1, f"must be a positive integer; e.g. {DEFAULT_BATCH}")
    cfgs = [check_config(c) for c in cfgs]
    results: list[Summary | None] = [None] * len(cfgs)
    groups: dict[tuple, list[int]] = {}
    for idx, c in enumerate(cfgs):  # by compiled model; a sampled flight's batch shares its t_f (its update grid)
        groups.setdefault((_model(law, c), c.scenario.t_f if sampled(law, c) else None), []).append(idx)
    for (mcfg, _), idxs in groups.items():
        k = _layout(mcfg, steps_per_period)[2]
        for s in range(0, len(idxs), batch):
            chunk = idxs[s : s + batch]
            wall0 = time.perf_counter()
            lanes = [_lane(law, cfgs[i], mcfg, k) for i in chunk]
            runs = _run_batch(law, lanes, mcfg, steps_per_period)
            share = (time.perf_counter() - wall0) / len(chunk)
            for i, (t, Xs, Ts, st, rs, path, _) in zip(chunk, runs):
                traj = Trajectory.from_states(t, Xs, {"thrust": Ts})
                summary = summarize(law, cfgs[i], traj, st, rs, share, path_clearance=path)
                results[i] = with_controller_stats(summary, lanes[chunk.index(i)].guide)
    return results  # type: ignore[return-value]


def simulate_fast(
    law: str, cfg: Config | None = None, *, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
) -> SimulationResult:
    """One run with the campaign integrator, with the full trajectory and diagnostics (like :func:`simulate`).

    Parameters
    ----------
    law : str
        A registered law's name.
    cfg : Config or None, optional
        The run's configuration; None: the default ``Config()``.
    steps_per_period : int, optional
        RK4 steps per output period (before halving), default 20.

    Returns
    -------
    SimulationResult
    """
    check_law(law)
    cfg = check_config(cfg or Config())
    wall0 = time.perf_counter()
    mcfg = _model(law, cfg)
    ln = _lane(law, cfg, mcfg, _layout(mcfg, steps_per_period)[2])
    ((t, Xs, _, st, rs, path, P),) = _run_batch(law, [ln], mcfg, steps_per_period)
    P = P[:, : PARAMS.theta(P.shape[1], ln.theta.size).start]  # without theta: the p of cfg's own closed loop
    traj = trajectory_from_states(law, cfg, t, Xs, P)
    summary = summarize(law, cfg, traj, st, rs, time.perf_counter() - wall0, path_clearance=path)
    return SimulationResult(summary=with_controller_stats(summary, ln.guide), trajectory=traj, config=cfg)
