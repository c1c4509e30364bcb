"""A landing site on an elevation map: the map, the site, its height and the nested-step envelope around it.

The paper's law flies nested square steps (:class:`~mss_casadi.model.config.Terrain`) around the landing site at
the origin of the flight frame. :func:`map_terrain` places a site on a map (a file read by
:func:`~mss_casadi.model.mapfiles.load_map`, or ``synthetic:SEED``, :func:`~mss_casadi.model.synthetic.synthetic_map`)
and reduces the map to the conservative steps of :func:`~mss_casadi.model.envelope.step_envelope` around it, heights
relative to the site's height. A flight over those steps is then checked against the map itself
(:meth:`MapSite.clearance`, :meth:`MapSite.min_clearance`): the flight frame's point ``r`` is the map point
``(x_site + r_x, y_site + r_y)``, and its height above the map is ``r_z - (map(x_site + r_x, y_site + r_y) - z_site)``.

A configuration names its map in ``[terrain]`` (``map``, ``site``, ``map_steps``); :func:`resolve_terrain` is the one
place the map becomes its steps (every command calls it through :func:`mss_casadi.cli.common.config_from_args`),
so a campaign's workers receive the steps and never read the map.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config, Terrain
from mss_casadi.model.envelope import step_envelope
from mss_casadi.model.mapfiles import load_map
from mss_casadi.model.synthetic import synthetic_map
from mss_casadi.model.terrainmap import TerrainMap
from mss_casadi.validate import integer, vector

__all__ = [
    "SYNTHETIC_PREFIX",
    "PAD_HINT_M",
    "MapSite",
    "map_terrain",
    "high_site_near",
    "envelope_lambdas",
    "map_site",
    "resolve_terrain",
    "map_report",
    "map_rows",
]

#: Prefix of a terrain spec naming a synthetic map: ``synthetic:SEED``.
SYNTHETIC_PREFIX = "synthetic:"

#: Pad [m] of the site suggested when the given one has none (a local high point with no higher ground within it).
PAD_HINT_M = 20.0


@dataclass(frozen=True, eq=False)
class MapSite:
    """A landing site on an elevation map and the nested steps that stand for the map in flight.

    Attributes
    ----------
    spec : str
        The terrain spec the map came from (a file path or ``synthetic:SEED``).
    tmap : TerrainMap
        The map.
    site : tuple of float
        The site ``(x, y)`` [m] in the map's coordinates (the flight frame's origin).
    site_height_m : float
        The map's height at the site [m] (the flight frame's z = 0).
    terrain : Terrain
        The envelope: nested steps around the site, heights relative to the site, never below the map.
    """

    spec: str
    tmap: TerrainMap
    site: tuple[float, float]
    site_height_m: float
    terrain: Terrain

    def _where(self) -> str:
        """The map and site, for messages."""
        return f"terrain map {self.spec} (site ({self.site[0]:g}, {self.site[1]:g}) m)"

    def _map_xy(self, r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Flight-frame positions (N x 3) as map x, map y and flight-frame z."""
        r = np.atleast_2d(np.asarray(r, dtype=float))
        if r.ndim != 2 or r.shape[1] != 3:
            raise ConfigError(f"{self._where()}: positions must be an N x 3 array, got shape {r.shape}")
        return self.site[0] + r[:, 0], self.site[1] + r[:, 1], r[:, 2]

    def clearance(self, r) -> np.ndarray:
        """Height [m] of flight-frame positions above the map: ``r_z - (map(x_s + r_x, y_s + r_y) - z_s)``.

        Parameters
        ----------
        r : array_like, shape (N, 3) or (3,)
            Positions in the flight frame [m] (the site at the origin, z up from the site's height).

        Returns
        -------
        numpy.ndarray
            Clearance of each position [m], shape (N,); negative below the ground.

        Raises
        ------
        ConfigError
            If a position is off the map (the message gives the map's region and the fix).
        """
        x, y, z = self._map_xy(r)
        inside = self.tmap.contains(x, y)
        if not np.all(inside):
            k = int(np.flatnonzero(~inside)[0])
            x0, x1, y0, y1 = self.tmap.bounds
            raise ConfigError(
                f"{self._where()}: the point ({x[k] - self.site[0]:.1f}, {y[k] - self.site[1]:.1f}) m from the site "
                f"is off the map (x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m); use a larger map, a --site "
                f"farther from the edges or an --r0 closer to the site"
            )
        return z - (self.tmap.height(x, y) - self.site_height_m)

    @functools.cached_property
    def ground(self) -> ca.Function:
        """``ground(r_xy) -> h``: the map's height under the flight-frame point ``r_xy``, relative to the site.

        The CasADi form of the height in :meth:`clearance` (``map(x_s + r_x, y_s + r_y) - z_s``), the map's
        bilinear ``"linear"`` interpolant (:attr:`~mss_casadi.model.terrainmap.TerrainMap.casadi_height`): it
        evaluates in SX graphs and code-generates, so the integrators take their path clearance against the map
        (:mod:`mss_casadi.integrate.events`). Off the map it extrapolates the edge cells linearly (the region is
        checked before a flight, :meth:`check_region`).
        """
        rxy = ca.SX.sym("r_xy", 2)
        h = self.tmap.casadi_height(ca.vertcat(self.site[0] + rxy[0], self.site[1] + rxy[1])) - self.site_height_m
        return ca.Function("map_ground", [rxy], [h], ["r_xy"], ["h"])

    def slope_deg(self, r) -> float:
        """The map's slope [deg] under the flight-frame point ``r`` (its bilinear gradient there, central cell).

        Parameters
        ----------
        r : array_like
            A flight-frame position; its first two components are used [m].

        Returns
        -------
        float
            ``atan(|grad h|)`` in degrees: the ground's tilt under the lander.
        """
        r = np.asarray(r, dtype=float)
        x, y = self.site[0] + r[0], self.site[1] + r[1]
        dx, dy = self.tmap.spacing
        x0, x1, y0, y1 = self.tmap.bounds
        xa, xb = max(x - dx / 2, x0), min(x + dx / 2, x1)
        ya, yb = max(y - dy / 2, y0), min(y + dy / 2, y1)
        gx = float(self.tmap.height(xb, y) - self.tmap.height(xa, y)) / (xb - xa)
        gy = float(self.tmap.height(x, yb) - self.tmap.height(x, ya)) / (yb - ya)
        return math.degrees(math.atan(math.hypot(gx, gy)))

    def min_clearance(self, r) -> tuple[float, np.ndarray]:
        """The smallest clearance along a path: at its points and between them, at the map's resolution.

        Each segment between consecutive points is evaluated at ``ceil(L / min(dx, dy))`` evenly spaced points
        (``L`` its horizontal length; the flight-frame z linear along it), so no grid cell is skipped.

        Parameters
        ----------
        r : array_like, shape (N, 3)
            The path's points in the flight frame [m], in order.

        Returns
        -------
        clearance : float
            The smallest clearance [m].
        where : numpy.ndarray
            The flight-frame position (3,) [m] where it is found.

        Raises
        ------
        ConfigError
            If a point of the path is off the map.
        """
        pts = np.atleast_2d(np.asarray(r, dtype=float))
        if pts.shape[0] > 1:
            a, b = pts[:-1], pts[1:]
            res = min(self.tmap.spacing)
            n = np.maximum(1, np.ceil(np.hypot(*(b - a)[:, :2].T) / res).astype(int))
            seg = np.repeat(np.arange(a.shape[0]), n)
            start = np.concatenate([[0], np.cumsum(n)[:-1]])
            s = (np.arange(int(n.sum())) - np.repeat(start, n)) / np.repeat(n, n)
            pts = np.vstack([a[seg] + s[:, None] * (b - a)[seg], pts[-1:]])
        c = self.clearance(pts)
        k = int(np.argmin(c))
        return float(c[k]), pts[k]

    def reach_radius(self, r0) -> float:
        """Half-width [m] of the flight's region: the envelope's last width, at least ``max(|r0_x|, |r0_y|)``.

        Parameters
        ----------
        r0 : array_like
            The initial position in the flight frame [m].

        Returns
        -------
        float
            The infinity-norm radius of the square around the site the flight is taken to stay in.
        """
        r0 = vector("scenario.r0", r0, 3)
        return max(float(self.terrain.widths[-1]), abs(r0[0]), abs(r0[1]))

    def check_region(self, r0) -> None:
        """A ConfigError if the flight's square region (:meth:`reach_radius`) around the site is not on the map.

        Parameters
        ----------
        r0 : array_like
            The initial position in the flight frame [m].

        Raises
        ------
        ConfigError
            One line: the map, the region, the map's extent and the fix (a smaller ``--r0``, another ``--site``).
        """
        q = self.reach_radius(r0)
        sx, sy = self.site
        x0, x1, y0, y1 = self.tmap.bounds
        room = self.room_m
        if q > room:
            raise ConfigError(
                f"{self._where()}: the flight's region, the square of half-width {q:.1f} m around the site (the "
                f"envelope's last width {self.terrain.widths[-1]:g} m, at least max(|r0_x|, |r0_y|)), spans x in "
                f"[{sx - q:g}, {sx + q:g}] m, y in [{sy - q:g}, {sy + q:g}] m but the map covers x in [{x0:g}, "
                f"{x1:g}] m, y in [{y0:g}, {y1:g}] m; give an --r0 within {room:.0f} m of the site horizontally, "
                f"a --site farther from the edges, or a larger map"
            )

    @property
    def room_m(self) -> float:
        """Half-width [m] of the largest square around the site that lies on the map (the flights it can hold)."""
        sx, sy = self.site
        x0, x1, y0, y1 = self.tmap.bounds
        return float(min(sx - x0, x1 - sx, sy - y0, y1 - sy))

    @property
    def pad_m(self) -> float:
        """The envelope's landing pad [m]: its first width, where the map first rises above the site's height."""
        return float(self.terrain.widths[0])

    def check_pad(self) -> None:
        """A ConfigError if the envelope's landing pad is narrower than one map cell (the ground rises at the site).

        Raises
        ------
        ConfigError
            One line: the pad, the cell, why the run would end ``terrain`` and a nearby site with a pad
            (:func:`high_site_near`, :data:`PAD_HINT_M`).
        """
        cell = min(self.tmap.spacing)
        if self.pad_m >= cell:
            return
        near = high_site_near(self.tmap, self.site, max(cell, PAD_HINT_M))
        hint = f", e.g. --site {near[0]!r} {near[1]!r} (a grid node: exactly)" if near is not None else ""
        raise ConfigError(
            f"{self._where()}: the envelope's landing pad (its first width, where the map first rises above the site) "
            f"is {self.pad_m:.3g} m, below one map cell ({cell:.3g} m), so a touchdown that far off the site lands "
            f"inside its first step ({self.terrain.heights[0]:g} m high) and the run ends 'terrain'; choose a --site "
            f"on a local high point of the map{hint}"
        )

    def to_dict(self) -> dict:
        """``spec``, ``site``, ``site_height_m``, ``envelope_heights``, ``envelope_widths`` (for outputs)."""
        return {
            "spec": self.spec,
            "site": list(self.site),
            "site_height_m": self.site_height_m,
            "envelope_heights": list(self.terrain.heights),
            "envelope_widths": list(self.terrain.widths),
        }


def _read_map(spec: str) -> TerrainMap:
    """The map a spec names: ``synthetic:SEED`` or a file path."""
    if spec.startswith(SYNTHETIC_PREFIX):
        text = spec[len(SYNTHETIC_PREFIX) :].strip()
        fix = f"must be a non-negative integer seed; give e.g. {SYNTHETIC_PREFIX}0"
        try:
            seed = int(text)
        except ValueError:
            raise ConfigError(f"terrain {spec!r}: the seed {text!r} {fix}") from None
        return synthetic_map(integer(f"terrain {spec!r}: the seed", seed, 0, fix))
    return load_map(spec)


def high_site_near(tmap: TerrainMap, site, pad_m: float) -> tuple[float, float] | None:
    """The grid node nearest ``site`` with no higher node within ``pad_m`` (infinity norm): a site with a pad.

    On the bilinear surface the highest point of a cell is one of its nodes, so the map is nowhere above such a
    node within its window of whole cells: its envelope's first width is at least ``pad_m`` rounded down to cells.

    Parameters
    ----------
    tmap : TerrainMap
        The map.
    site : pair of float
        Where to look from ``(x, y)`` [m].
    pad_m : float
        The smallest pad [m] (at least one cell is used).

    Returns
    -------
    tuple of float or None
        The node ``(x, y)`` [m], or None if the map has none.
    """
    from scipy.ndimage import maximum_filter

    dx, dy = tmap.spacing
    kx, ky = max(1, math.ceil(pad_m / dx)), max(1, math.ceil(pad_m / dy))
    z = np.asarray(tmap.z)
    top = z >= maximum_filter(z, size=(2 * ky + 1, 2 * kx + 1), mode="constant", cval=-np.inf)
    top[:ky, :] = top[-ky:, :] = False  # the window must lie on the map
    top[:, :kx] = top[:, -kx:] = False
    i, j = np.nonzero(top)
    if i.size == 0:
        return None
    k = int(np.argmin(np.hypot(tmap.x[j] - site[0], tmap.y[i] - site[1])))
    return float(tmap.x[j[k]]), float(tmap.y[i[k]])


def map_terrain(spec: str, site=None, n_steps: int = 4) -> MapSite:
    """A landing site on an elevation map and the nested-step envelope of the map around it.

    Parameters
    ----------
    spec : str
        A map file (``.npz``, ``.npy`` needs a spacing and is refused here, GeoTIFF, ...; read by
        :func:`~mss_casadi.model.mapfiles.load_map`, a geographic map converted to a local frame centred on the
        map) or ``synthetic:SEED`` (:func:`~mss_casadi.model.synthetic.synthetic_map`, centred on (0, 0)).
    site : pair of float or None, optional
        The landing site ``(x, y)`` [m] in the map's coordinates; None (default): the map's centre.
    n_steps : int, optional
        Largest number of envelope steps (default 4).

    Returns
    -------
    MapSite
        The map, the site, its height and the envelope (heights relative to the site).

    Raises
    ------
    ConfigError
        If the spec names no readable map, the seed is not a non-negative integer, the site is off the map or
        ``n_steps < 1``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> x = np.arange(0.0, 2001.0, 100.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "ledge.npz"
    >>> np.savez(path, z=np.tile(np.where(x >= 1500.0, 50.0, 0.0), (x.size, 1)), x=x, y=x)  # 50 m east of 1500
    >>> ms = map_terrain(str(path), site=(1000.0, 1000.0), n_steps=1)
    >>> ms.site_height_m, ms.terrain.heights, ms.terrain.widths
    (0.0, (50.0,), (400.0,))
    >>> ms.clearance([[600.0, 0.0, 80.0], [-100.0, 0.0, 5.0]]).tolist()
    [30.0, 5.0]
    """
    _check_spec(spec)
    return _on_map(spec, _read_map(spec), site, n_steps)


def _check_spec(spec) -> None:
    """A ConfigError unless ``spec`` is a non-empty string."""
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(f"terrain spec {spec!r} must be a map file path or {SYNTHETIC_PREFIX}SEED")


def _site_of(tmap: TerrainMap, site) -> tuple[float, float]:
    """The site as two floats; None: the map's centre."""
    if site is None:
        x0, x1, y0, y1 = tmap.bounds
        return (0.5 * (x0 + x1), 0.5 * (y0 + y1))
    given = vector("terrain site (x, y) [m]", site, 2)
    return (float(given[0]), float(given[1]))


def _on_map(spec: str, tmap: TerrainMap, site, n_steps: int) -> MapSite:
    """The :class:`MapSite` of a read map (:func:`map_terrain` without the reading)."""
    s = _site_of(tmap, site)
    n = integer("--terrain-steps", n_steps, 1, "must be an integer >= 1 (the number of envelope steps); e.g. 4")
    terrain = step_envelope(tmap, s, n)  # a ConfigError for a site off the map
    z_site = float(tmap.height(s[0], s[1]))
    return MapSite(spec=spec, tmap=tmap, site=s, site_height_m=z_site, terrain=terrain)


def envelope_lambdas(lambdas: tuple[float, ...], n: int) -> tuple[float, ...]:
    """One barrier exponent per envelope step: the configuration's if it has n, else its first, then its last.

    The paper's (20, 6) for its two steps becomes (20, 6, 6, 6) for four: the first step keeps the paper's
    first exponent, every higher one the paper's second.

    Parameters
    ----------
    lambdas : tuple of float
        The configuration's ``barrier.lambdas``.
    n : int
        The envelope's number of steps.

    Returns
    -------
    tuple of float
        n exponents.
    """
    return tuple(lambdas) if len(lambdas) == n else (lambdas[0],) + (lambdas[-1],) * (n - 1)


def _stamp(spec: str) -> tuple[int, int] | None:
    """``(mtime_ns, size)`` of a map file (a rewritten file misses the caches); None for a synthetic or missing one."""
    if spec.startswith(SYNTHETIC_PREFIX):
        return None
    try:
        st = os.stat(spec)
    except OSError:
        return None  # load_map names the missing file
    return (st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=4)
def _cached_map(spec: str, stamp: tuple[int, int] | None) -> TerrainMap:
    """:func:`_read_map`, once per spec and file version."""
    return _read_map(spec)


@functools.lru_cache(maxsize=16)
def _cached_site(spec: str, stamp: tuple[int, int] | None, site: tuple[float, float], n_steps: int) -> MapSite:
    """:func:`_on_map` of the cached map, once per (spec, file version, site, steps)."""
    return _on_map(spec, _cached_map(spec, stamp), site, n_steps)


def map_site(terrain: Terrain) -> MapSite:
    """The map, site and envelope that ``[terrain]`` names (``map``, ``site``, ``map_steps``), cached.

    Reading a map and its envelope take about a second; they are computed once per (map, file version, site,
    steps) in a process.

    Parameters
    ----------
    terrain : Terrain
        A terrain section with ``map`` set.

    Returns
    -------
    MapSite
        As :func:`map_terrain` returns (``site`` None: the map's centre).

    Raises
    ------
    ConfigError
        If ``terrain.map`` is None, or as :func:`map_terrain`.
    """
    if terrain.map is None:
        raise ConfigError("terrain.map is not set; give [terrain] map (a map file or synthetic:SEED) or --terrain")
    spec = terrain.map
    _check_spec(spec)
    stamp = _stamp(spec)
    site = _site_of(_cached_map(spec, stamp), terrain.site)
    return _cached_site(spec, stamp, site, terrain.map_steps if terrain.map_steps is not None else 4)


def resolve_terrain(cfg: Config) -> Config:
    """``cfg`` with the steps of its ``[terrain] map``: the one place a map becomes steps (``cfg`` if it has none).

    The map's step envelope around the site (:func:`map_site`, cached) becomes ``terrain.heights`` and
    ``terrain.widths``, ``terrain.site`` the site used (the map's centre if none was given), ``terrain.map_digest``
    the map's digest (with ``map`` and ``map_steps`` kept, a changed map, site or file is a new campaign id), and
    ``barrier.lambdas`` one exponent per step (:func:`envelope_lambdas`). A resolved configuration resolves to
    itself. The initial state is not checked here (:func:`mss_casadi.model.barriers.check_config` does).

    Parameters
    ----------
    cfg : Config
        The configuration; ``cfg.terrain.map`` a map file or ``synthetic:SEED``, or None.

    Returns
    -------
    Config
        The configuration flying the map's envelope.

    Raises
    ------
    ConfigError
        One line: a map that cannot be read, a site off the map, a site without a landing pad
        (:meth:`MapSite.check_pad`), or a ``terrain.map_digest`` that is not the map's (the file changed).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> x = np.arange(0.0, 2001.0, 100.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "ledge.npz"
    >>> np.savez(path, z=np.tile(np.where(x >= 1500.0, 50.0, 0.0), (x.size, 1)), x=x, y=x)  # 50 m east of 1500
    >>> cfg = resolve_terrain(Config().with_(terrain={"map": str(path), "site": (1000.0, 1000.0), "map_steps": 1}))
    >>> cfg.terrain.heights, cfg.terrain.widths, cfg.barrier.lambdas, len(cfg.terrain.map_digest)
    ((50.0,), (400.0,), (20.0,), 16)
    """
    t = cfg.terrain
    if t.map is None:
        return cfg
    ms = map_site(t)
    digest = ms.tmap.digest
    if t.map_digest is not None and t.map_digest != digest:
        raise ConfigError(
            f"terrain.map_digest = {t.map_digest!r} but the map {t.map} has digest {digest!r} (the file changed "
            f"since the configuration was written); remove map_digest from [terrain] to fly the map as it is now"
        )
    ms.check_pad()
    env = ms.terrain
    return cfg.with_(
        terrain={"heights": env.heights, "widths": env.widths, "site": ms.site, "map_digest": digest},
        barrier={"lambdas": envelope_lambdas(cfg.barrier.lambdas, env.n)},
    )


def map_report(ms: MapSite, r) -> dict:
    """The trajectory checked against the map: ``map_min_clearance_m``, ``map_violated``, ``terrain``.

    The report that ``simulate`` and ``lcvx`` print over a map.

    Parameters
    ----------
    ms : MapSite
        The map and the site.
    r : numpy.ndarray
        The trajectory's positions (N x 3) in the flight frame [m].

    Returns
    -------
    dict
        ``map_min_clearance_m`` (smallest height above the map over the samples and between them at the map's
        resolution), ``map_min_clearance_at_m`` (where), ``map_violated`` (that clearance below 0) and
        ``left_map`` (a position off the map: the clearances are then those of the path up to there),
        ``touchdown_slope_deg`` (the map's slope under the last position on the map, :meth:`MapSite.slope_deg`) and
        ``terrain`` (``spec``, ``site``, ``site_height_m``, ``envelope_heights``, ``envelope_widths``).
    """
    r = np.atleast_2d(np.asarray(r, dtype=float))
    x, y, _ = ms._map_xy(r)
    inside = ms.tmap.contains(x, y)
    left = not bool(inside.all())
    if left and inside[0]:  # a flight that left the map (its outcome says so): its part up to there
        r = r[: int(np.argmin(inside))]
    c, where = ms.min_clearance(r)
    return {
        "map_min_clearance_m": c,
        "map_min_clearance_at_m": [float(v) for v in where],
        "map_violated": bool(c < 0),
        "left_map": left,
        "touchdown_slope_deg": ms.slope_deg(r[-1]),
        "terrain": ms.to_dict(),
    }


def map_rows(rep: dict) -> list[tuple[str, str]]:
    """The text rows of :func:`map_report`.

    Parameters
    ----------
    rep : dict
        A :func:`map_report`.

    Returns
    -------
    list of tuple of (str, str)
        ``(name, value)`` rows for a text summary.
    """
    t = rep["terrain"]
    return [
        ("terrain map", f"{t['spec']}, site ({t['site'][0]:g}, {t['site'][1]:g}) m at {t['site_height_m']:.2f} m"),
        (
            "envelope",
            "heights ("
            + ", ".join(f"{h:g}" for h in t["envelope_heights"])
            + ") m, widths ("
            + ", ".join(f"{w:.4g}" for w in t["envelope_widths"])
            + ") m",
        ),
        ("map min clearance", f"{rep['map_min_clearance_m']:.2f} m"),
        ("map violated", "yes" if rep["map_violated"] else "no"),
        ("touchdown slope", f"{rep['touchdown_slope_deg']:.1f} deg (the map under the lander's last position)"),
    ]
