"""Study: symbolic checks of the paper's stability derivations and the PFTS conditions along flights.

Writes ``figures/checks.md`` (each check, its equation, the result and the
residual; the PFTS findings) and the figures ``figures/checks_*.png|pdf``.

    python studies/checks.py [--out figures] [--samples 2000] [--states 6]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mss_casadi.checks import evaluate_pfts, markdown_report, run_checks
from mss_casadi.config import Config
from mss_casadi.plotting.checks import write_check_figures


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="figures")
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--states", type=int, default=6)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = Config()
    results = run_checks(cfg, samples=args.samples)
    ev = evaluate_pfts(cfg, n_states=args.states)
    figs = write_check_figures(results, ev, out)
    (out / "checks.md").write_text(markdown_report(results, ev, [p.name for p in figs if p.suffix == ".png"]), encoding="utf-8")
    print(f"wrote {out / 'checks.md'} and {len(figs)} figure files")
    return 0 if all(r.as_expected for r in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
