"""The gain sweep with t_f and the gains as run-time parameters, against the gains compiled in (issue 14, item 1).

    python benchmarks/bench_sweep.py [--quick] [--json] [--workers W]

Times :func:`mss_casadi.analyses.sweep.run_sweep` of the default grid (58 gain sets x 30 states, a_p != 0; ``--quick``: the
``--quick`` grid, 6 gain sets x 8 states) twice in the same run, each from cold caches (a fresh, empty
``MSS_CASADI_CACHE`` folder and a fresh Python process, so no compiled library and no built CasADi graph is reused):

* baseline: ``MSS_CASADI_COMPILED_GAINS=1``, the integrator as it was before the change: the gains are compiled
  into the C code, one library per gain set;
* new: the gains and t_f are run-time parameters (:mod:`mss_casadi.laws.runparams`), one library per law for the whole
  grid.

Both runs keep their rows in memory (no store file) and use the same executor (``--workers``, default: all cores).
The time is the sweep call's wall time in the child process (not the interpreter's start). The rows of the two runs
are compared too: the terminal summaries must agree to 1e-9 relative (``max_rel_diff``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

#: The issue's target: the default sweep at least this many times faster cold.
TARGET_RATIO = 5.0

_CHILD = r"""
import json, sys, time
sys.path.insert(0, sys.argv[3])
from bench_sweep import row_numbers
from mss_casadi.analyses.sweep import QUICK_GRID, SweepGrid, run_sweep
quick, workers = sys.argv[1] == "quick", (None if sys.argv[2] == "default" else int(sys.argv[2]))
grid = QUICK_GRID if quick else SweepGrid()
t0 = time.perf_counter()
res = run_sweep(grid, None, workers=workers, progress=False)
wall = time.perf_counter() - t0
rows = [row_numbers(r) for point in res.rows for r in point]
print(json.dumps({"wall_s": wall, "points": len(res.points), "runs": sum(len(p) for p in res.rows), "rows": rows}))
"""


def _timed_sweep(quick: bool, compiled_gains: bool, workers: int | None) -> dict:
    """One cold sweep in a fresh process with an empty compiled-model cache; its wall time and rows."""
    with tempfile.TemporaryDirectory(prefix="mss-bench-sweep-") as cache:
        env = dict(os.environ, MSS_CASADI_CACHE=cache, MSS_CASADI_COMPILED_GAINS="1" if compiled_gains else "0")
        env.pop("MSS_CASADI_NO_COMPILE", None)
        out = subprocess.run(
            [
                sys.executable,
                "-c",
                _CHILD,
                "quick" if quick else "full",
                "default" if workers is None else str(workers),
                str(Path(__file__).resolve().parent),
            ],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        if out.returncode != 0:
            raise RuntimeError(f"sweep child failed:\n{out.stderr[-2000:]}")
        res = json.loads(out.stdout.strip().splitlines()[-1])
        res["libraries"] = len(list(Path(cache).glob("*.so")))
        return res


def row_numbers(row) -> dict:
    """A stored row (:class:`~mss_casadi.campaign.rows.RunRow`) as the JSON-safe dict the two runs are compared by:
    every field but the wall times (they differ between runs)."""
    return {k: v for k, v in dataclasses.asdict(row).items() if not k.startswith("wall")}


def _numbers(row: dict) -> list[float]:
    """The row's numeric values (lists flattened), in key order."""
    out = []
    for k in sorted(row):
        v = row[k]
        for x in v if isinstance(v, (list, tuple)) else [v]:
            if isinstance(x, (int, float)) and not isinstance(x, bool):
                out.append(float(x))
    return out


def _max_rel_diff(a: list[dict], b: list[dict]) -> float:
    """Largest relative difference of any number of the stored rows (summaries) between two runs, row by row."""
    worst = 0.0
    for ra, rb in zip(a, b):
        if ra.get("status") != rb.get("status") or len(_numbers(ra)) != len(_numbers(rb)):
            return math.inf
        for x, y in zip(_numbers(ra), _numbers(rb)):
            if x != y and not (math.isnan(x) and math.isnan(y)):
                worst = max(worst, abs(x - y) / max(abs(x), abs(y)))
    return worst


def bench_sweep_runtime_gains(quick: bool, workers: int | None = None) -> dict:
    """The default sweep cold with the gains compiled in (baseline) and as run-time parameters (new).

    Parameters
    ----------
    quick : bool
        The ``--quick`` grid (6 gain sets x 8 states) instead of the default (58 x 30).
    workers : int or None, optional
        Worker processes of both sweeps (None: all cores, the sweep's default).

    Returns
    -------
    dict
        ``name``, ``baseline_s``, ``new_s``, ``ratio`` (baseline / new), ``target_ratio``, and the details: points,
        runs, compiled libraries of each run, the largest relative difference of their summaries.
    """
    base = _timed_sweep(quick, True, workers)
    new = _timed_sweep(quick, False, workers)
    return {
        "name": "sweep_runtime_gains",
        "baseline_s": base["wall_s"],
        "new_s": new["wall_s"],
        "ratio": base["wall_s"] / new["wall_s"],
        "target_ratio": TARGET_RATIO,
        "points": new["points"],
        "runs": new["runs"],
        "baseline_libraries": base["libraries"],
        "new_libraries": new["libraries"],
        "max_rel_diff": _max_rel_diff(base["rows"], new["rows"]),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the --quick grid (6 gain sets x 8 states)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--workers", type=int, help="worker processes (default: all cores)")
    args = ap.parse_args(argv)
    res = bench_sweep_runtime_gains(args.quick, args.workers)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"gain sweep, {res['points']} gain sets x {res['runs'] // res['points']} runs, cold caches:")
        print(f"  gains compiled in  : {res['baseline_s']:7.1f} s ({res['baseline_libraries']} libraries compiled)")
        print(f"  gains at run time  : {res['new_s']:7.1f} s ({res['new_libraries']} libraries compiled)")
        print(f"  ratio              : {res['ratio']:7.2f}x (target {res['target_ratio']:.0f}x)")
        print(f"  largest relative difference of the summaries: {res['max_rel_diff']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
