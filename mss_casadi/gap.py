"""Fuel-optimality gap of the guidance laws against the lossless-convexification reference.

For the nominal state and every Monte Carlo state (:mod:`mss_casadi.campaign`)
the study computes two references with :class:`~mss_casadi.lcvx.LCVXProblem`:

* ``fixed``: the fuel optimum at the scenario's final time t_f (100 s), the
  time the laws' t_go = t_f - t aims at;
* ``free``: the fuel optimum over the final time (golden section from the
  minimum feasible t_f), the least fuel with which the lander can reach the
  target at rest at all;

and each law's gaps ``gap_tf = fuel / fuel_fixed - 1`` and
``gap_opt = fuel / fuel_free - 1`` per campaign case (a_p = 0 "zero",
a_p != 0 "perturbed").

What is compared
----------------
The laws fly the **closed loop** of the campaign: thruster lag, the +-5 %
per-axis thrust error (applied after the T_max clip, so the delivered thrust
may exceed T_max by up to 5 %) and, in the "perturbed" case, the atmospheric
perturbation. The reference is the **open-loop optimum of the nominal model**
(point mass, exact thrust, no lag, no perturbation, thrust in [0, T_max]),
discretised with N zero-order-hold intervals and with the terrain imposed on
the whole path (every interval's arc inside a convex piece of the terrain's
complement, :mod:`mss_casadi.lcvx`). The gap is therefore the price of feedback guidance under the
campaign's errors, not only of the law's shape.

A law can legitimately use less fuel than ``fuel_fixed`` when it touches down
before t_f (the fixed-t_f reference must still fly to t_f, and fuel grows
with t_f beyond the optimal t_f) or when it does not reach the target at rest
(OGL can fly into the terrain and stop the run early; every law touches down
with a small residual speed). The precise statement "the reference never uses
more fuel than a law" is: for a run that lands at the target at time t_td,
``fuel >= reference(t_f = t_td) >= fuel_free``, up to the reference's
discretisation error and the law's thrust error (tests/test_gap.py checks it
over several states). ``gap_opt`` compares with a lower bound valid for any
touchdown time; ``gap_tf`` with the problem the laws are tuned for. Each row
keeps the touchdown time, the miss distance and the terrain flag so that
these cases can be told apart; the table counts them.

Terrain
-------
``terrain="exact"`` (default) gives the terrain-avoiding optimum cheaply: the
terrain-free problem is solved first; when its path clears the stepped
terrain by the exact variant's own criterion (every interval's Bezier control
points inside one piece of a descending piece sequence,
:meth:`~mss_casadi.lcvx.LCVXProblem.interval_switches`) it is feasible for the
exact variant and so also its optimum (a relaxation whose optimum is feasible
for the restricted problem solves it), otherwise the exact variant (ordered
convex pieces with searched entry intervals) is solved. Each
reference records whether the terrain was active. ``terrain="none"`` keeps the
terrain-free optimum, a lower bound for every terrain variant.

Storage and resumption
----------------------
Law runs are read from the campaign store (:class:`~mss_casadi.store.RunStore`)
and the missing ones are run by :func:`~mss_casadi.campaign.run_campaign`, the
campaign's own runner, into the same store, so the gap study and the Monte
Carlo tables use the same runs. References go to the table
``gap_references`` of the same SQLite file, one row per (settings, state,
kind), written as each task finishes; an interrupted study resumes. The
nominal state's runs use :func:`~mss_casadi.simulate.simulate` (CVODES, the
scenario's seed) like the nominal and comparison studies.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import sqlite3
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .barriers import terrain_height
from .campaign import CampaignConfig, InitialState, check_workers, run_campaign, run_tasks
from .config import Config
from .errors import ConfigError
from .lcvx import LCVXProblem, LCVXResult
from .simulate import SimulationResult, simulate

__all__ = [
    "REFERENCE_TERRAIN",
    "REFERENCE_KINDS",
    "NOMINAL_INDEX",
    "TRAJECTORY_LAWS",
    "GapConfig",
    "ReferenceCache",
    "GapStudy",
    "reference_problem",
    "state_references",
    "run_references",
    "nominal_runs",
    "gap_row",
    "gap_table",
    "table_markdown",
    "table_csv",
    "rows_csv",
    "write_tables",
    "run_gap_study",
]

#: Terrain handling of the reference (module docstring).
REFERENCE_TERRAIN = ("exact", "none")
#: The two references of every state.
REFERENCE_KINDS = ("fixed", "free")
#: Index of the nominal state in the gap rows (Monte Carlo states are 0 ... n - 1).
NOMINAL_INDEX = -1
#: Laws drawn over the nominal optimal trajectory.
TRAJECTORY_LAWS = ("mss-otalg", "aug-osg", "otalg")
#: Tolerance of the control-point test of the terrain-free optimum against the terrain pieces [m].
_CLEARANCE_TOL = 1e-3
#: Width of the final t_f interval of the exact-terrain free-t_f search [s] (fuel is flat at the optimum).
_EXACT_TF_TOL = 1.0  # +-0.5 s moves the fuel by ~0.01 kg (curvature ~0.06 kg/s^2 at the optimum)
#: Touchdown this long before t_f counts as "early" in the table [s].
EARLY_TOUCHDOWN_S = 1.0
#: Version of the reference computation (part of every cache key).
_REFERENCE_RULE = "lcvx-gap-v4"  # v3: terrain on the whole path (interval control points); v4: t_f tol 1 s


@dataclass(frozen=True)
class GapConfig:
    """One gap study: a campaign (states, laws, cases, model) and the reference's settings."""

    campaign: CampaignConfig = field(default_factory=CampaignConfig)
    """States, laws, cases and the model; ``campaign.n`` Monte Carlo states."""
    n_nodes: int = 100
    """Intervals of the reference's discretisation."""
    solver: str = "CLARABEL"
    """cvxpy solver of the reference."""
    terrain: str = "exact"
    """"exact" (terrain-avoiding optimum) or "none" (terrain-free lower bound)."""
    include_nominal: bool = True
    """Also study the nominal state (scenario r0, v0)."""

    def __post_init__(self) -> None:
        if not isinstance(self.campaign, CampaignConfig):
            raise ConfigError(f"campaign = {self.campaign!r} must be a mss_casadi.campaign.CampaignConfig")
        if isinstance(self.n_nodes, bool) or not isinstance(self.n_nodes, (int, np.integer)) or self.n_nodes < 2:
            raise ConfigError(f"n_nodes = {self.n_nodes!r} must be an integer >= 2; e.g. 100")
        object.__setattr__(self, "n_nodes", int(self.n_nodes))
        if self.terrain not in REFERENCE_TERRAIN:
            raise ConfigError(f"terrain = {self.terrain!r} is unknown; choose one of {list(REFERENCE_TERRAIN)}")
        if not isinstance(self.solver, str) or not self.solver:
            raise ConfigError(f"solver = {self.solver!r} must be a cvxpy solver name, e.g. CLARABEL")
        object.__setattr__(self, "solver", self.solver.upper())

    @property
    def base(self) -> Config:
        return self.campaign.base

    @property
    def tf(self) -> float:
        """The laws' final time (scenario t_f) [s]."""
        return self.base.scenario.t_f

    def reference_settings(self) -> dict:
        """Everything that changes a reference (JSON-able): vehicle, planet, terrain, grid, solver, t_f."""
        b = self.base
        return {
            "rule": _REFERENCE_RULE,
            "vehicle": dataclasses.asdict(b.vehicle),
            "planet": dataclasses.asdict(b.planet),
            "terrain": dataclasses.asdict(b.terrain),
            "terrain_mode": self.terrain,
            "n_nodes": self.n_nodes,
            "solver": self.solver,
            "tf": b.scenario.t_f,
        }

    def with_(self, **changes) -> "GapConfig":
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------- references
_PROBLEMS: dict[tuple, LCVXProblem] = {}


def reference_problem(gcfg: GapConfig, terrain_mode: str = "none") -> LCVXProblem:
    """The compiled reference problem of ``gcfg`` (cached per process, so re-solves reuse it)."""
    key = (json.dumps(gcfg.reference_settings(), sort_keys=True), terrain_mode)
    prob = _PROBLEMS.get(key)
    if prob is None:
        b = gcfg.base
        prob = LCVXProblem(b.vehicle, b.planet, n_nodes=gcfg.n_nodes, terrain_mode=terrain_mode,
                           terrain=b.terrain, solver=gcfg.solver)
        _PROBLEMS[key] = prob
    return prob


def _node_clearance(res: LCVXResult, gcfg: GapConfig) -> float:
    qn = np.max(np.abs(res.r[:, :2]), axis=1)
    return float(np.min(res.r[:, 2] - terrain_height(qn, gcfg.base.terrain)))


def _payload(res: LCVXResult, terrain_active: bool, clearance: float) -> dict:
    full = res.to_dict()
    d = {k: full[k] for k in ("status", "reason", "fuel_used_kg", "tf_s", "max_thrust_n", "lossless_gap",
                                       "iterations", "converged", "dynamics_residual", "thrust_bound_violation",
                                       "solve_time_s", "terrain_mode")}
    d["terrain_active"] = bool(terrain_active)
    d["node_clearance_m"] = clearance if math.isfinite(clearance) else None
    d["path_clearance_m"] = full.get("min_path_clearance_m")  # exact variant: nodes and points between them
    if res.tf_search:
        d["tf_min_s"] = res.tf_search.get("tf_min_s")
    return d


def _solve(gcfg: GapConfig, kind: str, r0, v0, m0, *, verify: bool) -> tuple[LCVXResult, bool, float]:
    """One reference (terrain handling of the module docstring): (result, terrain active, node clearance)."""
    def once(mode):
        prob = reference_problem(gcfg, mode)
        if kind == "fixed":
            return prob.solve(r0, v0, m0, gcfg.tf, verify=verify)
        return prob.solve_free_tf(r0, v0, m0, verify=verify)

    res = once("none")
    clearance = _node_clearance(res, gcfg) if res.ok else math.nan
    if gcfg.terrain == "exact" and res.ok and reference_problem(gcfg, "exact").interval_switches(
            res.r, res.v, res.tf_s, tol=_CLEARANCE_TOL) is None:
        if kind == "free":
            # The terrain-free minimum t_f is a lower bound of the terrain one: search the exact
            # variant on the terrain-free bracket (skipping its costly feasibility bisection),
            # and fall back to the full search if the optimum sits at the bracket's top.
            prob = reference_problem(gcfg, "exact")
            lo, hi = res.tf_search["tf_min_s"], res.tf_search["bracket"][1]
            ex = prob.solve_free_tf(r0, v0, m0, bracket=(lo, hi), tol=_EXACT_TF_TOL, verify=verify)
            if not ex.ok or ex.tf_s > hi - 2 * _EXACT_TF_TOL:
                ex = once("exact")
        else:
            ex = once("exact")
        return ex, True, (_node_clearance(ex, gcfg) if ex.ok else math.nan)
    return res, False, clearance


def state_references(gcfg: GapConfig, r0, v0, m0=None, *, arrays: bool = False,
                     kinds: Sequence[str] = REFERENCE_KINDS) -> dict:
    """The ``fixed`` and ``free`` references (or those of ``kinds``) of one state: ``{kind: payload}``.

    ``arrays=True`` adds the :class:`~mss_casadi.lcvx.LCVXResult` under ``"result"``
    (trajectories, for plotting).
    """
    m0 = gcfg.base.vehicle.m0 if m0 is None else m0
    out = {}
    for kind in kinds:
        if kind not in REFERENCE_KINDS:
            raise ConfigError(f"reference kind {kind!r} is unknown; choose from {list(REFERENCE_KINDS)}")
        res, active, clearance = _solve(gcfg, kind, r0, v0, m0, verify=True)
        out[kind] = _payload(res, active, clearance)
        if arrays:
            out[kind]["result"] = res
    return out


def _state_key(gcfg_settings: str, r0, v0, m0) -> str:
    text = json.dumps({"settings": gcfg_settings, "r0": [float(x) for x in r0], "v0": [float(x) for x in v0],
                       "m0": float(m0)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


class ReferenceCache:
    """References by state key in the table ``gap_references`` of a SQLite file (None: in memory).

    The campaign's store file can hold it: the runs table is not touched.
    """

    def __init__(self, path: str | Path | None):
        self.path = Path(path) if path else None
        if self.path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f"cannot create the folder of {str(self.path)!r}: {exc.strerror}; choose another --store") from None
        target = str(self.path) if self.path else ":memory:"
        try:
            self.db = sqlite3.connect(target, timeout=30.0)
            self.db.execute("PRAGMA journal_mode=WAL")
            with self.db:
                self.db.execute("CREATE TABLE IF NOT EXISTS gap_references (key TEXT PRIMARY KEY, "
                                "r0 TEXT NOT NULL, v0 TEXT NOT NULL, m0 REAL NOT NULL, payload TEXT NOT NULL)")
        except sqlite3.DatabaseError as exc:
            raise ConfigError(f"{target!r} is not a usable SQLite database ({exc}); give another --store path") from None

    def get_many(self, keys: Sequence[str]) -> dict[str, dict]:
        out = {}
        for k in keys:
            rec = self.db.execute("SELECT payload FROM gap_references WHERE key = ?", (k,)).fetchone()
            if rec is not None:
                out[k] = json.loads(rec[0])
        return out

    def put_many(self, items: Sequence[tuple[str, list, list, float, dict]]) -> None:
        with self.db:
            self.db.executemany("INSERT OR REPLACE INTO gap_references VALUES (?, ?, ?, ?, ?)",
                                [(k, json.dumps(list(r0)), json.dumps(list(v0)), float(m0), json.dumps(p))
                                 for k, r0, v0, m0, p in items])

    def count(self) -> int:
        return int(self.db.execute("SELECT COUNT(*) FROM gap_references").fetchone()[0])

    def close(self) -> None:
        self.db.close()


def _reference_task(gcfg: GapConfig, states: Sequence[tuple[str, tuple, tuple, float]]) -> list[tuple]:
    """References of some states (in any process); a state that raises gets an error payload."""
    out = []
    for key, r0, v0, m0 in states:
        try:
            refs = state_references(gcfg, r0, v0, m0)
        except Exception as exc:  # recorded, the study goes on
            text = f"{type(exc).__name__}: {exc}".splitlines()[0][:500]
            refs = {kind: {"status": "failed", "reason": text, "fuel_used_kg": None} for kind in REFERENCE_KINDS}
        out.append((key, list(r0), list(v0), m0, refs))
    return out


def run_references(
    gcfg: GapConfig,
    states: Sequence[tuple[tuple, tuple]],
    cache_path: str | Path | None = None,
    *,
    workers: int | None = None,
    chunk: int = 4,
    progress: bool = True,
) -> tuple[list[dict], int]:
    """References of ``states`` ((r0, v0) pairs, m0 of the vehicle), computing only those not cached.

    ``workers``: 0 in this process, W >= 1 a spawn process pool (default all
    cores). Returns (one ``{kind: payload}`` per state, number computed now).
    """
    workers = check_workers(workers)
    m0 = gcfg.base.vehicle.m0
    settings = json.dumps(gcfg.reference_settings(), sort_keys=True)
    keys = [_state_key(settings, r0, v0, m0) for r0, v0 in states]
    cache = ReferenceCache(cache_path)

    def store(items: list[tuple]) -> None:
        cache.put_many(items)
        for k, *_, refs in items:
            found[k] = refs

    try:
        found = cache.get_many(keys)
        todo, seen = [], set()
        for k, (r0, v0) in zip(keys, states):
            if k not in found and k not in seen:
                todo.append((k, tuple(r0), tuple(v0), m0))
                seen.add(k)
        chunks = [todo[i : i + chunk] for i in range(0, len(todo), chunk)]
        run_tasks(chunks, store, workers=workers, run=functools.partial(_reference_task, gcfg), total=len(todo),
                  desc="gap references", unit="state", failures=None, progress=progress)
    finally:
        cache.close()
    return [found[k] for k in keys], len(todo)


# -------------------------------------------------------------- law runs
def nominal_runs(base: Config, laws: Sequence[str], cases: Sequence[str]) -> dict[tuple[str, str], SimulationResult]:
    """The nominal state's closed-loop runs ``{(law, case): result}`` (CVODES, the scenario's seed)."""
    return {(law, case): simulate(law, base.with_(scenario={"perturbation": case == "perturbed"}))
            for case in cases for law in laws}


def _ratio(fuel, ref) -> float:
    if fuel is None or ref is None or not math.isfinite(fuel) or not math.isfinite(ref) or ref <= 0:
        return math.nan
    return fuel / ref - 1.0


def gap_row(law: str, case: str, idx: int, run: dict, refs: dict, tf: float) -> dict:
    """One gap row from a law's run (campaign row or summary dict) and the state's references."""
    fixed, free = refs["fixed"], refs["free"]
    ok = lambda p: p.get("status") == "optimal"  # noqa: E731
    ref_fixed = fixed["fuel_used_kg"] if ok(fixed) else math.nan
    ref_free = free["fuel_used_kg"] if ok(free) else math.nan
    fuel = run["fuel_used_kg"] if run["status"] == "landed" else math.nan
    t_td = run.get("touchdown_time_s", math.nan)
    return {
        "law": law,
        "case": case,
        "idx": idx,
        "status": run["status"],
        "fuel_used_kg": run["fuel_used_kg"],
        "touchdown_time_s": t_td,
        "early": bool(run["status"] == "landed" and t_td < tf - EARLY_TOUCHDOWN_S),
        "horizontal_miss_m": run.get("horizontal_miss_m", math.nan),
        "terrain_violated": bool(run.get("terrain_violated", False)),
        "ref_fixed_kg": ref_fixed,
        "ref_free_kg": ref_free,
        "tf_opt_s": free["tf_s"] if ok(free) else math.nan,
        "terrain_active": bool(fixed.get("terrain_active") or free.get("terrain_active")),
        "gap_tf": _ratio(fuel, ref_fixed),
        "gap_opt": _ratio(fuel, ref_free),
    }


# ------------------------------------------------------------------ study
@dataclass
class GapStudy:
    config: GapConfig
    states: list[InitialState]
    references: list[dict]
    """``{kind: payload}`` per Monte Carlo state (same order as ``states``)."""
    nominal_references: dict | None
    """The nominal state's references, with the LCVXResult under ``"result"`` (for the trajectory figure)."""
    nominal: dict
    """``{(law, case): SimulationResult}`` of the nominal state."""
    rows: list[dict]
    """Gap rows: the nominal state (idx -1) and every Monte Carlo run."""
    timings: dict
    """Wall time of each phase [s] and the numbers of runs/references computed now."""
    store_path: Path | None = None

    def table(self) -> list[dict]:
        return gap_table(self.rows, self.config.campaign.laws, self.config.campaign.cases)

    def nominal_summary(self) -> dict:
        """Nominal reference fuels and t_f (JSON-able)."""
        if self.nominal_references is None:
            return {}
        return {k: {kk: vv for kk, vv in v.items() if kk != "result"} for k, v in self.nominal_references.items()}

    def to_dict(self) -> dict:
        return {
            "campaign_id": self.config.campaign.campaign_id,
            "n": self.config.campaign.n,
            "seed": self.config.campaign.seed,
            "reference": {k: v for k, v in self.config.reference_settings().items() if k in ("terrain_mode", "n_nodes", "solver", "tf")},
            "nominal_reference": self.nominal_summary(),
            "table": self.table(),
            "timings": self.timings,
            "terrain_active_states": sum(bool(r["fixed"].get("terrain_active") or r["free"].get("terrain_active"))
                                         for r in self.references),
            "failed_references": sum(any(r[k].get("status") != "optimal" for k in REFERENCE_KINDS) for r in self.references),
        }


def _stats(x: np.ndarray) -> dict:
    if x.size == 0:
        return dict(mean=math.nan, sd=math.nan, median=math.nan, min=math.nan, max=math.nan)
    return dict(mean=float(np.mean(x)), sd=float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                median=float(np.median(x)), min=float(np.min(x)), max=float(np.max(x)))


def gap_table(rows: Sequence[dict], laws: Sequence[str], cases: Sequence[str]) -> list[dict]:
    """One row per case and law: the nominal gaps and the Monte Carlo gap statistics (fractions, not %).

    Statistics are over the landed runs with both references optimal;
    ``negative_tf``/``negative_opt`` count gaps below zero, ``early`` the
    touchdowns more than 1 s before t_f, ``terrain_violated`` the runs through
    the terrain.
    """
    out = []
    for case in cases:
        for law in laws:
            sel = [r for r in rows if r["law"] == law and r["case"] == case]
            nom = next((r for r in sel if r["idx"] == NOMINAL_INDEX), None)
            mc = [r for r in sel if r["idx"] != NOMINAL_INDEX]
            good = [r for r in mc if math.isfinite(r["gap_tf"]) and math.isfinite(r["gap_opt"])]
            gtf = np.array([r["gap_tf"] for r in good])
            gop = np.array([r["gap_opt"] for r in good])
            out.append({
                "case": case,
                "law": law,
                "nominal_gap_tf": nom["gap_tf"] if nom else math.nan,
                "nominal_gap_opt": nom["gap_opt"] if nom else math.nan,
                "runs": len(mc),
                "used": len(good),
                "gap_tf": _stats(gtf),
                "gap_opt": _stats(gop),
                "negative_tf": int(np.sum(gtf < 0)),
                "negative_opt": int(np.sum(gop < 0)),
                "early": sum(r["early"] for r in mc),
                "terrain_violated": sum(r["terrain_violated"] for r in mc),
            })
    return out


def _pct(x, fmt=".2f") -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100.0 * x:{fmt}}"


def table_markdown(study: GapStudy, labels: dict | None = None) -> str:
    """The gap table as Markdown (gaps in %)."""
    labels = labels or {}
    lines = []
    ns = study.nominal_summary()
    if ns:
        f, g = ns["fixed"], ns["free"]
        lines.append(f"Reference (terrain {study.config.terrain}, N = {study.config.n_nodes}): nominal state "
                     f"{_fuel(f)} kg at t_f = {study.config.tf:g} s, {_fuel(g)} kg at the optimal t_f = "
                     f"{_num(g.get('tf_s'))} s.\n")
    lines += [
        "| case | law | nominal gap @t_f % | nominal gap @t* % | runs (used) | gap @t_f %: mean (sd) | median [min, max] "
        "| gap @t* %: mean (sd) | median [min, max] | < 0 @t_f | early | through terrain |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in study.table():
        a, b = r["gap_tf"], r["gap_opt"]
        lines.append(
            f"| {'a_p = 0' if r['case'] == 'zero' else 'a_p != 0'} | {labels.get(r['law'], r['law'])} "
            f"| {_pct(r['nominal_gap_tf'])} | {_pct(r['nominal_gap_opt'])} | {r['runs']} ({r['used']}) "
            f"| {_pct(a['mean'])} ({_pct(a['sd'])}) | {_pct(a['median'])} [{_pct(a['min'])}, {_pct(a['max'])}] "
            f"| {_pct(b['mean'])} ({_pct(b['sd'])}) | {_pct(b['median'])} [{_pct(b['min'])}, {_pct(b['max'])}] "
            f"| {r['negative_tf']} | {r['early']} | {r['terrain_violated']} |"
        )
    return "\n".join(lines) + "\n"


def _fuel(p: dict) -> str:
    return _num(p.get("fuel_used_kg"), ".3f") if p.get("status") == "optimal" else f"({p.get('status')})"


def _num(x, fmt=".2f") -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:{fmt}}"


_CSV_STATS = ("mean", "sd", "median", "min", "max")


def table_csv(study: GapStudy) -> str:
    """The gap table as CSV (gaps as fractions)."""
    head = ["case", "law", "nominal_gap_tf", "nominal_gap_opt", "runs", "used"]
    head += [f"gap_tf_{s}" for s in _CSV_STATS] + [f"gap_opt_{s}" for s in _CSV_STATS]
    head += ["negative_tf", "negative_opt", "early", "terrain_violated"]
    lines = [",".join(head)]
    for r in study.table():
        vals = [r["case"], r["law"], r["nominal_gap_tf"], r["nominal_gap_opt"], r["runs"], r["used"]]
        vals += [r["gap_tf"][s] for s in _CSV_STATS] + [r["gap_opt"][s] for s in _CSV_STATS]
        vals += [r["negative_tf"], r["negative_opt"], r["early"], r["terrain_violated"]]
        lines.append(",".join("" if isinstance(v, float) and not math.isfinite(v) else
                              (f"{v:.6g}" if isinstance(v, float) else str(v)) for v in vals))
    return "\n".join(lines) + "\n"


def rows_csv(rows: Sequence[dict]) -> str:
    """Every gap row as CSV."""
    keys = list(rows[0]) if rows else []
    lines = [",".join(keys)]
    for r in rows:
        lines.append(",".join("" if isinstance(r[k], float) and not math.isfinite(r[k]) else
                              (f"{r[k]:.9g}" if isinstance(r[k], float) else str(r[k])) for k in keys))
    return "\n".join(lines) + "\n"


def write_tables(study: GapStudy, out_dir: str | Path, labels: dict | None = None) -> list[Path]:
    """Write ``gap_table.md``, ``gap_table.csv`` and ``gap_runs.csv`` (every row) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "gap_table.md", out / "gap_table.csv", out / "gap_runs.csv"]
    files[0].write_text(table_markdown(study, labels), encoding="utf-8")
    files[1].write_text(table_csv(study), encoding="utf-8")
    files[2].write_text(rows_csv(study.rows), encoding="utf-8")
    return files


def run_gap_study(
    gcfg: GapConfig,
    store_path: str | Path | None = None,
    *,
    workers: int | None = None,
    progress: bool = True,
) -> GapStudy:
    """Run (or resume) the gap study; law runs and references are kept in ``store_path``.

    Phases: the campaign's law runs (:func:`~mss_casadi.campaign.run_campaign`,
    reading what the store holds), the references of every state
    (:func:`run_references`), the nominal state's runs and references
    (in this process, with trajectories), then the gap rows.
    """
    ccfg = gcfg.campaign
    timings: dict = {}
    t0 = time.perf_counter()
    camp = run_campaign(ccfg, store_path, workers=workers, progress=progress)
    timings["law_runs_s"] = time.perf_counter() - t0
    timings["law_runs_computed"] = camp.executed
    t1 = time.perf_counter()
    states = camp.states
    refs, computed = run_references(gcfg, [(s.r0, s.v0) for s in states], store_path, workers=workers,
                                    progress=progress)
    timings["references_s"] = time.perf_counter() - t1
    timings["references_computed"] = computed
    t2 = time.perf_counter()
    nominal, nominal_refs = {}, None
    rows: list[dict] = []
    if gcfg.include_nominal:
        sc = gcfg.base.scenario
        nominal_refs = state_references(gcfg, sc.r0, sc.v0, arrays=True)
        nominal = nominal_runs(gcfg.base, ccfg.laws, ccfg.cases)
        for (law, case), res in nominal.items():
            rows.append(gap_row(law, case, NOMINAL_INDEX, res.summary.to_dict(), nominal_refs, gcfg.tf))
    timings["nominal_s"] = time.perf_counter() - t2
    by_idx = {s.index: r for s, r in zip(states, refs)}
    for run in camp.rows:
        rows.append(gap_row(run["law"], run["case"], run["idx"], run, by_idx[run["idx"]], gcfg.tf))
    timings["total_s"] = time.perf_counter() - t0
    return GapStudy(config=gcfg, states=states, references=refs, nominal_references=nominal_refs, nominal=nominal,
                    rows=rows, timings=timings, store_path=Path(store_path) if store_path else None)

