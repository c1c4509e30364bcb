"""``mss-casadi nominal``: the nominal example of Sec. 5.2 and its figures (bigPlot, barrierPlot, abs_pi)."""

from __future__ import annotations

import math

from mss_casadi.cli.common import add_out_option, add_scenario_args, config_from_args, out_dir, print_json
from mss_casadi.cli.simulate import format_summary
from mss_casadi.studies import nominal


def add_parser(sub) -> None:
    p = sub.add_parser("nominal", help="the paper's nominal MSS-OTALG example and its figures", description=__doc__)
    add_scenario_args(p)
    add_out_option(p)
    p.add_argument("--json", action="store_true", help="print the summary and event times as JSON")
    p.add_argument(
        "--compare-rules",
        action="store_true",
        help="also run every vertical-barrier rule and print the narrative's events side by side",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = config_from_args(args)
    out = out_dir(args.out, args.command)
    result = nominal.run(cfg, compare_rules=args.compare_rules and not args.json)
    files = nominal.write(result, out)
    if args.json:
        d = result.to_dict()
        d["figures"] = [str(f) for f in files]
        print_json(d)
        return 0
    d = result.to_dict()
    print(format_summary(result.study.result.summary))
    print()
    rows = d["events"]
    w = max(len(r["event"]) for r in rows)
    print(f"{'event':<{w}}  measured [s]  paper [s]")
    for r in rows:
        ps = "-" if math.isnan(r["paper_s"]) else f"{r['paper_s']:.1f}"
        print(f"{r['event']:<{w}}  {r['measured_s']:12.1f}  {ps:>9}")
    print("\ndominant divert manoeuvres (Definition 1):")
    for m in result.study.manoeuvres:
        print(f"  axis {m.axis}: {m.begin:6.1f} s -> {m.end:6.1f} s, peak |divert| {m.peak_divert:.2f} m/s^2")
    if args.compare_rules:
        print("\n" + nominal.rules_text(result))
    print("\nwrote " + ", ".join(str(f) for f in files))
    return 0
