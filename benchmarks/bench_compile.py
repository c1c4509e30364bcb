"""Benchmarks of compiling the campaign integrator: the optimisation level, and a new user's cold start.

    python benchmarks/bench_compile.py [--laws mss-otalg,aug-osg,ogl] [--json]   # -O1 against -O2, per law
    python benchmarks/bench_compile.py --cold-start [--keep DIR] [--json]       # reproduce --quick, empty cache

(a) ``compile_level``: each law's period function (the campaign model of the paper's configuration, 20 RK4 steps per
    period) compiled into an empty cache folder at -O2 (the level before this version, the baseline) and at -O1
    (the new default, :data:`mss_casadi.integrate.compiled._CFLAGS`), in one fresh process per level; the compile
    time and the time of one call of the compiled function on the nominal state, and whether the two levels give
    the same bits on it. The ratio is -O2's compile time over -O1's.
(b) ``cold_start``: ``mss-casadi reproduce --quick`` in a fresh process with an empty compile cache, compiled as
    before issue 25 (the baseline: -O2, one library per law, ``MSS_CASADI_PER_LAW_LIBRARIES=1``) and as now (-O1, the
    sampled flights' period library shared by the laws of a model), each into a new folder; the wall time of each, the libraries each compiled, and
    whether every table the two wrote is the same (their timing columns, :data:`TIMING`, left out). The target of issue 25 is a ratio of 4 and a cold quick
    reproduction under 2 minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mss_casadi.integrate.compiled import OPT_LEVEL_ENV
from mss_casadi.integrate.fastsim import PER_LAW_ENV

LAWS = ("mss-otalg", "aug-osg", "ogl")
#: The optimisation levels: (baseline, new).
LEVELS = ("2", "1")

_CHILD = r"""
import json, sys, time
import numpy as np
from mss_casadi.integrate import compiled, fastsim
from mss_casadi.model.config import Config
law = sys.argv[1]
cfg = Config()
F = fastsim._period(law, fastsim._model(law, cfg), fastsim.DEFAULT_STEPS_PER_PERIOD)
t0 = time.perf_counter()
G, ok = compiled.compile_function(F)
compile_s = time.perf_counter() - t0
x = np.zeros(F.size1_in(1))
x[:7] = [*cfg.scenario.r0, *cfg.scenario.v0, cfg.vehicle.m0]
args = [0.0, x, np.zeros(F.size1_in(2)), cfg.simulation.output_dt]
out = [np.array(o).ravel().tolist() for o in G(*args)]
n, t0 = 200, time.perf_counter()
for _ in range(n):
    G(*args)
print(json.dumps({"compiled": ok, "compile_s": compile_s, "call_s": (time.perf_counter() - t0) / n,
                  "chars": len(compiled._library(F)[0]), "out": out}))
"""


def _env(level: str, cache: Path, per_law: bool = False) -> dict:
    """The environment of a child: the optimisation level, its own cache and, for the baseline of the cold start,
    one library per law (:data:`mss_casadi.integrate.fastsim.PER_LAW_ENV`)."""
    env = {**os.environ, OPT_LEVEL_ENV: level, "MSS_CASADI_CACHE": str(cache), "MSS_CASADI_QUIET": "1"}
    return {**env, PER_LAW_ENV: "1" if per_law else "0"}


def level_point(law: str, level: str) -> dict:
    """One law's period function compiled at ``level`` into an empty cache, in a fresh process."""
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            [sys.executable, "-c", _CHILD, law], env=_env(level, Path(tmp)), capture_output=True, text=True, check=True
        )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_compile_level(quick: bool = False, laws=LAWS) -> dict:
    """-O2 against -O1 on each law's period function (module docstring, (a))."""
    laws = laws[:1] if quick else laws
    table, base, new = [], 0.0, 0.0
    for law in laws:
        b, n = (level_point(law, lv) for lv in LEVELS)
        base, new = base + b["compile_s"], new + n["compile_s"]
        table.append(
            {
                "law": law,
                "chars": n["chars"],
                "compile_s_O2": b["compile_s"],
                "compile_s_O1": n["compile_s"],
                "call_us_O2": 1e6 * b["call_s"],
                "call_us_O1": 1e6 * n["call_s"],
                "same_bits": b["out"] == n["out"],
            }
        )
    return {
        "name": "compile_level",
        "baseline_s": base,
        "new_s": new,
        "ratio": base / new,
        "target_ratio": 1.0,
        "same_bits": all(r["same_bits"] for r in table),
        "table": table,
    }


#: Table columns that hold the run's own timing (wall, compute, CPU and re-plan times), which no two runs share.
TIMING = re.compile(r"wall|compute|cpu|re-plans", re.IGNORECASE)


def _without_timing(text: str, sep: str) -> str:
    """A table file's text with its timing columns (:data:`TIMING`) removed from each table (csv: ``sep`` ",";
    Markdown: "|", a table's first row its header)."""
    out, drop = [], None
    for line in text.splitlines():
        if sep not in line or (sep == "|" and not line.startswith("|")):
            out.append(line)
            drop = None
            continue
        cells = line.split(sep)
        if drop is None:  # a table's header
            drop = {i for i, c in enumerate(cells) if TIMING.search(c)}
        out.append(sep.join(c for i, c in enumerate(cells) if i not in drop))
    return "\n".join(out)


def _tables(folder: Path) -> dict[str, str]:
    """Every table the run wrote (not report.md, which has the steps' times), its timing columns removed."""
    return {
        p.name: _without_timing(p.read_text(), "," if p.suffix == ".csv" else "|")
        for p in sorted(folder.glob("*"))
        if p.suffix in (".csv", ".md", ".tex") and p.name != "report.md"
    }


def cold_point(level: str, folder: Path) -> tuple[float, int]:
    """(wall time, libraries compiled) of ``reproduce --quick`` at ``level`` with an empty cache, into ``folder``."""
    cache = folder.with_name(folder.name + "-cache")
    cache.mkdir()
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "mss_casadi.cli", "reproduce", "--quick", "--out", str(folder), "--no-progress"]
    subprocess.run(cmd, env=_env(level, cache, per_law=level == LEVELS[0]), check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0, len(list(cache.glob("*.so")))


def bench_cold_start(quick: bool = False, keep: Path | None = None) -> dict:
    """The quick reproduction with an empty compile cache, -O2 against -O1 (module docstring, (b)); ``keep``: a new
    folder that keeps both runs and their caches (default a temporary one)."""
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(keep) if keep is not None else Path(tmp)
        where.mkdir(parents=True, exist_ok=False)
        (tb, nb), (tn, nn) = (cold_point(lv, where / f"O{lv}") for lv in LEVELS)
        ta, tnew = _tables(where / f"O{LEVELS[0]}"), _tables(where / f"O{LEVELS[1]}")
    differing = sorted(k for k in ta.keys() | tnew.keys() if ta.get(k) != tnew.get(k))
    return {
        "name": "cold_start",
        "baseline_s": tb,
        "new_s": tn,
        "ratio": tb / tn,
        "target_ratio": 4.0,
        "libraries_baseline": nb,
        "libraries_new": nn,
        "under_2_min": tn < 120.0,
        "tables_equal": not differing,
        "differing_tables": differing,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--laws", default=",".join(LAWS), help="comma-separated laws of (a)")
    ap.add_argument("--cold-start", action="store_true", help="(b) instead of (a)")
    ap.add_argument("--keep", help="--cold-start: a new folder that keeps both runs and their compile caches")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    a = ap.parse_args(argv)
    res = (
        bench_cold_start(keep=a.keep)
        if a.cold_start
        else bench_compile_level(laws=tuple(x for x in a.laws.split(",") if x))
    )
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    for row in res.get("table", []):
        print(
            f"{row['law']:<10} {row['chars']:>8} chars: compile {row['compile_s_O2']:.1f} s at -O2, "
            f"{row['compile_s_O1']:.1f} s at -O1; call {row['call_us_O2']:.0f} / {row['call_us_O1']:.0f} us; "
            f"same bits: {row['same_bits']}"
        )
    extra = {k: v for k, v in res.items() if k not in ("table", "name")}
    print(f"{res['name']}: {extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
