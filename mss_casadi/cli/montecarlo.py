"""``mss-casadi montecarlo``: the paper's Monte Carlo campaigns (Tables 2 and 3, box plots), resumable.

Runs every selected law on the same ``--n`` initial states drawn from Table 1,
under a_p = 0 and a_p != 0, stores each run in SQLite as it finishes (running
the same command again resumes), then prints Tables 2 and 3 next to the
paper's values and the paired t-test, and writes the tables (Markdown, LaTeX,
CSV) and the box plots to ``--out``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from mss_casadi.campaign.spec import DEFAULT_DISPERSION, DISPERSIONS, INTEGRATORS, CampaignConfig
from mss_casadi.campaign.stats import CASE_TEXT, TABLE_NUMBERS, paired_test_line, table_markdown
from mss_casadi.cli.common import (
    MAX_STATES,
    add_flight_args,
    add_out_option,
    add_tf_option,
    add_vehicle_args,
    add_workers_option,
    config_from_args,
    count,
    out_dir,
    print_json,
)
from mss_casadi.integrate.fastsim import DEFAULT_STEPS_PER_PERIOD
from mss_casadi.laws.builtin import LAWS
from mss_casadi.laws.registry import law_labels
from mss_casadi.laws.userlaws import resolve_laws
from mss_casadi.studies import montecarlo as study

__all__ = ["add_parser", "run", "split_values", "add_executor_options", "add_output_options"]


def split_values(values: list[str] | None) -> list[str] | None:
    """The items of a comma- and/or space-separated ``nargs="+"`` option (None when it was not given).

    Parameters
    ----------
    values : list of str or None
        The option's words, e.g. ``["ogl,otalg", "mss_otalg"]``; None when not given.

    Returns
    -------
    list of str or None
        The non-empty items, stripped, e.g. ``["ogl", "otalg", "mss_otalg"]``; None for None.
    """
    if values is None:
        return None
    return [x.strip() for v in values for x in v.split(",") if x.strip()]


def add_executor_options(p) -> None:
    """Add --workers and --scheduler of the campaign executor (shared with the sweep command).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    add_workers_option(p)
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")


def add_output_options(p, *, json_help: str) -> None:
    """Add --out, --no-figures, --no-progress and --json (shared with the sweep command).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    json_help : str
        Help text of --json (what the command prints as JSON).
    """
    add_out_option(p)
    p.add_argument("--no-figures", action="store_true", help="write the tables but not the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help=json_help)


def run_grid_study(args, study_module, grid, default_store: Path, print_text) -> int:
    """Run (or resume) a study of a grid of campaigns in one store (realism, terrain), write it, print it or JSON.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments: the base configuration's options, ``--laws``, ``--store``, ``--out``, the
        executor's and the output options.
    study_module : module
        The study (:mod:`mss_casadi.studies`): its ``run``, ``write`` and the result's ``to_dict``.
    grid : object
        The study's grid (``grid=`` of its ``run``).
    default_store : pathlib.Path
        The store unless ``--store`` names one.
    print_text : callable
        ``print_text(result, store, files)``: the text output.

    Returns
    -------
    int
        The exit status: 0, or 1 when no record has a mean fuel (no run landed safely).
    """
    base = config_from_args(args, seed=False)  # first: its [laws] table; --seed is the campaign's
    store = Path(args.store) if args.store else default_store
    out = out_dir(args.out, args.command)
    result = study_module.run(
        base,
        grid=grid,
        laws=split_values(args.laws),
        store=store,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    files = study_module.write(result, out, figures=not args.no_figures)
    if args.json:
        print_json(result.to_dict())
        return 0
    print_text(result, store, files)
    sys.stdout.flush()
    return 0 if not all(math.isnan(r["mean_fuel_kg"]) for r in result.statistics) else 1


def add_parser(sub) -> None:
    """Register the ``montecarlo`` command and its options.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of the ``mss-casadi`` parser.
    """
    p = sub.add_parser(
        "montecarlo", help="Monte Carlo campaign: Tables 2 and 3, box plots, t-test", description=__doc__
    )
    p.add_argument(
        "--n",
        **count(1, 300, "initial states", MAX_STATES),
        default=300,
        help=f"number of initial states, at most {MAX_STATES:,} (default 300)",
    )
    p.add_argument(
        "--seed", **count(0, 0), default=0, help="campaign seed (initial states and thrust errors; default 0)"
    )
    p.add_argument(
        "--laws",
        nargs="+",
        metavar="LAW",
        help=f"laws, comma- or space-separated (default all: {','.join(LAWS)}); "
        "a user law as FILE.py:NAME or package.module:NAME",
    )
    p.add_argument(
        "--cases", nargs="+", metavar="CASE", help="zero (a_p = 0) and/or perturbed (a_p != 0); default both"
    )
    p.add_argument(
        "--dispersion",
        choices=DISPERSIONS,
        default=DEFAULT_DISPERSION,
        help=f"reading of Table 1's SD row: standard deviations or variances (default {DEFAULT_DISPERSION})",
    )
    p.add_argument("--integrator", choices=INTEGRATORS, default="fast", help="fast (compiled RK4, default) or cvodes")
    p.add_argument(
        "--steps-per-period",
        **count(1, DEFAULT_STEPS_PER_PERIOD, "RK4 steps per 0.1 s period"),
        default=DEFAULT_STEPS_PER_PERIOD,
        help=f"RK4 steps per 0.1 s output period of the fast integrator (default {DEFAULT_STEPS_PER_PERIOD})",
    )
    add_executor_options(p)
    p.add_argument(
        "--chunk",
        **count(1, 32, "runs per task"),
        help="runs per task (default 32 with the fast integrator, 4 with cvodes)",
    )
    p.add_argument("--store", metavar="FILE", help="SQLite store (default results/montecarlo-<campaign id>.sqlite)")
    p.add_argument("--config", metavar="FILE", help="TOML configuration file (sections as in mss_casadi.model.config)")
    p.add_argument("--no-thrust-error", action="store_true", help="turn the +-5 %% per-axis thrust error off")
    add_vehicle_args(p)
    add_tf_option(p)
    add_flight_args(p)
    add_output_options(p, json_help="print the statistics as one JSON object")
    p.set_defaults(func=run)


def study_options(args) -> dict:
    """The keyword arguments of :func:`mss_casadi.studies.montecarlo.run` that define the campaign."""
    return {
        "cfg": config_from_args(args, seed=False),  # --seed is the campaign's (it draws every run's seed)
        "n": args.n,
        "seed": args.seed,
        "laws": resolve_laws(split_values(args.laws)),  # after the configuration: its [laws] table may name them
        "cases": split_values(args.cases),
        "dispersion": args.dispersion,
        "integrator": args.integrator,
        "steps_per_period": args.steps_per_period,
    }


def campaign_from_args(args) -> CampaignConfig:
    return study.campaign_config(**study_options(args))


def _print_text(result: study.MonteCarloStudy, store: Path, files: list[Path]) -> None:
    ccfg, res = result.config, result.campaign
    reasons = {}
    for r in res.rejected:
        reasons[r.reason] = reasons.get(r.reason, 0) + 1
    print(
        f"campaign {ccfg.campaign_id}: n = {ccfg.n}, seed = {ccfg.seed}, dispersion = {ccfg.dispersion}, "
        f"integrator = {ccfg.integrator}"
    )
    print(f"store {store}: {len(res.rows)} runs ({res.executed} run now, in {res.wall_time_s:.1f} s)")
    print(f"rejected initial-state draws: {len(res.rejected)}" + (f" {reasons}" if reasons else ""))
    for case in ccfg.cases:
        print(f"\nTable {TABLE_NUMBERS[case]} ({CASE_TEXT[case]}): mean (sd), measured and paper\n")
        print(table_markdown(result.statistics, case, law_labels()))
    for case in ccfg.cases:
        print(f"{case}: {paired_test_line(result.tests[case], case)}")
    print("\nwritten: " + ", ".join(str(f) for f in files))


def run(args) -> int:
    """Run (or resume) the campaign, write the tables and box plots, and print Tables 2-3 and the t-test.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi montecarlo``.

    Returns
    -------
    int
        The exit status, 0.
    """
    options = study_options(args)
    ccfg = study.campaign_config(**options)
    store = Path(args.store) if args.store else ccfg.default_store()
    out = out_dir(args.out, args.command)
    result = study.run(
        **options,
        store=store,
        workers=args.workers,
        scheduler=args.scheduler,
        chunk=args.chunk,
        progress=not args.no_progress,
    )
    files = study.write(result, out, figures=not args.no_figures)
    if args.json:
        print_json(result.statistics)
        return 0
    _print_text(result, store, files)
    sys.stdout.flush()
    return 0
