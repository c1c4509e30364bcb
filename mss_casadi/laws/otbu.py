"""Barriers regenerated in flight from the map under the lander: the authors' online terrain barrier update (OTBU).

Basar & Ghosh's next work flies MSS-OTALG with its barriers rho_x, rho_y, rho_z regenerated in flight from a
height map of the ground under the lander ("Algorithm 1: Adaptive Terrain-safe Landing Algorithm", their
public code zeeshanbasar/atla_unity_implementation, README section 3.5; parameters in
:data:`~mss_casadi.model.published.OTBU_PARAMETERS`). Here, in the site's frame (the site r_f at the origin):

* **Sensor** (:func:`local_map`): a down-looking map of ``resolution`` x ``resolution`` points (their Unity
  camera's 100 x 100) on a square under the lander of half-width ``h tan(fov / 2)``, h the height above the
  ground under it (at least :data:`MIN_FOOTPRINT_M`), heights from the terrain map (bilinear), optionally with
  Gaussian height noise.
* **Peaks** (:func:`find_peaks`): the H-maxima transform of the local map with threshold alpha
  (``skimage.morphology.h_maxima``), the centroids of its regional maxima (``skimage.measure.regionprops``'
  values, taken for all regions at once) and
  their heights, highest first: r_peak is the first. A local map with no maximum of depth alpha gives its
  highest point.
* **Barriers** (:func:`otbu_barriers`): every update interval (Delta t_1 within Theta of the site, Delta t_2
  beyond), the vertical barrier rho_z = r_Hz + delta from the orbital highest point r_H while r_z - r_Hz > delta,
  else r_peak,z + delta, and the barrier point b = r_H or r_peak accordingly; per horizontal axis nu the
  power-law curve of order m through b and the site, ``rho_nu = sign(b_nu) (i r_z + j)^(1/m)`` with
  ``i = |b_nu|^m / b_z``, ``j = |b_nu|^m - i b_z`` (:func:`lateral_barrier`, their formulas with r_f = 0), and
  no lateral barrier on an axis where b_nu = 0 (their "canyon" case, rho = infinity) or where b is not above
  the site. r_H is the map's highest point within the flight's region (:func:`orbital_high_point`), not a
  guess (their code hard-codes one).
* **Beyond one peak**: with ``peaks = k`` the k highest peaks each give their barrier point; the vertical
  barrier is the highest of theirs, the lateral divert terms of the k curves add up, so a hill on either side
  of the approach repels the lander (with k = 1, the authors' algorithm).
* **Command** (:func:`otbu_command_function`): the base law's own command (MSS-OTALG or OTALG, through
  :func:`~mss_casadi.laws.registry.law_outputs`, the same terms as the built-in laws) with d = r - rho and the
  divert term of eq. (p_i) (:func:`~mss_casadi.model.barriers.divert_term`) with the OTBU constants.

The law is a discrete-time controller (:meth:`~mss_casadi.laws.registry.Law.from_controller`) called at
1 / Delta t_1 = 20 Hz, its barriers updated when their interval is due, the command held between calls; the
authors evaluate the command continuously between barrier updates (a difference of the held command only).
Registered by :func:`register_otbu_laws` as ``mss-otalg-otbu``, ``otalg-otbu`` (one peak, the authors')
and ``mss-otalg-otbu-k3`` (three peaks). Over a configuration without a map the paper's steps are the map,
rasterised at 5 m (:func:`~mss_casadi.model.envelope.steps_as_map`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.laws.registry import Law, law_names, law_outputs, register_law
from mss_casadi.model.barriers import divert_term
from mss_casadi.model.config import Config
from mss_casadi.model.envelope import steps_as_map
from mss_casadi.model.mapsite import MapSite, map_site
from mss_casadi.model.published import OTBU_PARAMETERS
from mss_casadi.model.terrainmap import TerrainMap

__all__ = [
    "MIN_FOOTPRINT_M",
    "OTBUOptions",
    "local_map",
    "find_peaks",
    "lateral_barrier",
    "orbital_high_point",
    "otbu_barriers",
    "otbu_command_function",
    "OTBUController",
    "OTBU_LAWS",
    "register_otbu_laws",
]

#: Smallest half-width of the sensor's footprint [m] (near the ground a footprint of a few metres sees no peak).
MIN_FOOTPRINT_M = 20.0
#: Distance standing in for "no lateral barrier" on an axis (the divert term there is below 1e-17 m/s^2).
_NO_BARRIER_M = 1e6


@dataclass(frozen=True)
class OTBUOptions:
    """The OTBU law's options: the authors' parameters (:data:`~mss_casadi.model.published.OTBU_PARAMETERS`),
    the sensor and the number of peaks.

    Parameters
    ----------
    delta_m : float
        Safety margin delta of the vertical barrier [m] (95.5).
    theta_m : float
        Switching distance Theta [m] (1000): updates every ``dt_near_s`` within it, ``dt_far_s`` beyond.
    dt_near_s, dt_far_s : float
        Update intervals Delta t_1, Delta t_2 [s] (0.05, 0.1).
    alpha_m : float
        H-maxima threshold alpha [m] (10).
    order : float
        Barrier order m (0.5).
    l1, l2, l3 : float
        Divert constants of eq. (p_i), every axis (1, 9500, 500).
    fov_deg : float
        The sensor's field of view [deg] (90: a footprint as wide as twice the height; our choice).
    resolution : int
        Points per side of the sensor's map (100, the authors' Unity grid).
    noise_sd_m : float
        Standard deviation of the sensor's height noise [m] (0: none; ALHAT's hazard detection assumes 5 cm
        3-sigma DEM noise, i.e. 0.0167 m).
    peaks : int
        Peaks that set barriers (1: the authors').
    """

    delta_m: float = OTBU_PARAMETERS["delta_m"]
    theta_m: float = OTBU_PARAMETERS["theta_m"]
    dt_near_s: float = OTBU_PARAMETERS["dt_near_s"]
    dt_far_s: float = OTBU_PARAMETERS["dt_far_s"]
    alpha_m: float = OTBU_PARAMETERS["alpha_m"]
    order: float = OTBU_PARAMETERS["order"]
    l1: float = OTBU_PARAMETERS["l1"]
    l2: float = OTBU_PARAMETERS["l2"]
    l3: float = OTBU_PARAMETERS["l3"]
    fov_deg: float = 90.0
    resolution: int = 100
    noise_sd_m: float = 0.0
    peaks: int = 1


# ------------------------------------------------------------------ sensor and peaks
def local_map(ms: MapSite, r, opts: OTBUOptions, rng: np.random.Generator | None = None):
    """The sensor's map under the lander at ``r`` (flight frame): axes x, y (flight frame) and heights (site = 0).

    Parameters
    ----------
    ms : MapSite
        The terrain map and the site.
    r : array_like
        The lander's position in the flight frame [m].
    opts : OTBUOptions
        ``fov_deg``, ``resolution``, ``noise_sd_m``.
    rng : numpy.random.Generator or None, optional
        The noise's generator (needed when ``noise_sd_m`` > 0).

    Returns
    -------
    tuple of numpy.ndarray
        ``(x, y, z)``: x (n,), y (n,) [m] in the flight frame, z (n, n) [m] relative to the site, ``z[i, j]`` at
        ``(x[j], y[i])``; points off the map are left out (the footprint clipped to the map).
    """
    r = np.asarray(r, dtype=float)
    x0, x1, y0, y1 = ms.tmap.bounds
    sx, sy = ms.site
    px, py = float(np.clip(sx + r[0], x0, x1)), float(np.clip(sy + r[1], y0, y1))
    ground = float(ms.tmap.height(px, py)) - ms.site_height_m
    half = max(float(r[2]) - ground, MIN_FOOTPRINT_M) * math.tan(math.radians(opts.fov_deg) / 2)
    n = opts.resolution
    xs = np.clip(np.linspace(px - half, px + half, n), x0, x1)
    ys = np.clip(np.linspace(py - half, py + half, n), y0, y1)
    xs, ys = np.unique(xs), np.unique(ys)
    z = ms.tmap.height(xs[None, :], ys[:, None]) - ms.site_height_m
    if opts.noise_sd_m > 0:
        if rng is None:
            raise ConfigError("OTBU sensor noise needs a random generator (rng)")
        z = z + rng.normal(0.0, opts.noise_sd_m, z.shape)
    return xs - sx, ys - sy, z


def find_peaks(x, y, z, alpha: float, k: int = 1) -> np.ndarray:
    """The ``k`` highest peaks of a height map: centroids of the H-maxima regions (threshold ``alpha``).

    Parameters
    ----------
    x, y : numpy.ndarray
        Axes of the map [m] (``z[i, j]`` at ``(x[j], y[i])``).
    z : numpy.ndarray
        Heights [m].
    alpha : float
        H-maxima threshold [m]: maxima less than alpha above their surroundings are suppressed.
    k : int, optional
        Peaks to return (default 1).

    Returns
    -------
    numpy.ndarray
        Shape (m, 3), m <= k: (x, y, z) of each peak, highest first (z the height at the centroid's cell, as the
        authors take it). A map without a maximum of depth alpha gives its highest point.

    Examples
    --------
    >>> x = y = np.arange(0.0, 50.0, 1.0)
    >>> z = 30.0 * np.exp(-((x[None, :] - 10) ** 2 + (y[:, None] - 40) ** 2) / 20.0)
    >>> find_peaks(x, y, z, alpha=10.0).round(1).tolist()
    [[10.0, 40.0, 30.0]]
    """
    from skimage.measure import label
    from skimage.morphology import h_maxima

    z = np.asarray(z, dtype=float)
    regions = _centroids(label(h_maxima(z, alpha)))
    regions.sort(key=lambda c: -z[c[2], c[3]])  # highest first, ties in label order (a stable sort)
    out = [
        (float(np.interp(col, np.arange(x.size), x)), float(np.interp(row, np.arange(y.size), y)), float(z[i, j]))
        for row, col, i, j in regions[:k]
    ]
    if not out:
        top = np.unravel_index(int(np.argmax(z)), z.shape)
        out.append((float(x[top[1]]), float(y[top[0]]), float(z[top])))
    return np.array(out, dtype=float)


def _centroids(labels: np.ndarray) -> list[tuple[float, float, int, int]]:
    """Each labelled region's centroid (row, col) and its cell, in label order: ``regionprops``' values, bit for bit.

    ``skimage.measure.regionprops`` builds an object per region (about 40 us each; a rough map's sensor view has
    dozens of regions at every update). Its centroid is the mean over axis 0 of the region's (row, col) pairs as
    floats in raster order; this takes the same pairs in the same order and the same mean, for every region at
    once.
    """
    flat = labels.ravel()
    cells = np.flatnonzero(flat)
    if cells.size == 0:
        return []
    lab = flat[cells]
    cells = cells[np.argsort(lab, kind="stable")]  # by label, raster order within each
    ends = np.cumsum(np.bincount(lab)[1:])
    coords = np.column_stack(np.divmod(cells, labels.shape[1])).astype(float)
    out = []
    for seg in np.split(coords, ends[:-1]):
        row, col = seg.mean(axis=0)
        out.append((float(row), float(col), int(row), int(col)))  # the centroid's cell (the authors' int(centroid))
    return out


def orbital_high_point(ms: MapSite) -> np.ndarray:
    """r_H: the highest point of the map within the flight's region (the largest square around the site on it).

    Parameters
    ----------
    ms : MapSite
        The map and the site.

    Returns
    -------
    numpy.ndarray
        (x, y, z) in the flight frame [m], z relative to the site.
    """
    m, (sx, sy), room = ms.tmap, ms.site, ms.room_m
    jx = np.flatnonzero(np.abs(m.x - sx) <= room)
    iy = np.flatnonzero(np.abs(m.y - sy) <= room)
    sub = np.asarray(m.z)[np.ix_(iy, jx)]
    i, j = np.unravel_index(int(np.argmax(sub)), sub.shape)
    return np.array([m.x[jx[j]] - sx, m.y[iy[i]] - sy, sub[i, j] - ms.site_height_m])


# ------------------------------------------------------------------ Algorithm 1
def lateral_barrier(b_nu: float, b_z: float, r_z: float, order: float) -> float:
    """rho_nu(r_z): the power-law curve of order m through the barrier point (b_nu, b_z) and the site (0, 0).

    Their formulas with r_f = 0: ``i = |b_nu|^m / b_z``, ``j = |b_nu|^m - i b_z``,
    ``rho_nu = sign(b_nu) (i r_z + j)^(1/m)`` (the base taken as 0 below the site); ``inf`` when b_nu = 0 (the
    canyon case) or b_z <= 0 (a barrier point not above the site bounds nothing).

    Parameters
    ----------
    b_nu, b_z : float
        The barrier point's horizontal coordinate on the axis and its height above the site [m].
    r_z : float
        The lander's height above the site [m].
    order : float
        m (the authors' 0.5).

    Returns
    -------
    float
        rho_nu [m] (signed, flight frame), or ``inf``.

    Examples
    --------
    >>> lateral_barrier(400.0, 200.0, 200.0, 0.5), lateral_barrier(-400.0, 200.0, 100.0, 0.5)
    (400.0, -100.0)
    """
    if b_nu == 0 or b_z <= 0:
        return math.inf
    i = abs(b_nu) ** order / b_z
    j = abs(b_nu) ** order - i * b_z
    return math.copysign(max(i * r_z + j, 0.0) ** (1.0 / order), b_nu)


def otbu_barriers(r, r_h, peaks: np.ndarray, opts: OTBUOptions) -> np.ndarray:
    """The barriers of one update (Algorithm 1, steps 3-4), one column per peak: (rho_x, rho_y, rho_z).

    Parameters
    ----------
    r : array_like
        The lander's position (flight frame) [m].
    r_h : array_like
        The orbital highest point r_H (flight frame) [m].
    peaks : numpy.ndarray
        (k, 3) peaks of the local map, highest first (:func:`find_peaks`).
    opts : OTBUOptions
        delta and the order m.

    Returns
    -------
    numpy.ndarray
        Shape (3, k): per peak the lateral barriers (``inf`` where there is none) and the vertical barrier. While
        the lander is more than delta above r_H every column is r_H's.
    """
    r, r_h = np.asarray(r, dtype=float), np.asarray(r_h, dtype=float)
    points = [r_h] if r[2] - r_h[2] > opts.delta_m else list(np.atleast_2d(peaks))
    cols = []
    for b in points:
        cols.append([lateral_barrier(b[0], b[2], r[2], opts.order), lateral_barrier(b[1], b[2], r[2], opts.order)])
        cols[-1].append(b[2] + opts.delta_m)
    return np.array(cols, dtype=float).T


# ------------------------------------------------------------------ the command
@functools.lru_cache(maxsize=16)
def otbu_command_function(base: str, cfg: Config, k: int, opts: OTBUOptions) -> ca.Function:
    """``a_cmd(t, r, v, m, rho, on)``: the base law's command with the barriers ``rho`` (3 x k) of OTBU.

    ``on`` (3 x k) is 1 where a barrier exists (0: no lateral barrier on that axis). d = r - rho per peak; the
    lateral divert terms of the peaks add up, the vertical one is that of the highest rho_z (eq. (p_i) with the
    OTBU constants). The law's terms are those of ``base`` (:func:`~mss_casadi.laws.registry.law_outputs`).

    Parameters
    ----------
    base : str
        The law whose command is flown with these barriers (``mss-otalg`` or ``otalg``).
    cfg : Config
        The run's configuration (its gains, t_f, planet).
    k : int
        Peaks (columns of ``rho``).
    opts : OTBUOptions
        The divert constants.

    Returns
    -------
    casadi.Function
    """
    t, m = ca.SX.sym("t"), ca.SX.sym("m")
    r, v = ca.SX.sym("r", 3), ca.SX.sym("v", 3)
    rho, on = ca.SX.sym("rho", 3, k), ca.SX.sym("on", 3, k)
    l1, l2, l3 = opts.l1, opts.l2, opts.l3
    p_xy = ca.DM.zeros(2)
    for j in range(k):
        d_xy = ca.if_else(on[:2, j] > 0, r[:2] - rho[:2, j], _NO_BARRIER_M)
        p_xy = p_xy + divert_term(d_xy, l1, l2, l3)
    rho_z = rho[2, 0]
    for j in range(1, k):
        rho_z = ca.if_else(on[2, j] > 0, ca.fmax(rho_z, rho[2, j]), rho_z)
    d = ca.vertcat(ca.if_else(on[:2, 0] > 0, r[:2] - rho[:2, 0], _NO_BARRIER_M), r[2] - rho_z)
    p = ca.vertcat(p_xy, divert_term(d[2], l1, l2, l3))
    a = law_outputs(base, cfg, t, r, v, m, d, p)["a_cmd"]
    return ca.Function("otbu_command", [t, r, v, m, rho, on], [a], ["t", "r", "v", "m", "rho", "on"], ["a_cmd"])


def _map_of(cfg: Config) -> MapSite:
    """The run's map and site: ``[terrain] map``, or the paper's steps rasterised at 5 m around the origin."""
    if cfg.terrain.map is not None:
        return map_site(cfg.terrain)
    return _steps_site(cfg.terrain.heights, cfg.terrain.widths)


@functools.lru_cache(maxsize=8)
def _steps_site(heights: tuple, widths: tuple) -> MapSite:
    from mss_casadi.model.config import Terrain

    terrain = Terrain(heights=heights, widths=widths)
    tmap: TerrainMap = steps_as_map(terrain, resolution_m=5.0)
    return MapSite(spec=tmap.source, tmap=tmap, site=(0.0, 0.0), site_height_m=0.0, terrain=terrain)


class OTBUController:
    """The OTBU law as a discrete-time controller: ``obj(t, r, v, m) -> a_cmd`` at 1 / Delta t_1.

    Parameters
    ----------
    cfg : Config
        The run's configuration (numeric t_f).
    base : str
        The law flown with the online barriers (``mss-otalg`` or ``otalg``).
    opts : OTBUOptions
        Parameters, sensor and number of peaks.
    """

    def __init__(self, cfg: Config, base: str, opts: OTBUOptions) -> None:
        if isinstance(cfg.scenario.t_f, str):
            raise ConfigError(f"OTBU needs a numeric t_f, got {cfg.scenario.t_f!r}; resolve it first")
        self.cfg, self.base, self.opts = cfg, base, opts
        self.site = _map_of(cfg)
        self.r_h = orbital_high_point(self.site)
        self.command = otbu_command_function(base, cfg, opts.peaks, opts)
        self.rate_hz = 1.0 / opts.dt_near_s
        self.updates = 0
        self.reset()

    def reset(self) -> None:
        """Before a flight: no barriers yet (the first call updates them), the noise's generator re-seeded."""
        self.t_last = -math.inf
        self.rho = np.zeros((3, self.opts.peaks))
        self.on = np.zeros((3, self.opts.peaks))
        self.rng = np.random.default_rng(self.cfg.scenario.seed)
        self.updates = 0

    def _update(self, r) -> None:
        o = self.opts
        x, y, z = local_map(self.site, r, o, self.rng if o.noise_sd_m > 0 else None)
        rho = otbu_barriers(r, self.r_h, find_peaks(x, y, z, o.alpha_m, o.peaks), o)
        k = rho.shape[1]
        self.rho = np.zeros((3, o.peaks))
        self.on = np.zeros((3, o.peaks))
        fin = np.isfinite(rho)
        self.rho[:, :k] = np.where(fin, rho, 0.0)
        self.on[:, :k] = fin
        self.updates += 1

    def __call__(self, t: float, r, v, m: float) -> np.ndarray:
        due = self.opts.dt_near_s if float(np.linalg.norm(r)) < self.opts.theta_m else self.opts.dt_far_s
        if t - self.t_last >= due - 1e-9:
            self.t_last = t
            self._update(r)
        a = self.command(t, r, v, m, self.rho, self.on)
        return np.asarray(a, dtype=float).ravel()


#: (name, base law, peaks, label, colour) of the registered OTBU laws.
OTBU_LAWS = (
    ("mss-otalg-otbu", "mss-otalg", 1, "MSS-OTALG + OTBU", "tab:red"),
    ("otalg-otbu", "otalg", 1, "OTALG + OTBU", "tab:pink"),
    ("mss-otalg-otbu-k3", "mss-otalg", 3, "MSS-OTALG + OTBU (3 peaks)", "tab:brown"),
)


def register_otbu_laws() -> None:
    """Register :data:`OTBU_LAWS` by name (once per process; a name taken already is left as it is)."""
    for name, base, k, label, color in OTBU_LAWS:
        if name in law_names():
            continue
        opts = dataclasses.replace(OTBUOptions(), peaks=k)
        factory = functools.partial(OTBUController, base=base, opts=opts)
        register_law(
            Law.from_controller(
                name,
                factory,
                label=label,
                color=color,
                description=f"{base} with barriers regenerated online from the map (Basar & Ghosh's OTBU, {k} peak(s))",
                source="built-in (mss_casadi.laws.otbu)",
            )
        )
