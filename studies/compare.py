"""The paper's comparison study (Sec. 5.3): both cases, a_p = 0 and a_p != 0.

Writes figures/traj_vel.png/.pdf, figures/traj_vel_aP.png/.pdf and the tables
figures/traj_vel[_aP]_table.md/.csv, and prints the tables.

    python studies/compare.py [OUT_DIR]
"""

from __future__ import annotations

import sys

from mss_casadi.compare import compare_laws, events_markdown, table_markdown, write_tables
from mss_casadi.config import Config
from mss_casadi.plotting.compare import save_comparison_figure


def main(out_dir: str = "figures") -> None:
    for perturbation in (False, True):
        comp = compare_laws(Config(), perturbation=perturbation)
        files = save_comparison_figure(comp, out_dir) + write_tables(comp, out_dir)
        print(table_markdown(comp))
        print(events_markdown(comp))
        print("wrote " + ", ".join(str(f) for f in files) + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:2])
