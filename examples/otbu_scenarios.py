"""The online terrain barrier update (OTBU) on the authors' scenario and on a two-hill canyon (docs/otbu.md).

    python examples/otbu_scenarios.py

(1) The authors' scenario (their ``main.py``: r0 = (704, 145, 721) m, v0 = (-55.9, 22.9, -83.8) m/s, site
    (453, 786, 145) m, t_f by their rule: the energy-optimal t_go plus 20 s, ``--tf quartic``) over a synthetic
    map of comparable relief: ``synthetic:3`` with 5 m RMS roughness and a hill 79 m above the site where their
    orbital highest point is, (272, -205) m from the site; the site is moved to the nearest local high point.
    MSS-OTALG on the map's step envelope against MSS-OTALG and OTALG with OTBU.
(2) A canyon: hills 200 m and 190 m high at (350, +60) and (350, -60) m, the lander coming in low from the
    east between them: OTBU with one peak (the authors') against OTBU with three.

Each line: law, outcome, fuel [kg], smallest height above the map [m], touchdown speed [m/s].
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from mss_casadi import Config, simulate
from mss_casadi.lcvx.autotf import resolve_tf
from mss_casadi.model.mapsite import high_site_near, resolve_terrain
from mss_casadi.model.published import OTBU_SCENARIO
from mss_casadi.model.synthetic import synthetic_map


def _line(law: str, cfg: Config) -> str:
    s = simulate(law, cfg).summary
    speed = float(np.linalg.norm(s.final_velocity_mps))
    return f"  {law:<20} {s.status:<8} {s.fuel_used_kg:8.2f} kg  {s.min_terrain_clearance_m:8.2f} m  {speed:6.2f} m/s"


def authors_scenario(folder: Path) -> list[str]:
    """Part (1): the lines of the table."""
    r0 = tuple(float(a) for a in np.subtract(OTBU_SCENARIO["r0"], OTBU_SCENARIO["site"]))  # in the site's frame
    tmap = synthetic_map(3, roughness_m=5.0, mesas=((272.0, -205.0, 60.0, 79.0, 120.0),))
    site = high_site_near(tmap, (0.0, 0.0), 20.0)
    path = folder / "authors_relief.npz"
    np.savez(path, z=tmap.z, x=tmap.x, y=tmap.y)
    cfg = resolve_terrain(
        Config().with_(
            terrain={"map": str(path), "site": site},
            scenario={"r0": r0, "v0": OTBU_SCENARIO["v0"], "t_f": "quartic"},
        )
    )
    lines = [f"(1) the authors' scenario, site {site} m, t_f = {resolve_tf('ogl', cfg).scenario.t_f:.2f} s (quartic)"]
    for law in ("mss-otalg", "mss-otalg-otbu", "mss-otalg-otbu-k3", "otalg-otbu"):
        lines.append(_line(law, resolve_tf(law, cfg)))
    return lines


def canyon(folder: Path) -> list[str]:
    """Part (2): the lines of the table."""
    x = np.arange(-1000.0, 1001.0, 5.0)
    X, Y = np.meshgrid(x, x)
    z = np.zeros_like(X)
    for cy, h in ((60.0, 200.0), (-60.0, 190.0)):
        rr = np.hypot(X - 350.0, Y - cy)
        z += np.where(rr < 80.0, h * np.cos(np.pi * rr / 160.0) ** 2, 0.0)
    path = folder / "canyon.npz"
    np.savez(path, z=z, x=x, y=x)
    # the law flies OTBU's barriers, not the envelope: [terrain] steps are a 1 m placeholder under the map
    cfg = Config().with_(
        terrain={"map": str(path), "site": (0.0, 0.0), "heights": (1.0,), "widths": (990.0,)},
        barrier={"lambdas": (20.0,)},
        scenario={"r0": (900.0, 0.0, 200.0), "v0": (-60.0, 0.0, -20.0), "t_f": 25.0},
    )
    return ["(2) the canyon"] + [_line(law, cfg) for law in ("mss-otalg-otbu", "mss-otalg-otbu-k3")]


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        for line in authors_scenario(Path(tmp)) + canyon(Path(tmp)):
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
