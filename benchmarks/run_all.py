"""Every benchmark of the project, each timed against its baseline in the same run.

    python benchmarks/run_all.py [--quick] [--json] [--only NAME[,NAME...]]

Each benchmark is a function ``bench_<name>(quick) -> dict`` of a script in this folder; it times the new path and
the path it replaces (kept callable for that, or the numpy + solve_ivp baseline) in the same process, so the ratio
is robust to a noisy machine while the absolute times are not. Printed per benchmark: the baseline's and the new
path's time, their ratio (baseline / new: above 1 is faster) and the target ratio of the performance issue
(``lcvx_mpc``: the analytic laws' time per run over lcvx-mpc's; its target is the ratio at which a 300-state,
two-case campaign fits in 10 minutes on 2 cores; ``cvodes_one_call``: 1.0, issue 14's 3x withdrawn, see
``bench_cvodes.TARGET_RATIO``; ``campaign_scaling``: 2 pool workers against 1 at the largest size, its ``table``
every executor, worker count and size; ``compile_level``: the period functions' compile time at -O2 over -O1, target
1 (the same call time and bits are its point); ``cold_start``: ``reproduce --quick`` with an empty compile cache,
compiled at -O2 (the baseline) and at -O1).

``--json`` prints a JSON list on stdout and nothing else (strict JSON: a NaN or infinity is null): one object per
benchmark with ``name``, ``baseline_s``, ``new_s``, ``ratio``, ``target_ratio`` and ``met``, the benchmark's own
extra keys, and the run's record (:func:`record`): ``load_avg_1_5_15`` (``os.getloadavg()`` when the benchmark
starts), ``started`` (its local date and time, ISO 8601), ``wall_s`` (its whole time, set-up included), ``commit``
and ``commit_dirty`` (the repository's HEAD and whether tracked files differed from it), ``quick``, ``cpu_count``
and ``python``. While the benchmarks run, everything they print goes to stderr, at the file-descriptor level, so
also what compiled code and the subprocesses they start write (:func:`stdout_to_stderr`). ``--quick`` uses small
inputs and skips ``reproduce_full`` (a full reproduction, twice). Exit status 1 if a benchmark fails to run; a
missed target is reported, not an error.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import datetime
import importlib
import json
import math
import os
import platform
import subprocess
import sys
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: (name, script module, function); the order in which they run.
BENCHMARKS = (
    ("campaign_fast_vs_baseline", "bench_campaign", "bench_campaign_fast_vs_baseline"),
    ("cvodes_one_call", "bench_cvodes", "bench_cvodes_one_call"),  # target 1.0: issue 14's 3x withdrawn (issue 25)
    ("sweep_runtime_gains", "bench_sweep", "bench_sweep_runtime_gains"),
    ("gap_parallel", "bench_gap", "bench_gap_parallel"),
    ("reproduce_full", "bench_gap", "bench_reproduce_full"),
    ("lcvx_mpc", "bench_mpc", "bench_lcvx_mpc"),  # issue 13: time per run of lcvx-mpc against the analytic laws
    ("terrain_map_vs_steps", "bench_terrain", "bench_terrain_map_vs_steps"),  # over a 1001 x 1001 map / the steps
    ("campaign_scaling", "bench_scaling", "bench_campaign_scaling"),  # issue 25: runs/s against runs and workers
    ("compile_level", "bench_compile", "bench_compile_level"),  # issue 25: -O1 against -O2, compile and call time
    ("cold_start", "bench_compile", "bench_cold_start"),  # issue 25: reproduce --quick with an empty compile cache
)
SKIPPED_WHEN_QUICK = {"reproduce_full"}


def _git(*args: str) -> str | None:
    """The output of ``git args`` in this repository, stripped; None where git or the repository is missing."""
    try:
        out = subprocess.run(["git", *args], cwd=HERE, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def commit() -> tuple[str | None, bool | None]:
    """(HEAD's commit hash, whether tracked files differ from it); (None, None) outside a git checkout."""
    head = _git("rev-parse", "HEAD")
    if head is None:
        return None, None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return head, None if status is None else bool(status)


def record(quick: bool, head: tuple[str | None, bool | None]) -> dict:
    """The keys each result carries about its run, taken when the benchmark starts."""
    load = [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None
    return {
        "load_avg_1_5_15": load,
        "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "commit": head[0],
        "commit_dirty": head[1],
        "quick": quick,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
    }


def strict(value):
    """``value`` with every non-finite float (NaN, inf) as None: strict JSON, which ``json.dumps`` alone is not."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (compiled code's printf), where there is one to reach."""
    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Inside the block, stdout is stderr: Python's ``sys.stdout``, and file descriptor 1 itself, so that compiled
    code and child processes (which inherit descriptor 1) write to stderr too; stdout is restored on exit."""
    sys.stdout.flush()
    _flush_c_stdio()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1 (a closed stdout): Python's stream only
        saved = None
    else:
        os.dup2(2, 1)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stderr.flush()
        _flush_c_stdio()
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


def run(names, quick: bool, log) -> tuple[list[dict], bool]:
    """Run the benchmarks ``names`` in order; return their results and whether all of them ran."""
    sys.path.insert(0, str(HERE))
    results, ok, head = [], True, commit()
    for name, module, function in BENCHMARKS:
        if name not in names:
            continue
        if quick and name in SKIPPED_WHEN_QUICK:
            log(f"{name}: skipped under --quick")
            continue
        log(f"{name}: running ({module}.{function}, {'quick' if quick else 'full'}) ...")
        started = record(quick, head)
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
        res.update(started, wall_s=time.perf_counter() - t0)
        results.append(res)
        log(f"{name}: done in {res['wall_s']:.0f} s (load average at its start {started['load_avg_1_5_15']})")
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
    ap.add_argument("--json", action="store_true", help="print the results as a JSON list, only that on stdout")
    ap.add_argument("--only", default="", help="comma-separated benchmark names (default all)")
    args = ap.parse_args(argv)
    known = [b[0] for b in BENCHMARKS]
    names = [n for n in args.only.split(",") if n] or known
    unknown = sorted(set(names) - set(known))
    if unknown:
        print(f"error: unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(known)}", file=sys.stderr)
        return 2
    if args.json:
        with stdout_to_stderr():  # the benchmarks' prints, their compiled code's and their subprocesses' on stderr
            results, ok = run(names, args.quick, lambda s: print(s, file=sys.stderr, flush=True))
        print(json.dumps(strict(results), indent=2, allow_nan=False), flush=True)
        return 0 if ok else 1
    results, ok = run(names, args.quick, lambda s: print(s, flush=True))
    print()
    print(table(results))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
