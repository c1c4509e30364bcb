"""``mss-casadi reproduce``: every figure and table of the paper, next to the published values, in one run."""

from __future__ import annotations

from .common import add_scenario_args, config_from_args, figures_dir


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce every figure and table of the paper", description=__doc__)
    p.add_argument("--quick", action="store_true", help="a smaller Monte Carlo campaign (n = 30): a few minutes")
    p.add_argument("--out", metavar="DIR", default="results", help="output folder (default results/)")
    p.add_argument("--workers", type=int, help="worker processes for the campaign (default: all cores)")
    p.add_argument("--steps", nargs="+", metavar="STEP", help="run only these steps")
    add_scenario_args(p, state=False)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..errors import ConfigError
    from ..reproduce import STEPS, reproduce

    names = [s.name for s in STEPS]
    for s in args.steps or []:
        if s not in names:
            raise ConfigError(f"unknown step {s!r}; steps: {names}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers} must be >= 1; give a positive count or omit it for all cores")
    out = figures_dir(args.out)
    manifest = reproduce(config_from_args(args), out, quick=args.quick, workers=args.workers, steps=args.steps)
    for name, step in manifest["steps"].items():
        print(f"{name:<12} {step['wall_time_s']:7.1f} s  {len(step['files'])} files")
    print(f"report: {out / 'report.md'}")
    return 0
