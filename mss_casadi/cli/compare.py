"""``mss-casadi compare``: MSS-OTALG, aug. OSG and OTALG from one initial state (the paper's Sec. 5.3).

Prints the comparison table (with the paper's single-run values where it
gives them) and the event times, and writes ``traj_vel[_aP].png/.pdf`` and
``traj_vel[_aP]_table.md/.csv`` into the output folder.
"""

from __future__ import annotations

from mss_casadi.analyses.compare import COMPARE_LAWS, events_markdown, table_markdown
from mss_casadi.cli.common import (
    add_out_option,
    add_scenario_args,
    add_tf_option,
    config_from_args,
    out_dir,
    print_json,
)
from mss_casadi.laws.userlaws import check_laws, resolve_laws
from mss_casadi.studies import compare


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="the paper's comparison of MSS-OTALG, aug. OSG and OTALG", description=__doc__)
    add_scenario_args(p)
    add_tf_option(p)
    p.add_argument(
        "--laws",
        nargs="+",
        metavar="LAW",
        help=f"laws, comma- or space-separated (default "
        f"{','.join(COMPARE_LAWS)}); a user law as FILE.py:NAME or package.module:NAME",
    )
    p.add_argument("--osg-phi", type=float, metavar="PHI", help="aug. OSG sliding gain Phi_OSG [m/s^2]")
    p.add_argument("--osg-c", type=float, metavar="C", help="aug. OSG Zhang penalty weight c")
    p.add_argument("--osg-d", type=float, metavar="D", help="aug. OSG Zhang penalty length d [m]")
    p.add_argument("--osg-eps", type=float, metavar="EPS", help="aug. OSG boundary-layer width [m/s]")
    add_out_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = config_from_args(args)
    osg = {k: getattr(args, f"osg_{k}") for k in ("phi", "c", "d", "eps") if getattr(args, f"osg_{k}") is not None}
    if osg:
        cfg = cfg.with_(aug_osg=osg)
    from mss_casadi.cli.montecarlo import split_values

    laws = resolve_laws(split_values(args.laws)) or COMPARE_LAWS  # after the configuration: its [laws] table
    check_laws(laws, cfg)
    out = out_dir(args.out, args.command)
    result = compare.run(cfg, perturbations=None, laws=laws, progress=True)
    files = compare.write(result, out)
    (comp,) = result.comparisons
    if args.json:
        d = comp.to_dict()
        d["files"] = [str(f) for f in files]
        print_json(d)
    else:
        print(table_markdown(comp))
        print(events_markdown(comp))
        print("wrote " + ", ".join(str(f) for f in files))
    return 1 if result.failed else 0
