"""Gain trade-off study (issue: the paper describes the k1/k2 and Phi_OSG trade-offs but shows no curve).

    python studies/sweep.py [--out DIR] [any other option of `mss-casadi sweep`]

Runs the default grid (MSS-OTALG k1 x k2 x Lambda x eps, aug. OSG Phi_OSG x eps,
30 initial states under a_p != 0) through the sweep store results/sweep.sqlite
(running it again reuses every stored run), and writes figures/tradeoff_pareto.*
and the front tables figures/tradeoff_front.{md,csv} and tradeoff_points.{md,csv}.
"""

import sys

from mss_casadi.cli import main


def run(argv: list[str]) -> int:
    return main(["sweep", *argv])


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:]))
