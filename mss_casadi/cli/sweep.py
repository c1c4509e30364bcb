"""``mss-casadi sweep``: gain trade-off study of MSS-OTALG (k1, k2, Lambda, eps) and aug. OSG (Phi_OSG, eps).

Every grid point is a Monte Carlo campaign under a_p != 0 on the same
``--n`` initial states and thrust errors. All points are stored in one SQLite
file (``--store``, default results/sweep.sqlite): running the command again
runs only what is missing. Prints the Pareto front of each law (mean fuel,
p95 touchdown speed |v|, p95 horizontal miss distance, among the
points with the fewest terrain hits) and writes the
trade-off figure and the tables to ``--out``.

The grid comes from ``--grid FILE.toml`` (layout in :mod:`mss_casadi.analyses.sweep`),
from ``--quick`` (a tiny grid), or from the defaults; the value options
(``--k1 0.4,0.8 --k2 ...``) override any of them.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from mss_casadi.analyses.pareto import SWEEP_LAWS, front_rows, table_markdown
from mss_casadi.analyses.sweep import DEFAULT_STORE, QUICK_GRID, SweepGrid, gain_names, load_grid
from mss_casadi.campaign.spec import DISPERSIONS
from mss_casadi.cli.common import MAX_STATES, config_from_args, count, out_dir, print_json
from mss_casadi.cli.montecarlo import add_executor_options, add_output_options, split_values
from mss_casadi.errors import ConfigError
from mss_casadi.laws.registry import get_law, law_labels
from mss_casadi.laws.userlaws import resolve_laws
from mss_casadi.studies import sweep as study

__all__ = ["add_parser", "run", "grid_from_args"]

#: Short prefixes of the value options (``--k1`` for MSS-OTALG, ``--osg-phi`` for aug. OSG); every gain also has
#: the long option ``--<law>-<gain>`` (e.g. ``--aug-osg-c``).
_SHORT_PREFIX = {"mss-otalg": "", "aug-osg": "osg-"}


def _value_options() -> list[tuple[tuple[str, ...], str, str, str]]:
    """(option strings, argparse dest, law, gain) of every gain a grid can sweep (:func:`gain_names`)."""
    out = []
    for law in SWEEP_LAWS:
        for gain in gain_names(law):
            opt = gain.replace("_", "-")
            names = [f"--{law}-{opt}"]
            if law in _SHORT_PREFIX:
                names.insert(0, f"--{_SHORT_PREFIX[law]}{opt}")
            out.append((tuple(names), f"gain_{law}_{gain}".replace("-", "_"), law, gain))
    return out


def add_parser(sub) -> None:
    """Register the ``sweep`` command and its options.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of the ``mss-casadi`` parser.
    """
    p = sub.add_parser("sweep", help="gain trade-off study (Pareto fronts of fuel vs precision)", description=__doc__)
    p.add_argument("--grid", metavar="FILE", help="TOML grid file (layout in the mss_casadi.analyses.sweep docstring)")
    p.add_argument("--quick", action="store_true", help="tiny grid (k1, k2 in {paper, 1}; two aug. OSG gains; n = 8)")
    d = SweepGrid()
    for names, dest, law, gain in _value_options():
        values = d.values(law).get(gain)
        default = ",".join(f"{x:g}" for x in values) if values else "the base configuration's"
        p.add_argument(
            *names,
            dest=dest,
            nargs="+",
            metavar="X",
            help=f"{law} {gain} values, comma- or space-separated (default {default})",
        )
    p.add_argument("--laws", nargs="+", metavar="LAW", help=f"laws to sweep (default {','.join(SWEEP_LAWS)})")
    p.add_argument(
        "--n",
        **count(1, 30, "initial states per grid point", MAX_STATES),
        help=f"initial states per grid point (default {d.n}; --quick {QUICK_GRID.n})",
    )
    p.add_argument("--seed", **count(0, 0), help="campaign seed shared by every point (default 0)")
    p.add_argument("--dispersion", choices=DISPERSIONS, help="reading of Table 1's SD row (default sd)")
    p.add_argument("--config", metavar="FILE", help="TOML base configuration (sections as in mss_casadi.model.config)")
    p.add_argument("--store", metavar="FILE", help=f"SQLite sweep file (default {DEFAULT_STORE})")
    add_executor_options(p)
    add_output_options(p, json_help="print the per-point statistics as one JSON object")
    p.set_defaults(func=run)


def _numbers(option: str, values: list[str]) -> tuple[float, ...]:
    out = []
    for x in split_values(values):
        try:
            out.append(float(x))
        except ValueError:
            raise ConfigError(f"{option} {x!r} is not a number; give numbers, e.g. {option} 0.2,0.5") from None
    return tuple(out)


def _sweepable(laws: tuple[str, ...]) -> tuple[str, ...]:
    """The laws with gains to sweep; each other law is skipped with a message (a user law has no gain table).
    None of them: all of them, for the grid's one-line error."""
    if not any(law in SWEEP_LAWS for law in laws):
        return laws
    for law in laws:
        if law not in SWEEP_LAWS:
            why = "no gains" if get_law(law).gains is None else "gains the sweep does not cover"
            print(
                f"mss-casadi sweep: law {law!r} has {why} to sweep; skipped (the sweep covers {', '.join(SWEEP_LAWS)})",
                file=sys.stderr,
            )
    return tuple(law for law in laws if law in SWEEP_LAWS)


def grid_from_args(args) -> SweepGrid:
    """The grid of ``--grid`` / ``--quick`` / the defaults, with the command-line values applied.

    A law of ``--laws`` without gains the sweep covers is skipped with a message on stderr.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi sweep``: ``--grid``, ``--quick``, the value options (one per gain of
        each law with gains: ``--k1``, ``--osg-phi``, ..., ``--<law>-<gain>``), ``--laws``,
        ``--n``, ``--seed``, ``--dispersion``.

    Returns
    -------
    SweepGrid
        The grid with the options given applied.

    Raises
    ------
    ConfigError
        For ``--grid`` with ``--quick``, a value that is not a number, a law that cannot be resolved or
        a grid file that is not valid.
    """
    if args.grid and args.quick:
        raise ConfigError("--grid and --quick both choose a grid; give one of them")
    grid = load_grid(args.grid) if args.grid else (QUICK_GRID if args.quick else SweepGrid())
    kw: dict = {}
    for names, dest, law, gain in _value_options():
        values = getattr(args, dest, None)
        if values is not None:
            grid = grid.with_gains(law, **{gain: _numbers(names[0], values)})
    if args.laws is not None:
        kw["laws"] = _sweepable(resolve_laws(split_values(args.laws)))
    for name in ("n", "seed", "dispersion"):
        if getattr(args, name) is not None:
            kw[name] = getattr(args, name)
    return grid.with_(**kw) if kw else grid


def _line(r: dict) -> str:
    return (
        f"{r['label']}: fuel {r['mean_fuel_kg']:.2f} kg, p95 |v_td| {r['p95_speed_mps']:.3f} m/s, "
        f"p95 horizontal miss {r['p95_horizontal_miss_m']:.3g} m, terrain hits {r['terrain_hits']}, failures {r['failures']}"
        + (" (on the front)" if r["front"] else " (dominated)" if r["admissible"] else " (not admissible)")
    )


def _print_text(result: study.SweepStudy, store: Path, files: list[Path]) -> None:
    grid, res, stats = result.grid, result.sweep, result.statistics
    print(
        f"sweep: {len(res.points)} gain sets x {grid.n} runs (a_p != 0, seed {grid.seed}, dispersion {grid.dispersion})"
    )
    print(f"store {store}: {res.executed} runs run now, in {res.wall_time_s:.1f} s")
    print(
        "\nPareto front per law (mean fuel, p95 touchdown speed |v|, p95 horizontal miss; "
        "admissible: no failures, the law's fewest terrain hits):\n"
    )
    print(table_markdown(stats, front_only=True, labels=law_labels()))
    for r in stats:
        if r["default"] or r["guaranteed"]:
            print(_line(r))
    bad = sum(r["failures"] for r in stats)
    if bad:
        print(f"\n{bad} runs failed (excluded from the statistics; see the store's reason column)")
    n_front = len(front_rows(stats))
    print(f"\n{n_front} points on the fronts; written: " + ", ".join(str(f) for f in files))


def run(args) -> int:
    """Run (or resume) the sweep, write the trade-off figure and tables, and print the Pareto fronts (or JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi sweep``.

    Returns
    -------
    int
        The exit status: 0, or 1 when a grid point has no mean fuel (every one of its runs failed).
    """
    base = config_from_args(args, seed=False)  # first: its [laws] table may name --laws; --seed is the campaign's
    grid = grid_from_args(args)
    store = Path(args.store) if args.store else DEFAULT_STORE
    out = out_dir(args.out, args.command)
    result = study.run(
        base, grid=grid, store=store, workers=args.workers, scheduler=args.scheduler, progress=not args.no_progress
    )
    files = study.write(result, out, figures=not args.no_figures)
    if args.json:
        print_json(result.to_dict())
        return 0
    _print_text(result, store, files)
    sys.stdout.flush()
    return 0 if not any(math.isnan(r["mean_fuel_kg"]) for r in result.statistics) else 1
