"""
Flying over a map
=================

MSS-OTALG flown to a landing site on a real elevation map: matplotlib's sample DEM of the Jacksboro
fault, Tennessee (USGS, 3 arc-seconds), converted to a local frame in metres centred on the map. The
law flies the map's nested-step envelope around the site from the paper's nominal initial state, and
the ground of the run is the map itself: contact with it is found between the samples
(:doc:`/maps` has the details). The command line
flies the same: ``mss-casadi simulate --terrain FILE --site X Y``; ``examples/fly_over_map.py``
flies it to a site of your choice and writes the figure.
"""

# %%
# Name the map and the site in ``[terrain]``: ``resolve_terrain`` reads the map (the geographic DEM
# converted to metres), reduces the map around the site to at most four square steps that are nowhere
# below the ground, and gives one barrier exponent per step (the paper's first for the first step,
# its second for the others). The law flies those steps; the ground of the run is the map.
import matplotlib.cbook
import matplotlib.pyplot as plt

from mss_casadi import Config, simulate
from mss_casadi.model.barriers import check_config
from mss_casadi.model.mapsite import map_site, resolve_terrain
from mss_casadi.plotting.terrainmap import map_flight_figure

dem = matplotlib.cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)
site = (224.5440364513414, 647.293650515299)  # a local high point of the map
cfg = resolve_terrain(Config().with_(terrain={"map": str(dem), "site": site}))
ms = map_site(cfg.terrain)
t = cfg.terrain
print(f"site at {ms.site_height_m:.1f} m above sea level; map {ms.tmap.shape[1]} x {ms.tmap.shape[0]} points")
print(f"envelope: heights {t.heights} m above the site, widths {t.widths} m, exponents {cfg.barrier.lambdas}")

# %%
# Fly from the paper's nominal initial state. Both checks refuse a start inside the envelope or a
# flight region off the map, with the fix.
check_config(cfg)
ms.check_region(cfg.scenario.r0)
res = simulate("mss-otalg", cfg)
s = res.summary
print(f"outcome {s.status}, fuel {s.fuel_used_kg:.2f} kg, touchdown at {s.touchdown_time_s:.1f} s")
print(f"smallest height above the map {s.min_terrain_clearance_m:.3f} m (the touchdown altitude is 0.05 m)")
print(f"smallest height above the map outside the landing pad {s.min_step_clearance_m:.1f} m")
print(f"ground slope under the lander at touchdown {ms.slope_deg(res.trajectory.r[-1]):.1f} deg")

# %%
# The figure: (a) the highest ground within each distance of the site and the steps flown over it,
# (b) the map from above with the ground track (zoomed in the inset), (c) the map and the flight in
# 3-D. Heights are above the site.
fig = map_flight_figure(ms, res)
plt.show()
