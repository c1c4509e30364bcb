"""Is the landing site safe? Deterministic hazard detection at the lander's scale, as ALHAT's.

ALHAT's deterministic hazard detection (as implemented in the public kentotomita/pydem, ``HazardDetection/dhd.py``):
at each cell a plane is fitted by least squares to the ground under a lander of diameter d_l; the cell is safe when
the plane's slope is at most theta_crit and the roughness, the largest height of the ground above the plane under
the lander, at most r_crit. The defaults are theirs: d_l = 10 m, theta_crit = 10 deg, r_crit = 0.2 m
(:data:`HAZARD_DEFAULTS`). Here the footprint is the square of side d_l centred on the cell (the grid points in it),
and at least the 3 x 3 neighbourhood on a map coarser than the lander (a plane needs three points): on such a
map the check is at the map's scale, not the lander's, and says so (:attr:`HazardMap.footprint_m`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.terrainmap import TerrainMap
from mss_casadi.validate import positive, vector

__all__ = ["HAZARD_DEFAULTS", "HazardMap", "hazard_map", "site_safety"]

#: pydem's deterministic hazard detection defaults: lander diameter [m], largest slope [deg], largest roughness [m].
HAZARD_DEFAULTS = {"lander_diameter_m": 10.0, "slope_max_deg": 10.0, "roughness_max_m": 0.2}


@dataclass(frozen=True)
class HazardMap:
    """Slope, roughness and safety of the cells around a point of a map.

    Attributes
    ----------
    x, y : numpy.ndarray
        The cells' map coordinates [m] (``slope_deg[i, j]`` at ``(x[j], y[i])``).
    slope_deg : numpy.ndarray
        Slope of the plane fitted under the lander [deg].
    roughness_m : numpy.ndarray
        Largest height of the ground above that plane under the lander [m].
    safe : numpy.ndarray
        ``slope_deg <= slope_max_deg`` and ``roughness_m <= roughness_max_m``.
    footprint_m : float
        Side of the square footprint used [m] (the lander's diameter, or 3 cells on a coarser map).
    slope_max_deg, roughness_max_m : float
        The limits.
    """

    x: np.ndarray
    y: np.ndarray
    slope_deg: np.ndarray
    roughness_m: np.ndarray
    safe: np.ndarray
    footprint_m: float
    slope_max_deg: float
    roughness_max_m: float


def _fit_planes(z: np.ndarray, dx: float, dy: float, h: int):
    """Least-squares planes over the (2h+1)^2 windows of z (valid cells only): slopes (gx, gy) and residual max."""
    ny, nx = z.shape
    oy, ox = np.mgrid[-h : h + 1, -h : h + 1]
    u, w = (ox * dx).ravel(), (oy * dy).ravel()
    # the window's design matrix is the same everywhere: [1, u, w]; its pseudo-inverse gives the three coefficients
    A = np.column_stack([np.ones_like(u), u, w])
    P = np.linalg.pinv(A)  # (3, k)
    win = np.lib.stride_tricks.sliding_window_view(z, (2 * h + 1, 2 * h + 1)).reshape(ny - 2 * h, nx - 2 * h, -1)
    coef = win @ P.T  # (ny', nx', 3)
    resid = win - coef @ A.T
    return coef[..., 1], coef[..., 2], resid.max(axis=-1)


def hazard_map(
    tmap: TerrainMap,
    center,
    radius_m: float = 100.0,
    *,
    lander_diameter_m: float = HAZARD_DEFAULTS["lander_diameter_m"],
    slope_max_deg: float = HAZARD_DEFAULTS["slope_max_deg"],
    roughness_max_m: float = HAZARD_DEFAULTS["roughness_max_m"],
) -> HazardMap:
    """The hazard map of the cells within ``radius_m`` (infinity norm) of ``center`` (map coordinates).

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    center : array_like
        The point (x, y) [m] in the map's coordinates.
    radius_m : float, optional
        Half-width of the square examined [m] (default 100).
    lander_diameter_m, slope_max_deg, roughness_max_m : float, optional
        The lander's diameter and the limits (:data:`HAZARD_DEFAULTS`).

    Returns
    -------
    HazardMap

    Raises
    ------
    ConfigError
        A limit that is not positive, or a square off the map.

    Examples
    --------
    >>> x = np.arange(0.0, 101.0, 1.0)
    >>> tilt = TerrainMap(0.1 * x[None, :] + 0.0 * x[:, None], x, x)  # 5.7 deg everywhere
    >>> hm = hazard_map(tilt, (50.0, 50.0), 10.0)
    >>> round(float(hm.slope_deg.max()), 2), bool(hm.safe.all())
    (5.71, True)
    """
    cx, cy = vector("hazard centre", center, 2)
    radius = positive("hazard radius_m", radius_m)
    d_l = positive("lander_diameter_m", lander_diameter_m)
    s_max, r_max = positive("slope_max_deg", slope_max_deg), positive("roughness_max_m", roughness_max_m)
    dx, dy = tmap.spacing
    h = max(1, math.ceil(d_l / 2 / min(dx, dy) - 1e-9))  # half-width in cells, the footprint at least d_l
    x0, x1, y0, y1 = tmap.bounds
    jx = np.flatnonzero(np.abs(tmap.x - cx) <= radius + h * dx)
    iy = np.flatnonzero(np.abs(tmap.y - cy) <= radius + h * dy)
    if jx.size < 2 * h + 1 or iy.size < 2 * h + 1:
        raise ConfigError(
            f"hazard map around ({cx:g}, {cy:g}) m: the square of half-width {radius:g} m is off the map "
            f"(x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m); choose a point on the map"
        )
    z = np.asarray(tmap.z)[np.ix_(iy, jx)]
    gx, gy, rough = _fit_planes(z, dx, dy, h)
    slope = np.degrees(np.arctan(np.hypot(gx, gy)))
    return HazardMap(
        x=tmap.x[jx[h:-h]],
        y=tmap.y[iy[h:-h]],
        slope_deg=slope,
        roughness_m=rough,
        safe=(slope <= s_max) & (rough <= r_max),
        footprint_m=float((2 * h) * min(dx, dy)),
        slope_max_deg=s_max,
        roughness_max_m=r_max,
    )


def site_safety(tmap: TerrainMap, site, radius_m: float = 100.0, **limits) -> dict:
    """The site's slope, roughness and safety, the safe fraction around it and the nearest safe cell.

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    site : array_like
        The site (x, y) [m], map coordinates.
    radius_m : float, optional
        Half-width of the square around the site examined [m] (default 100).
    **limits
        ``lander_diameter_m``, ``slope_max_deg``, ``roughness_max_m`` (:func:`hazard_map`).

    Returns
    -------
    dict
        ``site``, ``slope_deg``, ``roughness_m``, ``safe`` (at the cell nearest the site), ``safe_fraction``
        (of the square), ``nearest_safe_site`` ((x, y) or None) and its ``nearest_safe_distance_m``,
        ``footprint_m`` and the limits.
    """
    hm = hazard_map(tmap, site, radius_m, **limits)
    sx, sy = vector("site", site, 2)
    i, j = int(np.argmin(np.abs(hm.y - sy))), int(np.argmin(np.abs(hm.x - sx)))
    iy, jx = np.nonzero(hm.safe)
    nearest, dist = None, math.nan
    if iy.size:
        d = np.hypot(hm.x[jx] - sx, hm.y[iy] - sy)
        k = int(np.argmin(d))
        nearest, dist = (float(hm.x[jx[k]]), float(hm.y[iy[k]])), float(d[k])
    return {
        "site": [sx, sy],
        "slope_deg": float(hm.slope_deg[i, j]),
        "roughness_m": float(hm.roughness_m[i, j]),
        "safe": bool(hm.safe[i, j]),
        "safe_fraction": float(hm.safe.mean()),
        "nearest_safe_site": list(nearest) if nearest else None,
        "nearest_safe_distance_m": dist,
        "footprint_m": hm.footprint_m,
        "slope_max_deg": hm.slope_max_deg,
        "roughness_max_m": hm.roughness_max_m,
        "radius_m": float(radius_m),
    }
