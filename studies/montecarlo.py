"""Monte Carlo study of Sec. 5.3 (Tables 2 and 3, Figs. landingDispersion_0aP and landingDispersion_aP)
under both readings of Table 1's "SD" row (README, deviation 10).

    python studies/montecarlo.py [--out DIR] [any other option of `mss-casadi montecarlo`]

The default reading writes its tables and figures to DIR (default figures/),
the other reading to DIR/dispersion-<reading>/. Each campaign has its own
store under results/, so running the script again resumes or reuses them.
"""

import argparse
import sys
from pathlib import Path

from mss_casadi.campaign import DEFAULT_DISPERSION, DISPERSIONS
from mss_casadi.cli import main


def run(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--out", default="figures")
    args, rest = ap.parse_known_args(argv)
    codes = []
    for reading in sorted(DISPERSIONS, key=lambda r: r != DEFAULT_DISPERSION):
        out = Path(args.out) if reading == DEFAULT_DISPERSION else Path(args.out) / f"dispersion-{reading}"
        print(f"\n=== Table 1 read as {'standard deviations' if reading == 'sd' else 'variances'} "
              f"(--dispersion {reading}) ===", flush=True)
        codes.append(main(["montecarlo", "--dispersion", reading, "--out", str(out), *rest]))
    return max(codes)


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:]))
