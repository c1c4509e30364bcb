"""Monte Carlo campaigns of Sec. 5.3 (Tables 2 and 3, Figs. landingDispersion_0aP and _aP).

A campaign runs the same ``n`` initial states with every law under a_p = 0
("zero") and a_p != 0 ("perturbed"), stores one row per run in SQLite as each
run finishes (:mod:`mss_casadi.store`) and resumes where it stopped.

Initial states (Table 1 of the paper): normal, mean (0, 0, 2500) m and
(0, 0, -80) m/s, spread (2200, 2200, 400) m and (80, 80, 20) m/s, m0 fixed.
The "SD" row is read as standard deviations (``dispersion="sd"``) or as
variances (``dispersion="variance"``: sd = sqrt of each entry), README
deviation 10.

Exclusion rule (documented, never silent): draws are taken one after another
from one generator; a draw is *rejected and redrawn* when

1. ``below_ground``: r_z0 is at or below the touchdown altitude;
2. ``inside_terrain``: r_z0 is at or below the step under the lander
   (:attr:`~mss_casadi.barriers.TerrainModel.clearance` <= 0);
3. ``t_f_min``: the minimum feasible final time of Sec. 5.1,
   :func:`minimum_final_time`, with a_max = T_max / m0, is not below t_f;
4. ``cannot_brake``: the second root of that formula is real, i.e. even full
   upward thrust cannot stop the descent above the landing-site level
   (v_z0^2 >= 2 (a_max - g) r_z0).

State ``i`` is the ``i``-th accepted draw, so the first ``n`` states of a
larger campaign are those of a smaller one. The rejected draws are returned
(and stored) with their reason.

Seeds: from the campaign seed ``S``, :class:`numpy.random.SeedSequence` with
spawn key (0,) drives the initial-state draws, and key (1, i) gives run
``i``'s thrust-error seed; run ``i`` uses the same seed with every law and in
both cases (common random numbers, so law-to-law differences are paired).

Executors (same rows, bit for bit, whichever runs them): ``workers=0``
in-process; ``workers=W`` a local process pool (default: all cores); a Dask
scheduler address runs the same tasks on a ``distributed`` cluster.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import hashlib
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from contextlib import closing, contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterator, Sequence

import casadi as ca
import numpy as np

from .barriers import terrain_model
from .config import Config, config_to_toml
from .errors import ConfigError
from .fastsim import DEFAULT_BATCH, DEFAULT_STEPS_PER_PERIOD, simulate_many
from .guidance import LAWS
from .simulate import Summary, simulate

__all__ = [
    "TABLE1_MEAN",
    "TABLE1_SPREAD",
    "DISPERSIONS",
    "DEFAULT_DISPERSION",
    "CASES",
    "INTEGRATORS",
    "CampaignConfig",
    "InitialState",
    "Rejection",
    "CampaignResult",
    "minimum_final_time",
    "sample_initial_states",
    "run_seed",
    "run_config",
    "run_chunk",
    "plan_tasks",
    "execute",
    "run_tasks",
    "check_workers",
    "default_workers",
    "connect_scheduler",
    "run_campaign",
    "summary_row",
]

#: Table 1: mean of (x, y, z, v_x, v_y, v_z) [m, m/s].
TABLE1_MEAN = (0.0, 0.0, 2500.0, 0.0, 0.0, -80.0)
#: Table 1: the "SD" row of (x, y, z, v_x, v_y, v_z).
TABLE1_SPREAD = (2200.0, 2200.0, 400.0, 80.0, 80.0, 20.0)
#: Readings of Table 1's "SD" row (README, deviation 10).
DISPERSIONS = ("sd", "variance")
#: Default reading, chosen from the evidence of both campaigns (see the README).
DEFAULT_DISPERSION = "sd"
#: Campaign cases: a_p = 0 (Table 2) and a_p != 0 (Table 3).
CASES = ("zero", "perturbed")
#: Integrators: the compiled RK4 campaign integrator or the CVODES reference.
INTEGRATORS = ("fast", "cvodes")
#: Version of the sampling and exclusion rule (part of the campaign id).
SAMPLING_RULE = "sequential-redraw-v1"

_SCHEDULER_TIMEOUT_S = 5.0


def _check_names(kind: str, names: Sequence[str], allowed: Sequence[str]) -> tuple[str, ...]:
    names = tuple(names)
    if not names:
        raise ConfigError(f"no {kind} given; choose one or more of {list(allowed)}")
    for x in names:
        if x not in allowed:
            raise ConfigError(f"unknown {kind[:-1]} {x!r}; choose from {list(allowed)} (comma-separated)")
    if len(set(names)) != len(names):
        raise ConfigError(f"{kind} {list(names)} repeat a name; give each once")
    return names


def _positive_int(name: str, value, example) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ConfigError(f"{name} = {value!r} must be an integer >= 1; e.g. {example}")
    return int(value)


#: Scenario fields set per run (excluded from the campaign id).
_PER_RUN_FIELDS = ("r0", "v0", "seed", "perturbation")


def _model_toml(cfg: Config) -> str:
    """TOML of ``cfg`` without the per-run scenario fields."""
    lines = [ln for ln in config_to_toml(cfg).splitlines() if ln.split(" = ")[0] not in _PER_RUN_FIELDS]
    return "\n".join(lines)


@dataclass(frozen=True)
class CampaignConfig:
    """One Monte Carlo campaign. ``n``, ``laws`` and ``cases`` select runs; the rest defines them."""

    n: int = 300
    """Number of initial states (>= 1)."""
    seed: int = 0
    """Campaign seed (initial states and every run's thrust-error seed)."""
    laws: tuple[str, ...] = LAWS
    """Guidance laws to run."""
    cases: tuple[str, ...] = CASES
    """"zero" (a_p = 0) and/or "perturbed" (a_p != 0)."""
    dispersion: str = DEFAULT_DISPERSION
    """Reading of Table 1's "SD" row: "sd" or "variance" (README, deviation 10)."""
    integrator: str = "fast"
    """"fast" (compiled RK4, :mod:`mss_casadi.fastsim`) or "cvodes" (:func:`mss_casadi.simulate.simulate`)."""
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
    """RK4 steps per output period of the fast integrator."""
    base: Config = field(default_factory=Config)
    """Model and scenario settings; r0, v0, seed and perturbation are set per run."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "n", _positive_int("n", self.n, 300))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError(f"seed = {self.seed!r} must be a non-negative integer")
        object.__setattr__(self, "seed", int(self.seed))
        laws = (self.laws,) if isinstance(self.laws, str) else self.laws
        cases = (self.cases,) if isinstance(self.cases, str) else self.cases
        object.__setattr__(self, "laws", _check_names("laws", laws, LAWS))
        object.__setattr__(self, "cases", _check_names("cases", cases, CASES))
        if self.dispersion not in DISPERSIONS:
            raise ConfigError(f"dispersion = {self.dispersion!r} is unknown; choose one of {list(DISPERSIONS)}")
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"integrator = {self.integrator!r} is unknown; choose one of {list(INTEGRATORS)}")
        object.__setattr__(
            self, "steps_per_period", _positive_int("steps_per_period", self.steps_per_period, DEFAULT_STEPS_PER_PERIOD)
        )
        if not isinstance(self.base, Config):
            raise ConfigError(f"base = {self.base!r} must be a mss_casadi.config.Config")

    @property
    def spread(self) -> tuple[float, ...]:
        """Standard deviations of (x, y, z, v_x, v_y, v_z) under the chosen reading."""
        if self.dispersion == "sd":
            return TABLE1_SPREAD
        return tuple(math.sqrt(s) for s in TABLE1_SPREAD)

    def identity(self) -> dict:
        """Everything that changes a run's result (``n``, ``laws`` and ``cases`` only select runs)."""
        return {
            "seed": self.seed,
            "dispersion": self.dispersion,
            "mean": list(TABLE1_MEAN),
            "spread": list(self.spread),
            "sampling": SAMPLING_RULE,
            "integrator": self.integrator,
            "steps_per_period": self.steps_per_period if self.integrator == "fast" else None,
            "config": _model_toml(self.base),
        }

    @property
    def campaign_id(self) -> str:
        """Hash of :meth:`identity`: rows of one campaign id are interchangeable."""
        text = json.dumps(self.identity(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def with_(self, **changes) -> "CampaignConfig":
        return replace(self, **changes)


@dataclass(frozen=True)
class InitialState:
    index: int
    r0: tuple[float, float, float]
    v0: tuple[float, float, float]
    draw: int
    """Number of the raw draw this state came from (draws before it may have been rejected)."""


@dataclass(frozen=True)
class Rejection:
    draw: int
    r0: tuple[float, float, float]
    v0: tuple[float, float, float]
    reason: str


def minimum_final_time(r_z0, v_z0, a_max, g):
    """Minimum feasible final time t_f,min of Sec. 5.1 (after Zhang et al. 2017) and its discriminant.

    t_f,min = max{ -v_z0 / (a_max - g), (-v_z0 + sqrt(v_z0^2 - 2 (a_max - g) r_z0)) / (a_max - g) };
    the second candidate exists only when the discriminant is >= 0 (then full
    thrust cannot stop the descent above r_z = 0). Returns (t_f,min, discriminant).
    """
    b = a_max - g
    disc = v_z0 * v_z0 - 2.0 * b * r_z0
    first = -v_z0 / b
    second = ca.if_else(disc >= 0, (-v_z0 + ca.sqrt(ca.fmax(disc, 0.0))) / b, -ca.inf)
    return ca.fmax(first, second), disc


@functools.lru_cache(maxsize=1)
def _tf_min_function() -> ca.Function:
    r, v, a, g = (ca.SX.sym(s) for s in ("r_z0", "v_z0", "a_max", "g"))
    t, d = minimum_final_time(r, v, a, g)
    return ca.Function("t_f_min", [r, v, a, g], [t, d], ["r_z0", "v_z0", "a_max", "g"], ["t_f_min", "disc"])


def _rejection_reason(cfg: Config, r0: np.ndarray, v0: np.ndarray) -> str:
    if r0[2] <= cfg.simulation.touchdown_altitude:
        return "below_ground"
    tm = terrain_model(cfg.terrain, cfg.barrier)
    if float(tm.clearance(ca.DM(r0))) <= 0:
        return "inside_terrain"
    a_max = cfg.vehicle.t_max / cfg.vehicle.m0
    t_min, disc = (float(x) for x in _tf_min_function()(r0[2], v0[2], a_max, cfg.planet.g))
    if a_max <= cfg.planet.g or t_min >= cfg.scenario.t_f:
        return "t_f_min"
    if disc >= 0:
        return "cannot_brake"
    return ""


def sample_initial_states(ccfg: CampaignConfig, n: int | None = None) -> tuple[list[InitialState], list[Rejection]]:
    """The first ``n`` (default ``ccfg.n``) accepted initial states and the draws rejected on the way."""
    n = ccfg.n if n is None else _positive_int("n", n, 300)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(ccfg.seed, spawn_key=(0,))))
    mean = np.array(TABLE1_MEAN)
    spread = np.array(ccfg.spread)
    states: list[InitialState] = []
    rejected: list[Rejection] = []
    draw = 0
    while len(states) < n:
        if draw > 100 * n + 1000:
            raise ConfigError(
                f"only {len(states)} of {n} initial states passed the exclusion rule in {draw} draws; "
                f"check the terrain, t_f and thrust settings"
            )
        x = mean + spread * rng.standard_normal(6)
        r0, v0 = tuple(float(a) for a in x[:3]), tuple(float(a) for a in x[3:])
        why = _rejection_reason(ccfg.base, x[:3], x[3:])
        if why:
            rejected.append(Rejection(draw, r0, v0, why))
        else:
            states.append(InitialState(len(states), r0, v0, draw))  # type: ignore[arg-type]
        draw += 1
    return states, rejected


def run_seed(campaign_seed: int, index: int) -> int:
    """Thrust-error seed of run ``index`` (the same for every law and case)."""
    state = np.random.SeedSequence(campaign_seed, spawn_key=(1, index)).generate_state(1, np.uint64)[0]
    return int(state >> np.uint64(1))  # 63 bits: fits SQLite's signed integers


def run_config(ccfg: CampaignConfig, state: InitialState, case: str) -> Config:
    """Configuration of one run: the campaign's base with this state, case and seed."""
    return ccfg.base.with_(
        scenario={
            "r0": state.r0,
            "v0": state.v0,
            "seed": run_seed(ccfg.seed, state.index),
            "perturbation": case == "perturbed",
        }
    )


# ------------------------------------------------------------------ rows
_NAN = float("nan")


def _run_key(ccfg: CampaignConfig, law: str, case: str, state: InitialState) -> dict:
    """The columns that name a run: campaign, law, case, index, seed and initial state."""
    return {
        "campaign_id": ccfg.campaign_id,
        "law": law,
        "case": case,
        "idx": state.index,
        "seed": run_seed(ccfg.seed, state.index),
        "r0": list(state.r0),
        "v0": list(state.v0),
    }


def summary_row(ccfg: CampaignConfig, law: str, case: str, state: InitialState, s: Summary) -> dict:
    """One store row from a run's terminal summary."""
    return {
        **_run_key(ccfg, law, case, state),
        "status": s.status,
        "reason": s.reason,
        "fuel_used_kg": s.fuel_used_kg,
        "touchdown_time_s": s.touchdown_time_s,
        "final_position_m": list(s.final_position_m),
        "final_velocity_mps": list(s.final_velocity_mps),
        "miss_distance_m": s.miss_distance_m,
        "horizontal_miss_m": s.horizontal_miss_m,
        "min_terrain_clearance_m": s.min_terrain_clearance_m,
        "min_step_clearance_m": s.min_step_clearance_m,
        "terrain_violated": bool(s.terrain_violated),
        "peak_thrust_n": s.peak_thrust_n,
        "wall_time_s": s.wall_time_s,
    }


#: Result columns that a failed run has as NaN, in row order (the final state is a 3-vector).
_RESULT_KEYS = ("fuel_used_kg", "touchdown_time_s", "final_position_m", "final_velocity_mps", "miss_distance_m",
                "horizontal_miss_m", "min_terrain_clearance_m", "min_step_clearance_m")  # fmt: skip


def _failed_row(ccfg: CampaignConfig, law: str, case: str, state: InitialState, reason: str, wall: float) -> dict:
    """The row of a run that raised: its reason, NaN results, no terrain hit."""
    nan = {k: [_NAN] * 3 if k.startswith("final_") else _NAN for k in _RESULT_KEYS}
    return {
        **_run_key(ccfg, law, case, state),
        "status": "failed",
        "reason": reason,
        **nan,
        "terrain_violated": False,
        "peak_thrust_n": _NAN,
        "wall_time_s": wall,
    }


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:500]


class _Interrupt:
    """Ctrl-C during a campaign: finish the task at hand, store it, then stop (a second Ctrl-C stops at once).

    CasADi polls Python's signal handlers during evaluation and turns a
    KeyboardInterrupt raised there into an ordinary error; a deferred
    handler keeps an interrupt from being recorded as a failed run.
    """

    requested = False

    @classmethod
    def handler(cls, signum, frame):
        if cls.requested:
            raise KeyboardInterrupt
        cls.requested = True


def _raise_if_interrupted() -> None:
    if _Interrupt.requested:
        raise KeyboardInterrupt


@contextmanager
def _deferred_interrupts():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _Interrupt.requested = False
    old = signal.signal(signal.SIGINT, _Interrupt.handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        _Interrupt.requested = False


def _ignore_interrupts() -> None:
    """Pool worker initializer: Ctrl-C is the parent's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclass(frozen=True)
class Task:
    """One unit of work: some initial states of one law and case."""

    ccfg: CampaignConfig
    law: str
    case: str
    states: tuple[InitialState, ...]


def run_chunk(task: Task) -> list[dict]:
    """Run a task (in any process) and return its rows; a run that raises is a failed row with the reason."""
    ccfg, law, case = task.ccfg, task.law, task.case
    cfgs = [run_config(ccfg, st, case) for st in task.states]
    if ccfg.integrator == "fast":
        try:
            summaries = simulate_many(law, cfgs, steps_per_period=ccfg.steps_per_period, batch=len(cfgs))
            return [summary_row(ccfg, law, case, st, s) for st, s in zip(task.states, summaries)]
        except Exception:  # isolate the failing run: a run's result does not depend on its batch
            _raise_if_interrupted()
            if len(cfgs) == 1:
                raise
            return [row for st in task.states for row in _run_task_safely(Task(ccfg, law, case, (st,)))]
    rows = []
    for st, c in zip(task.states, cfgs):
        t0 = time.perf_counter()
        try:
            rows.append(summary_row(ccfg, law, case, st, simulate(law, c).summary))
        except Exception as exc:  # recorded, the campaign goes on
            _raise_if_interrupted()
            rows.append(_failed_row(ccfg, law, case, st, _error_text(exc), time.perf_counter() - t0))
    return rows


def _run_task_safely(task: Task) -> list[dict]:
    t0 = time.perf_counter()
    try:
        return run_chunk(task)
    except Exception as exc:
        _raise_if_interrupted()
        wall = (time.perf_counter() - t0) / max(1, len(task.states))
        return [_failed_row(task.ccfg, task.law, task.case, st, _error_text(exc), wall) for st in task.states]


def plan_tasks(
    ccfg: CampaignConfig, states: Sequence[InitialState], done: set[tuple[str, str, int]], chunk: int
) -> list[Task]:
    """Tasks for the runs not in ``done`` ((law, case, index) triples), ``chunk`` states each."""
    tasks = []
    for case in ccfg.cases:
        for law in ccfg.laws:
            todo = [st for st in states if (law, case, st.index) not in done]
            for s in range(0, len(todo), chunk):
                tasks.append(Task(ccfg, law, case, tuple(todo[s : s + chunk])))
    return tasks


# -------------------------------------------------------------- executors
def _serial(tasks: Sequence, run: Callable) -> Iterator:
    for t in tasks:
        yield run(t)


def _pool(tasks: Sequence, workers: int, run: Callable) -> Iterator:
    ctx = multiprocessing.get_context("spawn")
    pending = dict(enumerate(tasks))
    breaks = 0
    while pending:
        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_interrupts)
        futs = {ex.submit(run, t): i for i, t in pending.items()}
        broken = False
        try:
            for fut in cf.as_completed(futs):
                try:
                    result = fut.result()
                except cf.process.BrokenProcessPool:
                    broken = True
                    continue
                del pending[futs[fut]]
                yield result
        except BaseException:
            procs = list((getattr(ex, "_processes", None) or {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in procs:  # don't leave workers finishing abandoned tasks
                proc.terminate()
            raise
        ex.shutdown(wait=True, cancel_futures=True)
        if broken:
            breaks += 1
            if breaks >= 3:
                raise RuntimeError(
                    f"worker processes died {breaks} times; finished runs are stored, {len(pending)} tasks remain: "
                    f"run the same command again to resume"
                )


def connect_scheduler(address: str, timeout: float = _SCHEDULER_TIMEOUT_S):
    """A ``distributed.Client`` for ``address``, or a ConfigError within ``timeout`` seconds."""
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            "--scheduler needs Dask: install the optional extra (pip install 'mss-casadi[dask]') or drop --scheduler"
        ) from None
    try:
        return distributed.Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s ({type(exc).__name__}: {exc}); "
            f"start one (dask scheduler) and give its address, e.g. tcp://127.0.0.1:8786, or drop --scheduler"
        ) from None


def _dask(tasks: Sequence[Task], client) -> Iterator[list[dict]]:
    import distributed

    futs = {client.submit(_run_task_safely, t, pure=False): t for t in tasks}
    try:
        for fut in distributed.as_completed(list(futs), loop=client.loop):
            try:
                rows = fut.result()
            except Exception as exc:  # e.g. KilledWorker after Dask's own retries: record, go on
                t = futs[fut]
                rows = [_failed_row(t.ccfg, t.law, t.case, st, "dask: " + _error_text(exc), _NAN) for st in t.states]
            yield rows
    finally:
        for f in futs:
            f.cancel()


def default_workers() -> int:
    return os.cpu_count() or 1


def check_workers(workers) -> int:
    """``workers`` (None: all cores) checked: 0 runs in this process, W >= 1 a pool of W processes."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise ConfigError(f"workers = {workers!r} must be 0 (in this process) or a positive number of processes")
    return default_workers() if workers is None else workers


def execute(tasks: Sequence, *, workers: int | None = None, client=None, run: Callable | None = None) -> Iterator:
    """Run ``tasks`` and yield each one's result as it finishes (in completion order).

    ``run`` (a picklable module-level function of one task) defaults to the
    campaign's runner: a :class:`Task` gives its rows, a run that raises gives
    a failed row with the reason. ``workers``: 0 runs in this process, W >= 1
    a spawn pool of up to W processes that ignore Ctrl-C (default all cores; a
    single task runs in this process); ``client``: a ``distributed.Client``
    (campaign tasks only; a task Dask loses gives failed rows).

    Ctrl-C while the results are read finishes the task at hand: its result is
    yielded and the next request for a result raises KeyboardInterrupt (a
    second Ctrl-C raises at once), so a caller that stores each result before
    asking for the next loses no finished task. Close the iterator (or
    exhaust it) to stop the pool or cancel the Dask futures at once.
    """
    workers = check_workers(workers)
    if client is not None:
        if run is not None:
            raise ValueError("a Dask client runs campaign tasks only; leave run=None")
        stream = _dask(tasks, client)
    elif workers == 0 or len(tasks) <= 1:
        stream = _serial(tasks, run or _run_task_safely)
    else:
        stream = _pool(tasks, min(workers, len(tasks)), run or _run_task_safely)
    return _until_interrupted(stream)


def _until_interrupted(stream: Iterator) -> Iterator:
    try:
        with _deferred_interrupts():
            for result in stream:
                yield result
                _raise_if_interrupted()
    finally:
        stream.close()


def _failed_runs(rows: Sequence[dict]) -> int:
    return sum(r["status"] == "failed" for r in rows)


def run_tasks(
    tasks: Sequence,
    store: Callable[[list], None],
    *,
    workers: int | None = None,
    client=None,
    run: Callable | None = None,
    total: int | None = None,
    desc: str = "montecarlo",
    unit: str = "run",
    failures: Callable[[list], int] | None = _failed_runs,
    progress: bool = True,
    **postfix,
) -> int:
    """:func:`execute` ``tasks``, hand each result to ``store`` as it arrives, under one progress bar.

    The bar (stderr) advances by ``len(result)`` per task towards ``total``
    (default: the number of states of the campaign tasks) and shows the
    failures counted by ``failures(result)`` (default: rows with status
    "failed"; None: not shown) beside the ``postfix`` fields. Returns the
    number of failures.
    """
    from tqdm import tqdm

    if total is None:
        total = sum(len(t.states) for t in tasks)
    failed = 0

    def shown() -> dict:
        return {**postfix, "failures": failed} if failures is not None else postfix

    with closing(execute(tasks, workers=workers, client=client, run=run)) as stream, tqdm(
        total=total, desc=desc, unit=unit, file=sys.stderr, disable=not progress
    ) as bar:
        if shown():
            bar.set_postfix(**shown())
        for result in stream:
            store(result)
            if failures is not None:
                failed += failures(result)
            bar.update(len(result))
            if shown():
                bar.set_postfix(**shown())
    return failed


# --------------------------------------------------------------- campaign
@dataclass
class CampaignResult:
    config: CampaignConfig
    states: list[InitialState]
    rejected: list[Rejection]
    rows: list[dict]
    """All stored rows of the campaign's selection (laws x cases x first n states), sorted."""
    executed: int
    """Runs computed by this call (the others were already stored)."""
    wall_time_s: float
    store_path: Path | None = None


def run_campaign(
    ccfg: CampaignConfig,
    store_path: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: bool = True,
    scheduler_timeout: float = _SCHEDULER_TIMEOUT_S,
) -> CampaignResult:
    """Run (or resume) a campaign; rows go to ``store_path`` as each task finishes.

    ``workers``: 0 runs in this process, W >= 1 a pool of W processes (default
    all cores); ``scheduler``: a Dask scheduler address (then ``workers`` is
    ignored). ``store_path`` None keeps the rows in memory only.
    """
    from .store import RunStore  # store imports campaign for CampaignConfig

    workers = check_workers(workers)
    default_chunk = DEFAULT_BATCH if ccfg.integrator == "fast" else 4
    chunk = default_chunk if chunk is None else _positive_int("chunk", chunk, default_chunk)
    wall0 = time.perf_counter()
    states, rejected = sample_initial_states(ccfg)
    client = connect_scheduler(scheduler, scheduler_timeout) if scheduler else None
    store = RunStore(store_path, ccfg)
    try:
        store.record_rejections(rejected)
        tasks = plan_tasks(ccfg, states, store.done_keys(), chunk)
        run_tasks(tasks, store.add_rows, workers=workers, client=client, desc="montecarlo", progress=progress)
        rows = store.rows(laws=ccfg.laws, cases=ccfg.cases, n=ccfg.n)
    finally:
        store.close()
        if client is not None:
            client.close()
    return CampaignResult(
        config=ccfg,
        states=states,
        rejected=rejected,
        rows=rows,
        executed=sum(len(t.states) for t in tasks),
        wall_time_s=time.perf_counter() - wall0,
        store_path=Path(store_path) if store_path else None,
    )

