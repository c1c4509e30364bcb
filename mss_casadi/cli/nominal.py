"""``mss-casadi nominal``: the nominal example of Sec. 5.2 and its figures (bigPlot, barrierPlot, abs_pi)."""

from __future__ import annotations

import math

from .common import add_scenario_args, config_from_args, figures_dir, print_json
from .simulate import format_summary


def add_parser(sub) -> None:
    p = sub.add_parser("nominal", help="the paper's nominal MSS-OTALG example and its figures", description=__doc__)
    add_scenario_args(p)
    p.add_argument("--out", metavar="DIR", default="figures", help="output folder for the figures (default figures/)")
    p.add_argument("--json", action="store_true", help="print the summary and event times as JSON")
    p.add_argument(
        "--compare-rules",
        action="store_true",
        help="also run every vertical-barrier rule and print the narrative's events side by side",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..nominal import event_table, nominal_study
    from ..plotting.nominal import plot_abs_pi, plot_barriers, plot_big

    cfg = config_from_args(args)
    out = figures_dir(args.out)
    study = nominal_study(cfg)
    files = plot_big(study, out / "bigPlot") + plot_barriers(cfg, out / "barrierPlot")
    b = cfg.barrier
    files += plot_abs_pi(out / "abs_pi", b.l1[0], b.l2[0], b.l3[0])
    rows = event_table(study)
    if args.json:
        print_json(
            {
                "summary": study.result.summary.to_dict(),
                "events": [{"event": e, "measured_s": m, "paper_s": p} for e, m, p in rows],
                "manoeuvres": [m.__dict__ for m in study.manoeuvres],
                "figures": [str(f) for f in files],
            }
        )
        return 0
    print(format_summary(study.result.summary))
    print()
    w = max(len(e) for e, _, _ in rows)
    print(f"{'event':<{w}}  measured [s]  paper [s]")
    for e, m, p in rows:
        ps = "-" if math.isnan(p) else f"{p:.1f}"
        print(f"{e:<{w}}  {m:12.1f}  {ps:>9}")
    print("\ndominant divert manoeuvres (Definition 1):")
    for m in study.manoeuvres:
        print(f"  axis {m.axis}: {m.begin:6.1f} s -> {m.end:6.1f} s, peak |divert| {m.peak_divert:.2f} m/s^2")
    if args.compare_rules:
        print("\n" + rule_comparison(cfg))
    print("\nwrote " + ", ".join(str(f) for f in files))
    return 0


def rule_comparison(cfg) -> str:
    """Events of the nominal run under each vertical-barrier rule, next to the paper's (README, deviation 5)."""
    from ..config import VERTICAL_RULES
    from ..nominal import event_table, nominal_study

    tables = {rule: event_table(nominal_study(cfg.with_(barrier={"vertical_rule": rule}))) for rule in VERTICAL_RULES}
    names = [e for e, _, _ in tables[VERTICAL_RULES[0]]]
    for rule in VERTICAL_RULES[1:]:
        names += [e for e, _, _ in tables[rule] if e not in names]
    w = max(len(e) for e in names)
    lines = [f"{'event [s]':<{w}}  " + "  ".join(f"{r:>9}" for r in VERTICAL_RULES) + "      paper"]
    for e in names:
        vals = []
        paper = float("nan")
        for rule in VERTICAL_RULES:
            row = {k: (m, p) for k, m, p in tables[rule]}.get(e, (float("nan"), float("nan")))
            vals.append(row[0])
            paper = row[1] if not math.isnan(row[1]) else paper
        ps = "-" if math.isnan(paper) else f"{paper:.1f}"
        lines.append(f"{e:<{w}}  " + "  ".join(f"{v:9.1f}" for v in vals) + f"  {ps:>9}")
    return "\n".join(lines)
