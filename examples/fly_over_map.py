"""MSS-OTALG flown to a landing site on a real elevation map, and drawn over it (docs/maps.md).

    python examples/fly_over_map.py [--site X Y] [--out DIR]

The map is matplotlib's sample DEM ``jacksboro_fault_dem.npz`` (USGS 3-arc-second DEM of the Jacksboro fault,
Tennessee; it ships with matplotlib), converted to a local frame in metres centred on the map. The law flies the
map's nested-step envelope around the site from the paper's nominal initial state, as
``mss-casadi simulate --terrain FILE --site X Y`` does, with the map as the ground (contact with it is found
inside the integrator, between the samples), and the figure (:func:`mss_casadi.plotting.terrainmap.plot_map_flight`) is written to DIR/fly_over_map.png and .pdf.
The site must be a local high point of the map (the default one is); the coordinates are the map's, in metres.
"""

from __future__ import annotations

import argparse
import sys

import matplotlib.cbook

from mss_casadi.errors import ConfigError
from mss_casadi.integrate.simulate import simulate
from mss_casadi.model.barriers import check_config
from mss_casadi.model.config import Config
from mss_casadi.model.mapsite import map_site, resolve_terrain
from mss_casadi.plotting.terrainmap import plot_map_flight

#: A local high point of the DEM (a grid node of its local frame) from which the nominal state lands.
DEFAULT_SITE = (224.5440364513414, 647.293650515299)


def fly(site_xy, law: str = "mss-otalg"):
    """Fly ``law`` to ``site_xy`` on the DEM; returns the MapSite and the SimulationResult."""
    dem = matplotlib.cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)
    # [terrain] map and site: the law flies the map's envelope (one barrier exponent per step), the ground is the
    # map; resolve_terrain refuses a site without a landing pad (the ground rising at the site) with a nearby one
    cfg = resolve_terrain(Config().with_(terrain={"map": str(dem), "site": tuple(site_xy)}))
    check_config(cfg)  # the initial state must be outside the envelope
    ms = map_site(cfg.terrain)
    ms.check_region(cfg.scenario.r0)  # the flight's region must be on the map
    return ms, simulate(law, cfg)


def main(argv=None) -> int:
    """Parse the arguments, fly, print the outcome and write the figure."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--site",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        default=DEFAULT_SITE,
        help="landing site in the map's local frame [m] (default: %(default)s)",
    )
    p.add_argument("--out", default="results", metavar="DIR", help="folder of the figure (default: results/)")
    args = p.parse_args(argv)
    try:
        ms, res = fly(tuple(args.site))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    s = res.summary
    print(f"site ({ms.site[0]:.2f}, {ms.site[1]:.2f}) m at {ms.site_height_m:.2f} m above sea level")
    print(f"envelope heights {list(ms.terrain.heights)} m, widths {list(ms.terrain.widths)} m")
    print(
        f"status {s.status}, fuel {s.fuel_used_kg:.2f} kg, smallest height above the map {s.min_terrain_clearance_m:.3f} m"
    )
    for f in plot_map_flight(ms, res, f"{args.out}/fly_over_map"):
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
