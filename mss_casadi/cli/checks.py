"""``mss-casadi checks``: symbolic checks of the paper's Lyapunov derivations and the PFTS conditions.

Prints one line per check (or, with ``--json``, a list of objects with at least
name, equation, passed, max_residual). The PFTS conditions along simulated
flights are findings, listed after the checks (``kind`` = "finding" in JSON).
With ``--out DIR`` the Markdown report and the figures go to DIR. Exit status
1 when a check's result differs from what the paper and the README deviations say.
"""

from __future__ import annotations

from pathlib import Path

from ..checks import CHECKS, evaluate_pfts, markdown_report, run_checks
from ..errors import ConfigError
from .common import config_from_args, figures_dir, print_json


def add_parser(sub) -> None:
    p = sub.add_parser("checks", help="symbolic checks of the stability derivations (Theorems 1-3)", description=__doc__)
    p.add_argument("--config", metavar="FILE", help="TOML configuration file (sections as in mss_casadi.config)")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of text")
    p.add_argument("--out", metavar="DIR", help="write checks.md and the figures (PNG + PDF) to DIR")
    p.add_argument("--samples", type=int, default=2000, help="random points per check (default 2000)")
    p.add_argument("--seed", type=int, default=6, help="seed of the random points (default 6)")
    p.add_argument("--only", nargs="+", metavar="NAME", help=f"run only these checks, from {list(CHECKS)}")
    p.add_argument("--no-pfts", action="store_true", help="skip the PFTS evaluation along simulated flights")
    p.add_argument("--states", type=int, default=6, help="Table 1 initial states for the PFTS evaluation (default 6)")
    p.add_argument("--p1", type=float, help="PFTS constant p1 > 1 (default: best of a scan)")
    p.add_argument("--theta", type=float, help="PFTS constant theta in (0, 1) (default: best of a scan)")
    p.set_defaults(func=run)


def finding_rows(ev) -> list[dict]:
    """One JSON object per (run, condition): passed = the condition holds at every sample on every axis."""
    rows = []
    for s in ev.summaries():
        for name in ("phi_initial", "L", "M"):
            c = s["conditions"][name]
            rows.append({
                "name": f"pfts[{s['label']}, k1={s['k1']:g}, k2={s['k2']:g}].{name}",
                "equation": {"phi_initial": "Phi_i(initial)", "L": "L", "M": "M"}[name],
                "kind": "finding",
                "passed": c["all_axes_fraction"] == 1.0,
                "max_residual": None,
                "fraction_holds": {a: c[a]["fraction_holds"] for a in "xyz"},
                "violated": {a: c[a]["violated"] for a in "xyz"},
            })
        rows.append({
            "name": f"pfts[{s['label']}, k1={s['k1']:g}, k2={s['k2']:g}].settling",
            "equation": "settlingTimeComps",
            "kind": "finding",
            "passed": all(s["axes"][a]["enters_residual_set_within_bound"] for a in "xyz"),
            "max_residual": None,
            "p1": s["p1"],
            "theta": s["theta"],
            "axes": s["axes"],
        })
    return rows


def run(args) -> int:
    if args.samples < 10:
        raise ConfigError(f"--samples = {args.samples} must be >= 10; e.g. 2000")
    if args.states < 0:
        raise ConfigError(f"--states = {args.states} must be >= 0; e.g. 6")
    cfg = config_from_args(args)
    results = run_checks(cfg, samples=args.samples, seed=args.seed, names=args.only)
    ev = None
    if not args.no_pfts:
        ev = evaluate_pfts(cfg, n_states=args.states, p1=args.p1, theta=args.theta, progress=not args.json)
    if args.out:
        from ..plotting.checks import write_check_figures

        out = figures_dir(args.out)
        figs = write_check_figures(results, ev, out)
        text = markdown_report(results, ev, [p.name for p in figs if p.suffix == ".png"])
        (Path(out) / "checks.md").write_text(text, encoding="utf-8")
    if args.json:
        print_json([r.to_dict() for r in results] + (finding_rows(ev) if ev else []))
    else:
        w = max(len(r.name) for r in results)
        for r in results:
            verdict = "holds" if r.passed else "fails"
            note = "" if r.as_expected else "   <-- UNEXPECTED"
            print(f"{r.name:<{w}}  ({r.equation})  {verdict:5s} (expected {'holds' if r.expected else 'fails'})  "
                  f"max rel. residual {r.max_residual:.2e}{note}")
        if ev:
            print(f"\nPFTS along simulated flights (findings), p1 = {ev.p1:g}, theta = {ev.theta:g}:")
            for s in ev.summaries():
                frac = {n: "/".join(f"{s['conditions'][n][a]['fraction_holds']:.2f}" for a in "xyz") for n in ("phi_initial", "L", "M")}
                ent = "/".join("yes" if s["axes"][a]["enters_residual_set_within_bound"] else "no" for a in "xyz")
                print(f"  {s['label']:<18s} k1={s['k1']:g} k2={s['k2']:g} {s['status']:<7s} "
                      f"Phi_i(initial) {frac['phi_initial']}  L {frac['L']}  M {frac['M']}  "
                      f"in residual set within T bound: {ent}")
        if args.out:
            print(f"\nreport and figures written to {args.out}")
    return 0 if all(r.as_expected for r in results) else 1
