"""Every benchmark of the project, each timed against its baseline in the same run.

    python benchmarks/run_all.py [--quick] [--json] [--only NAME[,NAME...]]

Each benchmark is a function ``bench_<name>(quick) -> dict`` of a script in this folder; it times the new path and
the path it replaces (kept callable for that, or the numpy + solve_ivp baseline) in the same process, so the ratio
is robust to a noisy machine while the absolute times are not. Printed per benchmark: the baseline's and the new
path's time, their ratio (baseline / new: above 1 is faster) and the target ratio of the performance issue
(``lcvx_mpc``: the analytic laws' time per run over lcvx-mpc's; its target is the ratio at which a 300-state,
two-case campaign fits in 10 minutes on 2 cores).
``--json`` prints a list of objects with ``name``, ``baseline_s``, ``new_s``, ``ratio``, ``target_ratio`` (and
``met``). ``--quick`` uses small inputs and skips ``reproduce_full`` (a full reproduction, twice). Exit status 1 if
a benchmark fails to run; a missed target is reported, not an error.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: (name, script module, function); the order in which they run.
BENCHMARKS = (
    ("campaign_fast_vs_baseline", "bench_campaign", "bench_campaign_fast_vs_baseline"),
    ("cvodes_one_call", "bench_cvodes", "bench_cvodes_one_call"),
    ("sweep_runtime_gains", "bench_sweep", "bench_sweep_runtime_gains"),
    ("gap_parallel", "bench_gap", "bench_gap_parallel"),
    ("reproduce_full", "bench_gap", "bench_reproduce_full"),
    ("lcvx_mpc", "bench_mpc", "bench_lcvx_mpc"),  # issue 13: time per run of lcvx-mpc against the analytic laws
    ("terrain_map_vs_steps", "bench_terrain", "bench_terrain_map_vs_steps"),  # over a 1001 x 1001 map / the steps
)
SKIPPED_WHEN_QUICK = {"reproduce_full"}


def run(names, quick: bool, log) -> tuple[list[dict], bool]:
    """Run the benchmarks ``names`` in order; return their results and whether all of them ran."""
    sys.path.insert(0, str(HERE))
    results, ok = [], True
    for name, module, function in BENCHMARKS:
        if name not in names:
            continue
        if quick and name in SKIPPED_WHEN_QUICK:
            log(f"{name}: skipped under --quick")
            continue
        log(f"{name}: running ({module}.{function}, {'quick' if quick else 'full'}) ...")
        t0 = time.perf_counter()
        try:
            res = getattr(importlib.import_module(module), function)(quick)
        except Exception:  # a broken benchmark is reported and the others still run
            log(traceback.format_exc())
            log(f"{name}: FAILED to run")
            ok = False
            continue
        res = dict(res)
        res["met"] = bool(res["ratio"] >= res["target_ratio"])
        results.append(res)
        log(f"{name}: done in {time.perf_counter() - t0:.0f} s")
    return results, ok


def table(results: list[dict]) -> str:
    """The results as a fixed-width table."""
    head = f"{'benchmark':<27} {'baseline s':>11} {'new s':>10} {'ratio':>8} {'target':>7}  met"
    lines = [head, "-" * len(head)]
    for r in results:
        lines.append(
            f"{r['name']:<27} {r['baseline_s']:>11.4g} {r['new_s']:>10.4g} {r['ratio']:>7.2f}x "
            f"{r['target_ratio']:>6.1f}x  {'yes' if r['met'] else 'NO'}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small inputs; skip reproduce_full")
    ap.add_argument("--json", action="store_true", help="print the results as a JSON list (progress on stderr)")
    ap.add_argument("--only", default="", help="comma-separated benchmark names (default all)")
    args = ap.parse_args(argv)
    known = [b[0] for b in BENCHMARKS]
    names = [n for n in args.only.split(",") if n] or known
    unknown = sorted(set(names) - set(known))
    if unknown:
        print(f"error: unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(known)}", file=sys.stderr)
        return 2
    log = (lambda s: print(s, file=sys.stderr, flush=True)) if args.json else (lambda s: print(s, flush=True))
    results, ok = run(names, args.quick, log)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print()
        print(table(results))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
