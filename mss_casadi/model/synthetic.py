"""Seeded synthetic planetary terrain, as a :class:`~mss_casadi.model.terrainmap.TerrainMap`.

:func:`synthetic_map` builds a square height map centred on the landing site (0, 0) from published statistical
models of a cratered, rocky, rough planetary surface, plus optional mesas and the paper's nested square steps.
Every component is drawn from its own child stream of ``numpy.random.SeedSequence(seed)`` through
``Generator(PCG64(...))``, so a map is a pure function of its options, and switching one component off leaves the
others as they were. All components are *added* to the ground (no cookie-cutter erasure of older craters).

Components and the source of each number (each source is cited beside its number below):

* **Craters.** Cumulative size-frequency distribution ``N(>= D) = c (D / 1 km)^-b`` per km^2 between
  ``crater_diameters = (d_min, d_max)``: a truncated Pareto law, positions uniform. The slope ``b = 2``
  is the slope of small fresh craters on Mars and the Moon (Hartmann; Neukum's production function is
  steeper, ~3, below ~1 km, so 2 is a conservative middle). The default density ``c = 0.077`` km^-2 is 5 % of
  geometric saturation ``N = 1.54 D^-2`` (Gault 1970, hexagonal packing), the order of the empirical
  saturation equilibrium of Hartmann (1984, Icarus 60) of a few per cent of geometric: a densely cratered,
  old plain. Both the 1.54 and the few per cent are readings from the literature as quoted, not checked
  against the papers here. Profile of a fresh simple crater of diameter ``D = 2R`` (Pike 1977 for lunar fresh
  simple craters: depth rim-to-floor ``d = 0.196 D^1.010``, rim height ``h = 0.036 D^1.014`` in km, taken
  here as the ratios :data:`CRATER_DEPTH_RATIO` = 0.2 and :data:`CRATER_RIM_RATIO` = 0.04): a paraboloid bowl
  ``z = h - d + d (r/R)^2`` for ``r <= R`` (floor ``d - h = 0.16 D`` below the plain, rim crest ``h`` at
  ``r = R``), and outside the rim an ejecta blanket decaying as ``(r/R)^-3`` (the exponent of McGetchin,
  Settle & Head 1973, ejecta thickness ``t = 0.14 R^0.74 (r/R)^-3``), shifted and rescaled to reach 0 at
  :data:`EJECTA_REACH` = 5 radii so the profile is continuous and has a finite footprint
  (``h ((R/r)^3 - 5^-3) / (1 - 5^-3)``). Craters whose footprint misses the map are dropped; those centred
  off the map but reaching it are kept. Craters narrower than 2 grid cells are drawn but not stamped (they
  would alias to single-cell noise). The largest default crater, 500 m (about 120 m from rim to floor),
  gives a relief of the order of the ~100-200 m of the HiRISE DTM of the authors' scene (ESP_029122_2065,
  a reading of their r_H and r_f, not a published number).
* **Rocks.** Golombek & Rapp (1997): the cumulative fractional area covered by rocks of diameter >= D [m] is
  ``F_k(D) = k exp(-q(k) D)``, ``q(k) = 1.79 + 0.152 / k``, so the number density is
  ``n(D) = -F_k'(D) / (pi D^2 / 4) = 4 k q exp(-q D) / (pi D^2)`` per m^2 per m. Rocks are drawn from it
  (exactly, by rejection from a ``D^-2`` law) down to the grid resolution and up to where ``F_k`` has fallen
  by ``e^-30``; each is a hemisphere of height ``D/2`` (rock height about half the diameter, Golombek & Rapp)
  standing on the ground. Rocks narrower than 2 grid cells are drawn but not stamped. The default ``k = 0.05``
  is of the few per cent of the Mars landing sites (Golombek & Rapp 1997: VL1 ~7 %, Pathfinder ~19 %, the
  typical Mars surface ~5-8 % from thermal inertia; readings as quoted, check the paper). On a 2 m grid the
  rocks ``F_k`` allows are almost all narrower than 4 m, so they appear only on sub-metre grids.
* **Roughness.** A fractional Brownian surface by spectral synthesis: white Gaussian noise (random phases
  and Rayleigh amplitudes) filtered in the Fourier domain by ``f^-(H+1)``, so the power spectrum is
  ``f^-(2H+2)``, zero mean, scaled to the RMS height ``roughness_m`` over the map; it is periodic over the map.
  The default ``H = 0.8`` is within the 0.7-0.9 of planetary surfaces at metre-kilometre scales (notes; the
  MOLA analyses of Mars find Hurst exponents of that order). The default RMS height of 10 m gives RMS slopes
  of ~2 deg at 100 m baselines (measured on the default map's roughness alone), below the 5 deg at 100 m
  limit met by the MER landing sites (Anderson et al. 2003, JGR 108, MOLA analysis of the MER sites): a
  choice, not a published number.
* **Mesas** (optional): flat-topped plateaus ``(x, y, radius, height)`` with vertical sides, or
  ``(x, y, radius, height, flank)`` with a linear flank of horizontal width ``flank`` outside the radius.
* **Steps** (optional): a :class:`~mss_casadi.model.config.Terrain`, the paper's nested square steps, height
  ``h_j`` where the infinity-norm distance from the site is >= ``w_j`` (the convention of
  :func:`mss_casadi.model.barriers.terrain_height`), so the paper's terrain is the case with everything else off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Terrain
from mss_casadi.model.terrainmap import TerrainMap
from mss_casadi.validate import integer, is_real

__all__ = [
    "SyntheticTerrain",
    "synthetic_map",
    "draw_craters",
    "draw_rocks",
    "crater_profile",
    "rock_fraction",
    "rock_q",
    "fbm_surface",
    "CRATER_DEPTH_RATIO",
    "CRATER_RIM_RATIO",
    "EJECTA_REACH",
    "GEOMETRIC_SATURATION",
    "MAX_GRID_CELLS",
    "MAX_FEATURES",
]

#: Rim-crest-to-floor depth over diameter of a fresh simple crater (Pike 1977: d = 0.196 D^1.010).
CRATER_DEPTH_RATIO = 0.2
#: Rim height above the surrounding plain over diameter (Pike 1977: h = 0.036 D^1.014).
CRATER_RIM_RATIO = 0.04
#: Radius, in crater radii, where the (r/R)^-3 ejecta blanket is brought to zero.
EJECTA_REACH = 5.0
#: Cumulative number of craters >= 1 km per km^2 at geometric saturation, N = 1.54 D^-2 (Gault 1970, as quoted).
GEOMETRIC_SATURATION = 1.54
#: Largest number of grid cells per side (4097 points: ~130 MB per height array).
MAX_GRID_CELLS = 4096
#: Largest expected number of stamped craters, or of stamped rocks, on one map (each is a Python-level stamp).
MAX_FEATURES = 200_000

_KM2 = 1.0e6  # m^2 per km^2


# ------------------------------------------------------------------ validation helpers
def _real(name: str, value: Any, lo: float, hi: float, fix: str, *, lo_open: bool = False) -> float:
    """A finite real number in [lo, hi] (or (lo, hi] with ``lo_open``), else a one-line ConfigError."""
    ok = is_real(value) and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        lb = "(" if lo_open else "["
        raise ConfigError(f"synthetic.{name} = {value!r} must be a number in {lb}{lo:g}, {hi:g}]; {fix}")
    return float(value)


def _tuple_of_reals(name: str, value: Any, sizes: tuple[int, ...], fix: str) -> tuple[float, ...]:
    """A sequence of ``sizes`` finite reals, as a tuple of floats."""
    try:
        items = tuple(value)
    except TypeError:
        items = ()
    if len(items) not in sizes or not all(is_real(v) for v in items):
        want = " or ".join(str(s) for s in sizes)
        raise ConfigError(f"synthetic.{name} = {value!r} must be {want} finite numbers; {fix}")
    return tuple(float(v) for v in items)


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class SyntheticTerrain:
    """Options of a synthetic map (:func:`synthetic_map`); every option is validated on construction.

    Defaults: a 2 km x 2 km Mars-like landing region on a 2 m grid; the module docstring names each source.
    """

    seed: int = 0
    """Seed of ``numpy.random.SeedSequence`` (a non-negative integer); the map's source is ``"synthetic:SEED"``."""
    size_m: float = 2000.0
    """Side of the square map [m], centred on the site (0, 0); a whole multiple of ``resolution_m``."""
    resolution_m: float = 2.0
    """Grid spacing [m] (HiRISE DTMs: 1-2 m posts)."""
    crater_density: float = 0.05 * GEOMETRIC_SATURATION
    """``c`` of ``N(>= D) = c (D / 1 km)^-b`` [km^-2]: 5 % of geometric saturation; 0 switches craters off."""
    crater_slope: float = 2.0
    """Cumulative SFD slope ``b`` (Hartmann: ~2 for small fresh craters), in (0, 5]."""
    crater_diameters: tuple[float, float] = (10.0, 500.0)
    """``(d_min, d_max)`` [m] of the drawn craters, 0 < d_min <= d_max."""
    rock_abundance: float = 0.05
    """Golombek-Rapp total rock abundance ``k`` (area fraction), in [0, 0.5]; 0 switches rocks off."""
    hurst: float = 0.8
    """Hurst exponent ``H`` of the fBm roughness, in (0, 1]."""
    roughness_m: float = 10.0
    """RMS height [m] of the fBm roughness over the map; 0 switches it off."""
    mesas: tuple[tuple[float, ...], ...] = ()
    """Plateaus ``(x, y, radius, height)`` or ``(x, y, radius, height, flank)`` [m]."""
    steps: Terrain | None = None
    """The paper's nested square steps (:class:`~mss_casadi.model.config.Terrain`), or None."""
    craters: tuple[tuple[float, float, float], ...] = ()
    """Extra craters placed by hand, ``(x, y, diameter)`` [m], added to the drawn ones."""

    def __post_init__(self) -> None:
        """Validate every option, store it normalised, and bound the expected feature counts."""
        integer("synthetic.seed", self.seed, 0, "must be an integer >= 0; give a seed such as 0")
        size, res = self._grid_options()
        dens, b, d = self._crater_options()
        k = _real("rock_abundance", self.rock_abundance, 0.0, 0.5, "give the rock area fraction k, e.g. 0.05 (0: none)")
        _real("hurst", self.hurst, 0.0, 1.0, "give a Hurst exponent, e.g. 0.8", lo_open=True)
        _real("roughness_m", self.roughness_m, 0.0, 1.0e4, "give the RMS height in metres, e.g. 10 (0: none)")
        mesas, craters = self._feature_options()
        for name, v in (
            ("seed", int(self.seed)),
            ("size_m", size),
            ("resolution_m", res),
            ("crater_density", dens),
            ("crater_slope", b),
            ("crater_diameters", d),
            ("rock_abundance", k),
            ("hurst", float(self.hurst)),
            ("roughness_m", float(self.roughness_m)),
            ("mesas", mesas),
            ("craters", craters),
        ):
            object.__setattr__(self, name, v)
        self._check_feature_counts()

    def _grid_options(self) -> tuple[float, float]:
        """The grid options: the map side and the spacing, a whole number of cells, at most MAX_GRID_CELLS."""
        size = _real("size_m", self.size_m, 0.0, 1.0e6, "give the map side in metres, e.g. 2000", lo_open=True)
        res = _real(
            "resolution_m",
            self.resolution_m,
            0.0,
            size / 2,
            "give a grid spacing below half the map side, e.g. 2",
            lo_open=True,
        )
        cells = round(size / res)
        if abs(cells * res - size) > 1e-9 * size:
            raise ConfigError(
                f"synthetic.size_m = {size:g} is not a whole multiple of resolution_m = {res:g} (range: n x "
                f"resolution_m); give size_m = {cells * res:g} or a resolution that divides it"
            )
        if cells > MAX_GRID_CELLS:
            raise ConfigError(
                f"synthetic map of {cells} x {cells} cells is above the {MAX_GRID_CELLS} cells per side allowed; "
                f"use a coarser resolution_m (>= {size / MAX_GRID_CELLS:g} m) or a smaller size_m"
            )
        return size, res

    def _crater_options(self) -> tuple[float, float, tuple[float, ...]]:
        """The crater options: the density, the SFD slope and the diameter range."""
        dens = _real(
            "crater_density", self.crater_density, 0.0, 1.0e4, "give craters >= 1 km per km^2, e.g. 0.077 (0: none)"
        )
        b = _real("crater_slope", self.crater_slope, 0.0, 5.0, "give the cumulative SFD slope b, e.g. 2", lo_open=True)
        d = _tuple_of_reals(
            "crater_diameters", self.crater_diameters, (2,), "give (d_min, d_max) in metres, e.g. (10, 500)"
        )
        if not 0 < d[0] <= d[1] <= 1.0e6:
            raise ConfigError(
                f"synthetic.crater_diameters = {self.crater_diameters!r} must satisfy 0 < d_min <= d_max <= 1e6 m; "
                f"give (d_min, d_max) in metres, e.g. (10, 500)"
            )
        return dens, b, d

    def _feature_options(self) -> tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]]:
        """The features: the mesas and the hand-placed craters as tuples of floats, and the steps' type."""
        mesas = tuple(
            _tuple_of_reals(f"mesas[{i}]", m, (4, 5), "give (x, y, radius, height) or (x, y, radius, height, flank)")
            for i, m in enumerate(_sequence("mesas", self.mesas))
        )
        for i, m in enumerate(mesas):
            if m[2] <= 0 or (len(m) == 5 and m[4] < 0):
                raise ConfigError(
                    f"synthetic.mesas[{i}] = {m!r} needs radius > 0 and flank >= 0; give (x, y, radius, height[, flank])"
                )
        craters = tuple(
            _tuple_of_reals(f"craters[{i}]", c, (3,), "give (x, y, diameter) in metres")
            for i, c in enumerate(_sequence("craters", self.craters))
        )
        for i, c in enumerate(craters):
            if c[2] <= 0:
                raise ConfigError(
                    f"synthetic.craters[{i}] = {c!r} needs a diameter > 0; give (x, y, diameter) in metres"
                )
        if self.steps is not None and not isinstance(self.steps, Terrain):
            raise ConfigError(
                f"synthetic.steps = {self.steps!r} must be None or a mss_casadi.model.config.Terrain; "
                f"give e.g. Terrain((500, 1000), (600, 1000))"
            )
        return mesas, craters

    def _check_feature_counts(self) -> None:
        """The expected feature counts: at most MAX_FEATURES stamped craters and as many rocks."""
        n_craters = _expected_craters(self)
        if n_craters > MAX_FEATURES:
            raise ConfigError(
                f"synthetic map would stamp ~{n_craters:.3g} craters, above {MAX_FEATURES}; lower crater_density, "
                f"raise crater_diameters[0] or use a smaller size_m"
            )
        n_rocks = _expected_rocks(self)
        if n_rocks > MAX_FEATURES:
            raise ConfigError(
                f"synthetic map would stamp ~{n_rocks:.3g} rocks, above {MAX_FEATURES}; lower rock_abundance, "
                f"use a coarser resolution_m or a smaller size_m"
            )

    @property
    def cells(self) -> int:
        """Grid cells per side (the map has ``cells + 1`` points per side)."""
        return round(self.size_m / self.resolution_m)


def _sequence(name: str, value: Any) -> tuple[Any, ...]:
    """A tuple of the items of ``value``, else a one-line ConfigError."""
    if isinstance(value, (str, bytes)):
        value = None
    try:
        return tuple(value)
    except TypeError:
        raise ConfigError(f"synthetic.{name} = {value!r} must be a sequence of tuples; give e.g. () for none") from None


def _crater_margin(opts: SyntheticTerrain) -> float:
    """How far off the map [m] a drawn crater can sit and still reach it (its ejecta reach)."""
    return EJECTA_REACH * opts.crater_diameters[1] / 2


def _expected_craters(opts: SyntheticTerrain) -> float:
    """Expected number of drawn craters at least 2 cells wide whose footprint reaches the map (upper bound)."""
    if opts.crater_density == 0:
        return float(len(opts.craters))
    d_lo = max(opts.crater_diameters[0], 2 * opts.resolution_m)
    if d_lo > opts.crater_diameters[1]:
        return float(len(opts.craters))
    side_km = (opts.size_m + 2 * EJECTA_REACH * d_lo / 2) / 1000.0
    b = opts.crater_slope
    per_km2 = opts.crater_density * ((d_lo / 1000.0) ** -b - (opts.crater_diameters[1] / 1000.0) ** -b)
    return per_km2 * side_km**2 + len(opts.craters)


def _expected_rocks(opts: SyntheticTerrain) -> float:
    """Expected number of rocks at least 2 cells wide on the map."""
    if opts.rock_abundance == 0:
        return 0.0
    return _rock_count_per_m2(opts.rock_abundance, 2 * opts.resolution_m) * opts.size_m**2


# ------------------------------------------------------------------ models
def rock_q(k: float) -> float:
    """Golombek-Rapp decay constant ``q(k) = 1.79 + 0.152 / k`` [1/m].

    Parameters
    ----------
    k : float
        Total rock abundance (area fraction), > 0.

    Returns
    -------
    float
        ``q`` [1/m].
    """
    return 1.79 + 0.152 / k


def rock_fraction(k: float, d) -> np.ndarray:
    """Golombek-Rapp cumulative fractional area of rocks of diameter >= ``d``: ``k exp(-q(k) d)``.

    Parameters
    ----------
    k : float
        Total rock abundance (area fraction), > 0.
    d : array_like
        Rock diameters [m].

    Returns
    -------
    numpy.ndarray
        ``F_k(d)``, the shape of ``d``.
    """
    return k * np.exp(-rock_q(k) * np.asarray(d, dtype=float))


def _rock_tail(q: float, a: float) -> float:
    """``int_a^inf exp(-q x) / x^2 dx = exp(-q a) / a - q E1(q a)``."""
    from scipy.special import exp1  # here: scipy.special takes 0.25 s to import (every command's --help)

    return float(math.exp(-q * a) / a - q * exp1(q * a))


def _rock_count_per_m2(k: float, d_min: float) -> float:
    """Number of rocks of diameter >= ``d_min`` per m^2: ``int 4 k q exp(-q D) / (pi D^2) dD``."""
    q = rock_q(k)
    return 4.0 * k * q / math.pi * _rock_tail(q, d_min)


def draw_rocks(rng: np.random.Generator, bounds, k: float, d_min: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rocks of the Golombek-Rapp model over a rectangle: positions uniform, diameters >= ``d_min``.

    The count is Poisson with mean ``area * int_{d_min} n(D) dD``; the diameters are drawn exactly from
    ``n(D) ∝ exp(-q D) / D^2`` on ``[d_min, d_min + 30 / q]`` by rejection from a truncated ``D^-2`` law.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream.
    bounds : tuple of float
        ``(x_min, x_max, y_min, y_max)`` [m] of the rectangle.
    k : float
        Total rock abundance, > 0.
    d_min : float
        Smallest diameter drawn [m], > 0.

    Returns
    -------
    x, y, d : numpy.ndarray
        Centres [m] and diameters [m] of the rocks.
    """
    x0, x1, y0, y1 = (float(v) for v in bounds)
    q = rock_q(k)
    d_max = d_min + 30.0 / q
    mean = 4.0 * k * q / math.pi * (_rock_tail(q, d_min) - _rock_tail(q, d_max)) * (x1 - x0) * (y1 - y0)
    n = int(rng.poisson(mean))
    out = np.empty(0)
    while out.size < n:
        m = max(64, int(1.5 * (n - out.size) * q * d_min) + 64)
        u = rng.random(m)
        d = 1.0 / (1.0 / d_min - u * (1.0 / d_min - 1.0 / d_max))
        keep = rng.random(m) < np.exp(-q * (d - d_min))
        out = np.concatenate([out, d[keep]])
    d = out[:n]
    return rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), d


def draw_craters(
    rng: np.random.Generator, bounds, density: float, slope: float, diameters: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Craters of the cumulative power law ``N(>= D) = density (D / 1 km)^-slope`` per km^2 over a rectangle.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream.
    bounds : tuple of float
        ``(x_min, x_max, y_min, y_max)`` [m]; positions are uniform over it.
    density : float
        Cumulative number of craters >= 1 km per km^2 (the coefficient ``c``), >= 0.
    slope : float
        Cumulative slope ``b`` > 0.
    diameters : tuple of float
        ``(d_min, d_max)`` [m]; the law is truncated to it (a truncated Pareto law).

    Returns
    -------
    x, y, d : numpy.ndarray
        Centres [m] and diameters [m] of the craters.
    """
    x0, x1, y0, y1 = (float(v) for v in bounds)
    d_min, d_max = (float(v) for v in diameters)
    area_km2 = (x1 - x0) * (y1 - y0) / _KM2
    mean = density * ((d_min / 1000.0) ** -slope - (d_max / 1000.0) ** -slope) * area_km2
    n = int(rng.poisson(mean))
    u = rng.random(n)
    d = d_min * (1.0 - u * (1.0 - (d_min / d_max) ** slope)) ** (-1.0 / slope)
    return rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), d


def crater_profile(r, diameter: float) -> np.ndarray:
    """Height [m] of a fresh simple crater at distance ``r`` from its centre (0 beyond :data:`EJECTA_REACH` radii).

    A paraboloid bowl from the floor ``h - d`` to the rim crest ``h`` at ``r = R``, with
    ``d = 0.2 D`` and ``h = 0.04 D`` (Pike 1977), then ``h ((R/r)^3 - s^-3) / (1 - s^-3)`` with
    ``s = EJECTA_REACH`` out to ``s R``.

    Parameters
    ----------
    r : array_like
        Horizontal distance from the crater centre [m], >= 0.
    diameter : float
        Rim-crest diameter ``D`` [m], > 0.

    Returns
    -------
    numpy.ndarray
        Height above the pre-impact plain [m], the shape of ``r``.
    """
    r = np.asarray(r, dtype=float)
    big_r = diameter / 2
    depth, rim = CRATER_DEPTH_RATIO * diameter, CRATER_RIM_RATIO * diameter
    rho = r / big_r
    tail = EJECTA_REACH**-3
    with np.errstate(divide="ignore"):
        ejecta = rim * (np.maximum(rho, 1.0) ** -3 - tail) / (1.0 - tail)
    bowl = rim - depth + depth * rho**2
    return np.where(rho <= 1.0, bowl, np.where(rho < EJECTA_REACH, ejecta, 0.0))


def fbm_surface(
    rng: np.random.Generator, shape: tuple[int, int], spacing: float, hurst: float, rms: float
) -> np.ndarray:
    """Fractional Brownian surface by spectral synthesis: power spectrum ``∝ f^-(2H+2)``, zero mean, RMS ``rms``.

    White Gaussian noise is filtered by ``f^-(H+1)`` in the Fourier domain (``numpy.fft.rfft2``); the
    zero-frequency term is removed. The surface is periodic over the grid.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream.
    shape : tuple of int
        ``(ny, nx)`` grid points.
    spacing : float
        Grid spacing [m].
    hurst : float
        Hurst exponent ``H`` in (0, 1].
    rms : float
        RMS height of the surface [m], >= 0.

    Returns
    -------
    numpy.ndarray
        Heights [m], of ``shape``.
    """
    ny, nx = shape
    white = rng.standard_normal((ny, nx))
    fy = np.fft.fftfreq(ny, d=spacing)[:, None]
    fx = np.fft.rfftfreq(nx, d=spacing)[None, :]
    f = np.hypot(fx, fy)
    f[0, 0] = 1.0
    gain = f ** -(hurst + 1.0)
    gain[0, 0] = 0.0
    z = np.fft.irfft2(np.fft.rfft2(white) * gain, s=(ny, nx))
    z -= z.mean()
    sd = float(z.std())
    return z * (rms / sd) if sd > 0 else z


# ------------------------------------------------------------------ stamping
def _window(x: np.ndarray, y: np.ndarray, xc: float, yc: float, reach: float):
    """Row and column slices of the grid points within ``reach`` (infinity norm) of ``(xc, yc)``."""
    dx = x[1] - x[0]
    j0 = max(0, int(math.floor((xc - reach - x[0]) / dx)))
    j1 = min(x.size, int(math.ceil((xc + reach - x[0]) / dx)) + 1)
    i0 = max(0, int(math.floor((yc - reach - y[0]) / dx)))
    i1 = min(y.size, int(math.ceil((yc + reach - y[0]) / dx)) + 1)
    return slice(i0, i1), slice(j0, j1)


def _stamp_craters(z: np.ndarray, x: np.ndarray, y: np.ndarray, xs, ys, ds) -> None:
    """Add each crater's profile to ``z`` in place, over its footprint only."""
    for xc, yc, d in zip(xs, ys, ds):
        rows, cols = _window(x, y, xc, yc, EJECTA_REACH * d / 2)
        if rows.start >= rows.stop or cols.start >= cols.stop:
            continue
        r = np.hypot(x[cols][None, :] - xc, y[rows][:, None] - yc)
        z[rows, cols] += crater_profile(r, d)


def _rock_layer(shape: tuple[int, int], x: np.ndarray, y: np.ndarray, xs, ys, ds) -> np.ndarray:
    """Heights of the hemispherical rocks (the highest where they overlap), 0 elsewhere."""
    layer = np.zeros(shape)
    for xc, yc, d in zip(xs, ys, ds):
        a = d / 2
        rows, cols = _window(x, y, xc, yc, a)
        if rows.start >= rows.stop or cols.start >= cols.stop:
            continue
        r2 = (x[cols][None, :] - xc) ** 2 + (y[rows][:, None] - yc) ** 2
        dome = np.sqrt(np.maximum(a * a - r2, 0.0))
        np.maximum(layer[rows, cols], dome, out=layer[rows, cols])
    return layer


def _steps_layer(xx: np.ndarray, yy: np.ndarray, steps: Terrain) -> np.ndarray:
    """The paper's nested square steps: height h_j where max(|x|, |y|) >= w_j."""
    q = np.maximum(np.abs(xx), np.abs(yy))
    h = (0.0,) + tuple(steps.heights)
    out = np.zeros_like(q)
    for j, w in enumerate(steps.widths, start=1):
        out += (h[j] - h[j - 1]) * (q >= w)
    return out


def _mesa_layer(xx: np.ndarray, yy: np.ndarray, mesas) -> np.ndarray:
    """Flat-topped plateaus, each with vertical sides or a linear flank."""
    out = np.zeros_like(xx)
    for m in mesas:
        xc, yc, radius, height = m[:4]
        flank = m[4] if len(m) == 5 else 0.0
        r = np.hypot(xx - xc, yy - yc)
        if flank > 0:
            out += height * np.clip((radius + flank - r) / flank, 0.0, 1.0)
        else:
            out += height * (r <= radius)
    return out


# ------------------------------------------------------------------ entry point
def synthetic_map(
    seed: int | SyntheticTerrain = 0,
    *,
    size_m: float = SyntheticTerrain.size_m,
    resolution_m: float = SyntheticTerrain.resolution_m,
    crater_density: float = SyntheticTerrain.crater_density,
    crater_slope: float = SyntheticTerrain.crater_slope,
    crater_diameters: tuple[float, float] = SyntheticTerrain.crater_diameters,
    rock_abundance: float = SyntheticTerrain.rock_abundance,
    hurst: float = SyntheticTerrain.hurst,
    roughness_m: float = SyntheticTerrain.roughness_m,
    mesas: tuple[tuple[float, ...], ...] = (),
    steps: Terrain | None = None,
    craters: tuple[tuple[float, float, float], ...] = (),
) -> TerrainMap:
    """A seeded synthetic planetary terrain map centred on the landing site (0, 0).

    Parameters
    ----------
    seed : int or SyntheticTerrain, optional
        The seed (a non-negative integer), or every option at once as a :class:`SyntheticTerrain` (then leave
        the keywords at their defaults; use ``dataclasses.replace`` to change one).
    size_m, resolution_m : float, optional
        Side of the square map and grid spacing [m] (2000 and 2); the map has ``size_m / resolution_m + 1``
        points per side, from ``-size_m / 2`` to ``size_m / 2``.
    crater_density, crater_slope, crater_diameters : optional
        Crater SFD ``N(>= D) = crater_density (D / 1 km)^-crater_slope`` per km^2 over ``(d_min, d_max)`` [m].
    rock_abundance : float, optional
        Golombek-Rapp rock abundance ``k`` (0: no rocks).
    hurst, roughness_m : float, optional
        Hurst exponent and RMS height [m] of the fBm roughness (``roughness_m = 0``: none).
    mesas : tuple, optional
        Plateaus ``(x, y, radius, height[, flank])`` [m].
    steps : Terrain or None, optional
        The paper's nested square steps, added to the rest.
    craters : tuple, optional
        Extra craters ``(x, y, diameter)`` [m] placed by hand.

    Returns
    -------
    TerrainMap
        The map, ``source = "synthetic:SEED"``, local frame (``crs = ""``).

    Raises
    ------
    ConfigError
        For an option out of range (the message names the value, the range and the fix).

    Examples
    --------
    >>> from mss_casadi.model.config import Terrain
    >>> m = synthetic_map(3, size_m=3000.0, resolution_m=10.0, crater_density=0.0, rock_abundance=0.0,
    ...                   roughness_m=0.0, steps=Terrain((500.0, 1000.0), (600.0, 1000.0)))
    >>> m.source, m.shape, [float(m.height(q, 0.0)) for q in (300.0, 800.0, 1200.0)]
    ('synthetic:3', (301, 301), [0.0, 500.0, 1000.0])
    """
    given: dict[str, Any] = dict(
        size_m=size_m,
        resolution_m=resolution_m,
        crater_density=crater_density,
        crater_slope=crater_slope,
        crater_diameters=crater_diameters,
        rock_abundance=rock_abundance,
        hurst=hurst,
        roughness_m=roughness_m,
        mesas=mesas,
        steps=steps,
        craters=craters,
    )
    return _build(_options(seed, given))


def _options(seed: int | SyntheticTerrain, given: dict[str, Any]) -> SyntheticTerrain:
    """The options: a given SyntheticTerrain (with every keyword at its default), else one built from the keywords."""
    if isinstance(seed, SyntheticTerrain):
        defaults = {f.name: f.default for f in fields(SyntheticTerrain)}
        changed = sorted(name for name, v in given.items() if v != defaults[name])
        if changed:
            raise ConfigError(
                f"synthetic_map got a SyntheticTerrain and the keyword(s) {changed}; give one or the other "
                f"(dataclasses.replace(options, ...) changes an option)"
            )
        return seed
    else:
        return SyntheticTerrain(seed=seed, **given)


def _build(opts: SyntheticTerrain) -> TerrainMap:
    """The map of validated options."""
    n = opts.cells
    res = opts.resolution_m
    x = res * (np.arange(n + 1) - n / 2)
    y = x.copy()
    xx, yy = np.meshgrid(x, y)
    child = np.random.SeedSequence(opts.seed).spawn(3)
    rng_craters, rng_rocks, rng_fbm = (np.random.Generator(np.random.PCG64(s)) for s in child)
    z = np.zeros((n + 1, n + 1))
    if opts.steps is not None:
        z += _steps_layer(xx, yy, opts.steps)
    if opts.mesas:
        z += _mesa_layer(xx, yy, opts.mesas)
    half = opts.size_m / 2
    if opts.crater_density > 0:
        m = _crater_margin(opts)
        cx, cy, cd = draw_craters(
            rng_craters,
            (-half - m, half + m, -half - m, half + m),
            opts.crater_density,
            opts.crater_slope,
            opts.crater_diameters,
        )
        reach = EJECTA_REACH * cd / 2
        keep = (cd >= 2 * res) & (np.abs(cx) - reach < half) & (np.abs(cy) - reach < half)
        _stamp_craters(z, x, y, cx[keep], cy[keep], cd[keep])
    if opts.craters:
        c = np.asarray(opts.craters, dtype=float)
        _stamp_craters(z, x, y, c[:, 0], c[:, 1], c[:, 2])
    if opts.roughness_m > 0:
        z += fbm_surface(rng_fbm, z.shape, res, opts.hurst, opts.roughness_m)
    if opts.rock_abundance > 0:
        rx, ry, rd = draw_rocks(rng_rocks, (-half, half, -half, half), opts.rock_abundance, res)
        keep = rd >= 2 * res
        z += _rock_layer(z.shape, x, y, rx[keep], ry[keep], rd[keep])
    return TerrainMap(z, x, y, source=f"synthetic:{opts.seed}")
