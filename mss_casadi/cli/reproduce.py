"""``mss-casadi reproduce``: every figure and table of the paper, next to the published values, in one run."""

from __future__ import annotations

from mss_casadi.cli.common import (
    add_out_option,
    add_scenario_args,
    add_workers_option,
    config_from_args,
    count,
    out_dir,
)
from mss_casadi.outputs import DEFAULT_OUT

#: Wall time of ``reproduce --quick`` from a fresh clone on 2 free cores: 338 s with an empty compile cache (27 models
#: compiled), 251 s with the models compiled; the terrain step is 145 and 118 s of it (README).
QUICK_TIME = "about 6 min on 2 free cores the first time (it compiles 27 models), 4 min after"
#: Wall time of ``reproduce --steps paper`` (the full-size paper steps) from a fresh clone on 2 free cores with an
#: empty compile cache: 101 s (nominal 6, compare 9, montecarlo 62, checks 22; 4 models compiled; README).
PAPER_TIME = "about 2 min on 2 free cores"


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce every figure and table of the paper", description=__doc__)
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a smaller run (n = 30 Monte Carlo states, 10 gap states, fewer check points): {QUICK_TIME}",
    )
    add_out_option(
        p,
        "output folder (default results/reproduce/; its campaign stores go to results/, where montecarlo, gap and "
        "realism find them; with --out DIR the stores are in DIR too; figures/ holds the committed full run: "
        "--out figures)",
    )
    add_workers_option(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bars (each step's start and end is printed)")
    p.add_argument(
        "--steps",
        nargs="+",
        metavar="STEP",
        help="run only these steps, keeping the other steps' sections of the run in --out "
        "(refused if that run had other --quick, --seed or configuration); 'paper': the paper's figures and tables "
        f"only (nominal, compare, montecarlo, checks: {PAPER_TIME})",
    )
    add_scenario_args(p, seed=False, state=False)
    p.add_argument(
        "--seed",
        **count(0, 0),
        help="one seed for every step that draws: the nominal and comparison runs' thrust errors, the "
        "campaign (Monte Carlo and gap) and the checks' random points (default: the configuration's "
        "scenario.seed, 0, for the runs, 0 for the campaign, 6 for the checks)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from mss_casadi.studies.reproduce import STEPS, expand_steps, reproduce

    cfg = config_from_args(args)
    out = out_dir(args.out, args.command)
    manifest = reproduce(
        cfg,
        out,
        quick=args.quick,
        workers=args.workers,
        steps=args.steps,
        seed=args.seed,
        progress=not args.no_progress,
        store_dir=None if args.out else DEFAULT_OUT,  # the commands' stores, found by montecarlo, gap and realism
    )
    for name in expand_steps(args.steps) or [s.name for s in STEPS]:
        step = manifest["steps"][name]
        print(f"{name:<12} {step['wall_time_s']:7.1f} s  {len(step['files'])} files")
    print(f"report: {out / 'report.md'}")
    return 0
