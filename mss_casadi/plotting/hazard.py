"""The site's hazard map: slope, roughness and the safe cells around a landing site (``mss-casadi site``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap

from mss_casadi.model.hazard import HazardMap
from mss_casadi.plotting.common import plt, save_figure

__all__ = ["plot_hazard_map"]


def plot_hazard_map(hm: HazardMap, site, report: dict, path_stem) -> list[Path]:
    """Three panels around the site: slope, roughness, safe cells; the site and the nearest safe cell marked.

    Parameters
    ----------
    hm : HazardMap
        The hazard map (:func:`~mss_casadi.model.hazard.hazard_map`).
    site : array_like
        The site (x, y), map coordinates [m].
    report : dict
        :func:`~mss_casadi.model.hazard.site_safety` of the site.
    path_stem : str or Path
        Output path without suffix (``.png`` and ``.pdf`` are written).

    Returns
    -------
    list of Path
        The files written.
    """
    ext = (hm.x[0], hm.x[-1], hm.y[0], hm.y[-1])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)
    panels = (
        (hm.slope_deg, "viridis", f"slope [deg] (limit {hm.slope_max_deg:g})", None),
        (
            np.minimum(hm.roughness_m, 5 * hm.roughness_max_m),
            "magma",
            f"roughness [m] (limit {hm.roughness_max_m:g}; shown up to {5 * hm.roughness_max_m:g})",
            None,
        ),
        (hm.safe.astype(float), ListedColormap(["#c0392b", "#27ae60"]), "safe (green) / hazard (red)", (0, 1)),
    )
    for ax, (data, cmap, title, lim) in zip(axes, panels):
        im = ax.imshow(
            data, origin="lower", extent=ext, cmap=cmap, vmin=lim[0] if lim else None, vmax=lim[1] if lim else None
        )
        if lim is None:
            fig.colorbar(im, ax=ax, shrink=0.85)
        ax.plot(site[0], site[1], "x", color="white" if lim is None else "black", ms=10, mew=2.5, label="site")
        near = report.get("nearest_safe_site")
        if near is not None and not report["safe"]:
            ax.plot(
                near[0],
                near[1],
                "o",
                mfc="none",
                mec="white" if lim is None else "black",
                ms=10,
                mew=2,
                label="nearest safe cell",
            )
        ax.set_title(title)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="upper right", fontsize=8)
    verdict = "safe" if report["safe"] else "unsafe"
    fig.suptitle(
        f"site ({site[0]:g}, {site[1]:g}) m: {verdict} (slope {report['slope_deg']:.1f} deg, roughness "
        f"{report['roughness_m']:.2f} m); {100 * report['safe_fraction']:.1f} % of the square safe; lander footprint "
        f"{hm.footprint_m:g} m"
    )
    return save_figure(fig, path_stem)
