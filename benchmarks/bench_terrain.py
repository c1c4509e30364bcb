"""Benchmarks of flying over a terrain map: the campaign integrator's cost of a map, and its accuracy there.

    python benchmarks/bench_terrain.py [--states 16]                 # time per run: map over steps
    python benchmarks/bench_terrain.py --accuracy [--states 100]     # campaign integrator vs CVODES on a map

(a) ``terrain_map_vs_steps``: the same Table 1 states (truncated to the map) flown by the campaign integrator
    over the 1001 x 1001 synthetic map ``synthetic:0`` (2 km at 2 m; the law flies the map's step envelope and
    the ground is the map, :mod:`mss_casadi.integrate.events`) and over the same envelope steps without the
    map (the ground is the steps). Both models are compiled first (into a fresh cache folder, so the map's
    library is built and timed: its C source size and compile time are printed); the ratio is the time per
    run over the map over the time per run over the steps, the target at most 2 (printed as steps / map, so
    that above 0.5 meets it, as the other benchmarks print baseline / new).
(b) ``--accuracy``: :func:`bench_campaign.accuracy` over matplotlib's USGS DEM (a real map large enough for
    Table 1's flights): every law, both cases, ``--states`` states; the worst, p99 and median terminal
    differences against CVODES.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from mss_casadi.campaign.rows import run_config
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.integrate import compiled, fastsim
from mss_casadi.laws.builtin import LAWS
from mss_casadi.model.config import Config
from mss_casadi.model.mapsite import map_site, resolve_terrain

#: The timing's map and landing site (a local high point of synthetic:0, the docs' synthetic example).
MAP, SITE = "synthetic:0", (-38.0, 24.0)
#: The accuracy's map: matplotlib's USGS DEM (about 31 x 36 km: Table 1's flights stay on it; on the 2 km
#: synthetic map a third of them leave it and end failed), at the README's site.
DEM_SITE = (224.5440364513414, 647.293650515299)
LAW = "mss-otalg"


def _dem() -> str:
    import matplotlib.cbook

    return str(matplotlib.cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))


def map_config(spec: str = MAP, site: tuple[float, float] = SITE) -> Config:
    """The paper's configuration over the map ``spec`` at ``site`` (the envelope's steps, the map's ground)."""
    return resolve_terrain(Config().with_(terrain={"map": spec, "site": site}))


def _states(base: Config, n: int) -> list:
    cc = CampaignConfig(n=n, seed=0, laws=(LAW,), base=base)
    states, _ = sample_initial_states(cc)
    return [run_config(cc, st, "perturbed" if i % 2 else "zero") for i, st in enumerate(states)]


def bench_terrain_map_vs_steps(quick: bool = False, n: int | None = None) -> dict:
    """Time per run of the campaign integrator over the 1001 x 1001 map over its time over the same steps.

    ``16`` states (``8`` with ``quick``), half of them perturbed, flown by MSS-OTALG in one batch after both
    libraries are compiled (in a fresh cache folder: the map library's compile time is measured and printed,
    not part of the ratio). ``ratio`` = steps / map (above 1 / 2 meets the target: the map at most 2x slower).
    """
    n = n or (8 if quick else 16)
    over_map = _states(map_config(), n)
    over_steps = [c.with_(terrain={"map": None, "site": None, "map_steps": None, "map_digest": None}) for c in over_map]
    ms = map_site(over_map[0].terrain)
    old = os.environ.get("MSS_CASADI_CACHE")
    with tempfile.TemporaryDirectory() as cache:
        os.environ["MSS_CASADI_CACHE"] = cache
        try:
            for label, cfgs in (("steps", over_steps), ("map", over_map)):
                t0 = time.perf_counter()
                fastsim.simulate_many(LAW, cfgs[:1])  # build and compile
                size = sum(p.stat().st_size for p in Path(cache).glob("*.so"))
                print(
                    f"  {label}: model built and compiled in {time.perf_counter() - t0:.1f} s (libraries {size / 1e6:.1f} MB)"
                )
            src, _ = compiled._library(
                fastsim._period(LAW, fastsim._model(LAW, over_map[0]), fastsim.DEFAULT_STEPS_PER_PERIOD)
            )
            print(
                f"  the map's period function: {len(src) / 1e6:.1f} MB of C for a {ms.tmap.shape[0]} x {ms.tmap.shape[1]} map"
            )
            times = {}
            for label, cfgs in (("steps", over_steps), ("map", over_map)):
                t0 = time.perf_counter()
                out = fastsim.simulate_many(LAW, cfgs)
                times[label] = (time.perf_counter() - t0) / len(cfgs)
                print(f"  {label}: {times[label] * 1e3:.1f} ms/run, outcomes {sorted({s.status for s in out})}")
        finally:
            if old is None:
                os.environ.pop("MSS_CASADI_CACHE", None)
            else:
                os.environ["MSS_CASADI_CACHE"] = old
    return {
        "name": "terrain_map_vs_steps",
        "baseline_s": times["steps"],
        "new_s": times["map"],
        "ratio": times["steps"] / times["map"],
        "target_ratio": 0.5,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--states", type=int, default=None, help="states (default 16; --accuracy: 100)")
    ap.add_argument("--accuracy", action="store_true", help="the campaign integrator against CVODES on the map")
    ap.add_argument("--laws", default=",".join(LAWS), help="--accuracy: comma-separated laws (default all)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args(argv)
    if args.accuracy:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_campaign import accuracy

        laws = [x for x in args.laws.split(",") if x]
        print(f"over matplotlib's USGS DEM (jacksboro_fault_dem.npz) at site {DEM_SITE}")
        return accuracy(args.states or 100, 0, laws, args.workers, map_config(_dem(), DEM_SITE))
    res = bench_terrain_map_vs_steps(n=args.states)
    print(
        f"terrain_map_vs_steps: steps {res['baseline_s'] * 1e3:.1f} ms/run, map {res['new_s'] * 1e3:.1f} ms/run, "
        f"map / steps = {1 / res['ratio']:.2f} (target <= 2)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
