"""``mss-casadi checks``: symbolic checks of the paper's Lyapunov derivations and the PFTS conditions.

Prints one line per check (or, with ``--json``, a list of objects with at least
name, equation, passed, max_residual). The PFTS conditions along simulated
flights are findings, listed after the checks (``kind`` = "finding" in JSON).
With ``--out DIR`` the Markdown report and the figures go to DIR. Exit status
1 when a check's result differs from what the paper and the documented deviations (docs/deviations.md) say.
"""

from __future__ import annotations

from mss_casadi.analyses.checks import CHECKS, finding_rows, text_lines
from mss_casadi.cli.common import MAX_CVODES_STATES, config_from_args, count, out_dir, print_json, real
from mss_casadi.studies import checks as study
from mss_casadi.studies.checks import MAX_SAMPLES


def add_parser(sub) -> None:
    p = sub.add_parser(
        "checks", help="symbolic checks of the stability derivations (Theorems 1-3)", description=__doc__
    )
    p.add_argument("--config", metavar="FILE", help="TOML configuration file (sections as in mss_casadi.model.config)")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of text")
    p.add_argument(
        "--out", metavar="DIR", help="write checks.md and the figures (PNG + PDF) to DIR (default: print only)"
    )
    p.add_argument(
        "--samples",
        **count(10, 2000, "random points per check", MAX_SAMPLES),
        default=2000,
        help=f"random points per check, at most {MAX_SAMPLES:,} (default 2000)",
    )
    p.add_argument("--seed", **count(0, 6), default=6, help="seed of the random points (default 6)")
    p.add_argument("--only", nargs="+", metavar="NAME", help=f"run only these checks, from {list(CHECKS)}")
    p.add_argument("--no-pfts", action="store_true", help="skip the PFTS evaluation along simulated flights")
    p.add_argument(
        "--states",
        **count(0, 6, "Table 1 states", MAX_CVODES_STATES),
        default=6,
        help="Table 1 initial states for the PFTS evaluation (default 6)",
    )
    p.add_argument(
        "--p1", **real(2.0, lo=1.0, what="Lemma 2 needs p1 > 1"), help="PFTS constant p1 > 1 (default: best of a scan)"
    )
    p.add_argument(
        "--theta", **real(0.5, lo=0.0, hi=1.0), help="PFTS constant theta in (0, 1) (default: best of a scan)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = config_from_args(args)
    res = study.run(
        cfg,
        samples=args.samples,
        seed=args.seed,
        names=args.only,
        pfts=not args.no_pfts,
        n_states=args.states,
        p1=args.p1,
        theta=args.theta,
        progress=not args.json,
    )
    if args.out:
        study.write(res, out_dir(args.out, args.command))
    if args.json:
        print_json([r.to_dict() for r in res.results] + (finding_rows(res.evaluation) if res.evaluation else []))
    else:
        print("\n".join(text_lines(res.results, res.evaluation)))
        if args.out:
            print(f"\nreport and figures written to {args.out}")
    return 0 if res.all_as_expected else 1
