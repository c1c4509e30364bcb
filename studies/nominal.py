"""Nominal example of Sec. 5.2: run MSS-OTALG from the paper's nominal state, print the events
next to the paper's, and write Figs. bigPlot, barrierPlot and abs_pi to figures/.

    python studies/nominal.py [--perturbation] [--out DIR]
"""

import sys

from mss_casadi.cli import main

if __name__ == "__main__":
    sys.exit(main(["nominal", *sys.argv[1:]]))
