"""``mss-casadi terrain``: every law over synthetic maps and a real DEM, from Table 1's states.

``--maps`` synthetic maps (12 km, a 10 m grid unless ``--resolution``; seeds from ``--seed``) per relief level (``--reliefs``, the RMS
height of the fractal relief [m]; each level is a map class; craters at ``--crater-density`` times the
generator's default) and matplotlib's real USGS DEM (``--no-dem`` leaves it out). On each map the site is the
high node nearest the centre; MSS-OTALG, aug. OSG and lcvx-mpc fly the map's step envelope, the OTBU laws
their barriers from the map under the lander, OGL no terrain; contact is taken against the map. Every map is a
campaign of ``--n`` Table 1 states x laws x both cases in one SQLite file (``--store``, default
results/terrain.sqlite): running the command again runs only what is missing. Prints and writes, per map,
per map class and over every map: mean fuel, p5 smallest height above the map, p95 touchdown speed, p95
horizontal miss and the outcomes; draws the ground tracks, the clearance over time and box plots.
"""

from __future__ import annotations

from pathlib import Path

from mss_casadi.analyses.terrain import DEFAULT_STORE, MAX_MAPS, QUICK_GRID, RESOLUTIONS_M, TerrainGrid
from mss_casadi.campaign.spec import DISPERSIONS
from mss_casadi.cli.common import MAX_STATES, add_tf_option, count, real
from mss_casadi.cli.montecarlo import add_executor_options, add_output_options, run_grid_study, split_values
from mss_casadi.laws.registry import law_labels
from mss_casadi.studies import terrain as study

__all__ = ["add_parser", "run", "grid_from_args"]


def add_parser(sub) -> None:
    """Register the ``terrain`` command and its options.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of the ``mss-casadi`` parser.
    """
    p = sub.add_parser("terrain", help="every law over synthetic maps and a real DEM", description=__doc__)
    d = TerrainGrid()
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"{QUICK_GRID.maps} synthetic map of relief {QUICK_GRID.reliefs_m[0]:g} m and the DEM, "
        f"{QUICK_GRID.n} states each",
    )
    p.add_argument(
        "--maps",
        **count(0, 2, "synthetic maps per relief level", MAX_MAPS),
        help=f"synthetic maps per relief level (default {d.maps}; --quick {QUICK_GRID.maps})",
    )
    p.add_argument(
        "--reliefs",
        nargs="+",
        metavar="M",
        help=f"relief levels [m], RMS height of the fractal relief, in [0, 1000] (default "
        f"{' '.join(f'{r:g}' for r in d.reliefs_m)})",
    )
    p.add_argument(
        "--crater-density",
        **real(1.0, what="multiple of the default crater density"),  # its range [0, 10]: TerrainGrid
        metavar="X",
        help="crater density as a multiple of the generator's default, in [0, 10] (default 1)",
    )
    p.add_argument(
        "--resolution",
        type=float,
        choices=RESOLUTIONS_M,
        metavar="M",
        help=f"grid spacing of the synthetic maps [m], one of {', '.join(f'{r:g}' for r in RESOLUTIONS_M)} "
        f"(default {d.resolution_m:g}; --quick {QUICK_GRID.resolution_m:g})",
    )
    p.add_argument("--no-dem", action="store_true", help="leave out the real DEM")
    p.add_argument(
        "--n",
        **count(1, 10, "Table 1 states per map", MAX_STATES),
        help=f"Table 1 states per map (default {d.n}; --quick {QUICK_GRID.n})",
    )
    p.add_argument("--seed", **count(0, 0), help="campaign seed and first map seed (default 0)")
    p.add_argument(
        "--laws",
        nargs="+",
        metavar="LAW",
        help="laws, comma- or space-separated (default: MSS-OTALG, the three OTBU laws, aug. OSG, OGL, "
        "lcvx-mpc); a user law as FILE.py:NAME or package.module:NAME",
    )
    p.add_argument(
        "--cases", nargs="+", metavar="CASE", help="zero (a_p = 0) and/or perturbed (a_p != 0); default both"
    )
    p.add_argument("--dispersion", choices=DISPERSIONS, help="reading of Table 1's SD row (default sd)")
    p.add_argument("--config", metavar="FILE", help="TOML base configuration (its [terrain] map is each map's)")
    p.add_argument("--store", metavar="FILE", help=f"SQLite file of every map's campaign (default {DEFAULT_STORE})")
    add_tf_option(p)
    add_executor_options(p)
    add_output_options(p, json_help="print the maps and every statistic as one JSON object")
    p.set_defaults(func=run)


def _reliefs(values) -> tuple[float, ...]:
    from mss_casadi.errors import ConfigError

    out = []
    for v in split_values(values) or ():
        try:
            out.append(float(v))
        except ValueError:
            raise ConfigError(
                f"--reliefs {v!r} is not a number; give heights in [0, 1000] m, e.g. --reliefs 50 200"
            ) from None
    return tuple(out)


def grid_from_args(args) -> TerrainGrid:
    """The grid of ``--quick`` / the defaults, with the value options applied.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi terrain``.

    Returns
    -------
    TerrainGrid
        :data:`~mss_casadi.analyses.terrain.QUICK_GRID` or the default grid, with the options given applied.
    """
    grid = QUICK_GRID if args.quick else TerrainGrid()
    kw: dict = {}
    if args.reliefs is not None:
        kw["reliefs_m"] = _reliefs(args.reliefs)
    if args.cases is not None:
        kw["cases"] = tuple(split_values(args.cases) or ())
    if args.no_dem:
        kw["dem"] = False
    if args.resolution is not None:
        kw["resolution_m"] = args.resolution
    for name in ("maps", "n", "seed", "dispersion", "crater_density"):
        if getattr(args, name) is not None:
            kw[name] = getattr(args, name)
    return grid.with_(**kw) if kw else grid


def _print_text(result: study.TerrainStudy, store: Path, files: list) -> None:
    from mss_casadi.analyses.terrain import table_markdown

    g = result.grid
    print(
        f"terrain: {len(result.maps)} maps x {len(result.laws)} laws x {len(g.cases)} cases x {g.n} states "
        f"(seed {g.seed}, dispersion {g.dispersion})"
    )
    for m, cc in zip(result.maps, result.campaigns):
        t = cc.base.terrain
        print(f"  {m.name}: site ({m.site[0]:g}, {m.site[1]:g}), envelope heights {list(t.heights)} m")
    print(f"store {store}: {result.executed} runs run now, in {result.wall_time_s:.1f} s\n")
    print(table_markdown(result.classes, result.laws, law_labels(), by="class"))
    bad = sum(r["failures"] for r in result.statistics)
    if bad:
        print(f"{bad} runs failed (excluded from the statistics; see the store's reason column)")
    print("written: " + ", ".join(str(f) for f in files))


def run(args) -> int:
    """Run (or resume) the terrain study, write its tables and figures, and print them (or JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi terrain``.

    Returns
    -------
    int
        The exit status: 0, or 1 when no map and law has a mean fuel (no run landed safely).
    """
    return run_grid_study(args, study, grid_from_args(args), DEFAULT_STORE, _print_text)
