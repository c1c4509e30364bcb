"""Terrain study: every law over many elevation maps, Table 1's states, both perturbation cases.

The paper flies one terrain (two nested steps); real landers fly over maps. This study takes ``maps``
synthetic maps per relief level (seeds ``seed``, ``seed + 1``, ...; :func:`study_maps`) and, by default, the
real USGS DEM that ships with matplotlib, and flies every law of :data:`TERRAIN_LAWS` from the Table 1 states
of each map's campaign (:func:`map_campaign`):

* **Synthetic maps** (:func:`~mss_casadi.model.synthetic.synthetic_map`): :data:`SIZE_M` = 12 km square, so
  that Table 1's positions (2.2 km SD about the site) start over the map (the sampling's ``off_map`` rule
  redraws the others), at :data:`RESOLUTION_M` = 10 m; the relief is the RMS height of the fractal (fBm)
  surface (``reliefs_m``: each level is a map class), craters from the power-law SFD between
  :data:`CRATER_DIAMETERS` at ``crater_density`` times the generator's default density; no rocks (a 10 m
  grid cannot hold them).
* **The real map**: ``jacksboro_fault_dem.npz`` (USGS 3-arc-second DEM, about 31 x 32 km, 236-1,076 m),
  converted to a local frame in metres (:mod:`mss_casadi.model.mapfiles`).
* **The site**: on every map, the grid node nearest the map's centre with no higher node within
  :data:`~mss_casadi.model.mapsite.PAD_HINT_M` (:func:`~mss_casadi.model.mapsite.high_site_near`), so that the
  envelope's pad is not empty. The laws that fly the envelope see the map's nested-step envelope around it
  (:func:`~mss_casadi.model.mapsite.resolve_terrain`); the OTBU laws build their barriers from the map under
  the lander; every run's contact and clearance are taken against the map itself.

Every map is one campaign (the map's digest in its id) in one resumable store of several campaigns;
the statistics per map, case and law (:func:`map_statistics`) are those of the realism study over the
safe landings, every outcome counted, with the 5th percentile of the smallest height above the map over
every run that did not fail (``p5_clearance_m``), and the same pooled per map class and over every map
(:func:`class_statistics`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mss_casadi.analyses.realism import condition_statistics
from mss_casadi.campaign.rows import RunRow
from mss_casadi.campaign.spec import CASES, DEFAULT_DISPERSION, DISPERSIONS, CampaignConfig, check_names
from mss_casadi.campaign.stats import CASE_TEXT, outcome_text
from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config
from mss_casadi.model.mapsite import PAD_HINT_M, high_site_near, resolve_terrain
from mss_casadi.model.terrainmap import TerrainMap
from mss_casadi.outputs import DEFAULT_OUT
from mss_casadi.status import FAILED
from mss_casadi.validate import integer, number

__all__ = [
    "TERRAIN_LAWS",
    "SIZE_M",
    "RESOLUTION_M",
    "RESOLUTIONS_M",
    "CRATER_DIAMETERS",
    "DEM_FILE",
    "DEM_CLASS",
    "DEFAULT_STORE",
    "MAX_MAPS",
    "TerrainGrid",
    "QUICK_GRID",
    "StudyMap",
    "synthetic_study_map",
    "study_maps",
    "map_campaign",
    "p5_clearance",
    "map_statistics",
    "class_statistics",
    "table_markdown",
    "table_csv",
]

#: The laws of the study, in table order: MSS-OTALG on the map's step envelope, MSS-OTALG with OTBU (one peak,
#: the authors', and three), OTALG with OTBU, aug. OSG on the envelope, OGL (terrain-blind) and lcvx-mpc on the
#: envelope.
TERRAIN_LAWS = ("mss-otalg", "mss-otalg-otbu", "mss-otalg-otbu-k3", "otalg-otbu", "aug-osg", "ogl", "lcvx-mpc")
#: Side [m] and grid spacing [m] of the synthetic maps.
SIZE_M, RESOLUTION_M = 12000.0, 10.0
#: Grid spacings [m] a study's synthetic maps may have (each divides :data:`SIZE_M`; 5 m maps hold 5.8 M cells).
RESOLUTIONS_M = (5.0, 10.0, 20.0, 40.0)
#: Crater diameters [m] of the synthetic maps (the smallest at least 5 cells across: 50 m at 10 m; the largest a few
#: times the steps' widths).
CRATER_DIAMETERS = (50.0, 1500.0)
#: The real map: matplotlib's sample DEM.
DEM_FILE = "jacksboro_fault_dem.npz"
#: Map class of the real map.
DEM_CLASS = "real DEM"
#: Default store of the study (every map's campaign).
DEFAULT_STORE = Path(DEFAULT_OUT) / "terrain.sqlite"
#: Largest number of synthetic maps per relief level (each is a 1201 x 1201 map and a campaign).
MAX_MAPS = 100
#: File stems of the tables.
TABLE_STEM, CLASS_STEM = "terrain_table", "terrain_classes"
#: Statistics of the tables: (key, label).
METRICS = (
    ("mean_fuel_kg", "mean Δm [kg]"),
    ("p5_clearance_m", "p5 clearance [m]"),
    ("p95_speed_mps", "p95 |v_td| [m/s]"),
    ("p95_horizontal_miss_m", "p95 horiz. miss [m]"),
    ("unsafe", "not landed safely"),
)


@dataclass(frozen=True)
class TerrainGrid:
    """The maps and the sample of the terrain study."""

    maps: int = 2
    """Synthetic maps per relief level, in [0, :data:`MAX_MAPS`] (seeds ``seed``, ``seed + 1``, ...)."""
    reliefs_m: tuple[float, ...] = (50.0, 200.0)
    """RMS height [m] of the synthetic maps' fractal relief, one map class each, in [0, 1000]."""
    crater_density: float = 1.0
    """Crater density as a multiple of the generator's default (0.05 of geometric saturation), in [0, 10]."""
    dem: bool = True
    """Fly the real DEM too."""
    n: int = 10
    """Table 1 states per map, >= 1."""
    seed: int = 0
    """Campaign seed of every map (states and thrust errors) and first map seed."""
    laws: tuple[str, ...] | None = None
    """Laws (None: :data:`TERRAIN_LAWS`)."""
    cases: tuple[str, ...] = CASES
    """Perturbation cases."""
    dispersion: str = DEFAULT_DISPERSION
    """Reading of Table 1's SD row."""
    resolution_m: float = RESOLUTION_M
    """Grid spacing of the synthetic maps [m], one of :data:`RESOLUTIONS_M` (the quick grid's is 20 m: its
    campaign models, which carry the map as C code, compile four times smaller)."""

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "maps", integer("maps", self.maps, 0, f"must be an integer in [0, {MAX_MAPS}]; e.g. 2")
        )
        if self.maps > MAX_MAPS:
            raise ConfigError(f"maps = {self.maps} must be an integer in [0, {MAX_MAPS}]; e.g. 2")
        reliefs = (self.reliefs_m,) if isinstance(self.reliefs_m, (int, float)) else tuple(self.reliefs_m)
        checked = []
        for r in reliefs:
            v = number("reliefs_m", r)
            if not 0.0 <= v <= 1000.0:
                raise ConfigError(f"reliefs_m = {r!r} must be a height in [0, 1000] m; e.g. 200")
            checked.append(v)
        if len(set(checked)) != len(checked):
            raise ConfigError(f"reliefs_m = {checked} repeat a level; give each once")
        object.__setattr__(self, "reliefs_m", tuple(checked))
        density = number("crater_density", self.crater_density)
        if not 0.0 <= density <= 10.0:
            raise ConfigError(f"crater_density = {density:g} must be a multiple in [0, 10] of the default; e.g. 1")
        object.__setattr__(self, "crater_density", density)
        if not isinstance(self.dem, bool):
            raise ConfigError(f"dem = {self.dem!r} must be True or False")
        object.__setattr__(self, "n", integer("n", self.n, 1, "must be a positive integer; e.g. 10"))
        object.__setattr__(self, "seed", integer("seed", self.seed, 0, "must be a non-negative integer; e.g. 0"))
        object.__setattr__(self, "cases", check_names("cases", self.cases, CASES))
        if self.laws is not None:
            object.__setattr__(self, "laws", (self.laws,) if isinstance(self.laws, str) else tuple(self.laws))
        if self.dispersion not in DISPERSIONS:
            raise ConfigError(f"dispersion = {self.dispersion!r} is unknown; choose one of {list(DISPERSIONS)}")
        if self.resolution_m not in RESOLUTIONS_M:
            raise ConfigError(f"resolution_m = {self.resolution_m!r} must be one of {list(RESOLUTIONS_M)} m; e.g. 10")
        object.__setattr__(self, "resolution_m", float(self.resolution_m))
        if not (self.maps and self.reliefs_m) and not self.dem:
            raise ConfigError("the terrain study has no map: give maps >= 1 and a relief level, or the real DEM")

    def with_(self, **changes) -> TerrainGrid:
        return replace(self, **changes)


#: The quick grid (``terrain --quick``, ``reproduce --quick``): one synthetic map of 200 m relief at 20 m and the
#: DEM, 2 states each.
QUICK_GRID = TerrainGrid(maps=1, reliefs_m=(200.0,), n=2, resolution_m=20.0)


@dataclass(frozen=True)
class StudyMap:
    """One map of the study: its file, class and landing site."""

    name: str
    """Name in the tables, e.g. ``"s0, relief 200 m"`` or ``"real DEM"``."""
    kind: str
    """Map class: ``"relief 200 m"`` (synthetic) or :data:`DEM_CLASS`."""
    spec: str
    """The map file (a ``[terrain] map``)."""
    site: tuple[float, float]
    """The landing site in the map's coordinates [m]."""


def relief_class(relief_m: float) -> str:
    """The map class of a synthetic relief level."""
    return f"relief {relief_m:g} m"


def synthetic_study_map(
    seed: int, relief_m: float, crater_density: float = 1.0, resolution_m: float = RESOLUTION_M
) -> TerrainMap:
    """The study's synthetic map of one seed and relief level (module docstring).

    Parameters
    ----------
    seed : int
        The generator's seed.
    relief_m : float
        RMS height of the fractal relief [m].
    crater_density : float, optional
        Crater density as a multiple of the generator's default (default 1).
    resolution_m : float, optional
        Grid spacing [m] (default :data:`RESOLUTION_M`, 10 m).

    Returns
    -------
    TerrainMap
        A 12 km map centred on (0, 0).
    """
    from mss_casadi.model.synthetic import SyntheticTerrain, synthetic_map

    return synthetic_map(
        seed,
        size_m=SIZE_M,
        resolution_m=resolution_m,
        roughness_m=relief_m,
        crater_density=crater_density * SyntheticTerrain.crater_density,
        crater_diameters=(max(CRATER_DIAMETERS[0], 5 * resolution_m), CRATER_DIAMETERS[1]),  # 5 cells at least
        rock_abundance=0.0,
    )


def _site(tmap: TerrainMap) -> tuple[float, float]:
    x0, x1, y0, y1 = tmap.bounds
    centre = ((x0 + x1) / 2, (y0 + y1) / 2)
    site = high_site_near(tmap, centre, PAD_HINT_M)
    if site is None:  # a map without a high node (a plane): its centre
        return centre
    return site


def dem_path() -> str:
    """The path of matplotlib's sample DEM (:data:`DEM_FILE`)."""
    from matplotlib import cbook

    return str(cbook.get_sample_data(DEM_FILE, asfileobj=False))


def study_maps(grid: TerrainGrid, folder: str | Path) -> list[StudyMap]:
    """The study's maps, the synthetic ones written to ``folder`` as ``.npz`` files (kept if already there).

    Parameters
    ----------
    grid : TerrainGrid
        Maps per relief level, the levels, crater density, DEM or not, first seed.
    folder : str or pathlib.Path
        Where the synthetic maps are written (created if needed).

    Returns
    -------
    list of StudyMap
        Relief level by relief level, seed by seed, then the DEM.
    """
    from mss_casadi.model.mapfiles import load_map

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for relief in grid.reliefs_m:
        for seed in range(grid.seed, grid.seed + grid.maps):
            res = "" if grid.resolution_m == RESOLUTION_M else f"-d{grid.resolution_m:g}"
            path = folder / f"synthetic-s{seed}-r{relief:g}-c{grid.crater_density:g}{res}.npz"
            if path.exists():
                tmap = load_map(str(path))
            else:
                tmap = synthetic_study_map(seed, relief, grid.crater_density, grid.resolution_m)
                tmp = path.with_name(path.stem + ".part.npz")
                np.savez(tmp, z=tmap.z, x=tmap.x, y=tmap.y)
                tmp.replace(path)  # a map file is whole or absent (an interrupted write leaves no map)
            out.append(StudyMap(f"s{seed}, {relief_class(relief)}", relief_class(relief), str(path), _site(tmap)))
    if grid.dem:
        spec = dem_path()
        out.append(StudyMap(DEM_CLASS, DEM_CLASS, spec, _site(load_map(spec))))
    return out


def map_campaign(
    grid: TerrainGrid, m: StudyMap, base: Config, laws: Sequence[str], **campaign_options
) -> CampaignConfig:
    """The campaign of one map: ``base`` over the map at its site, the grid's sample.

    Parameters
    ----------
    grid : TerrainGrid
        ``n``, ``seed``, ``cases``, ``dispersion``.
    m : StudyMap
        The map and site.
    base : Config
        Base configuration (its ``[terrain]`` map and site are replaced).
    laws : sequence of str
        The laws.
    **campaign_options
        Further :class:`~mss_casadi.campaign.spec.CampaignConfig` fields (``integrator``, ...).

    Returns
    -------
    CampaignConfig
        The campaign (the map's digest in its id).
    """
    cfg = resolve_terrain(base.with_(terrain={"map": m.spec, "site": m.site}))
    return CampaignConfig(
        n=grid.n,
        seed=grid.seed,
        laws=tuple(laws),
        cases=grid.cases,
        dispersion=grid.dispersion,
        base=cfg,
        **campaign_options,
    )


def p5_clearance(rows: Sequence[RunRow]) -> float:
    """5th percentile of the smallest height above the map [m] over the runs that did not fail.

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (``min_terrain_clearance_m`` of each).

    Returns
    -------
    float
        :func:`numpy.percentile` (linear) at 5 % of the finite clearances of the rows not ``failed``; NaN if none.
    """
    x = [r.min_terrain_clearance_m for r in rows if r.status != FAILED and math.isfinite(r.min_terrain_clearance_m)]
    return float(np.percentile(x, 5)) if x else math.nan


def _record(rows: Sequence[RunRow]) -> dict:
    return {**condition_statistics(rows), "p5_clearance_m": p5_clearance(rows)}


def map_statistics(
    maps: Sequence[StudyMap], rows: Sequence[Sequence[RunRow]], laws: Sequence[str], cases: Sequence[str]
) -> list[dict]:
    """One record per map, case and law: the realism study's statistics and ``p5_clearance_m``.

    Parameters
    ----------
    maps : sequence of StudyMap
        The maps, in order.
    rows : sequence of sequence of RunRow
        Stored rows of each map's campaign, in the order of ``maps``.
    laws, cases : sequence of str
        Laws and cases, in table order.

    Returns
    -------
    list of dict
        ``map``, ``class``, ``case``, ``law`` and the statistics
        (:func:`mss_casadi.analyses.realism.condition_statistics`, :func:`p5_clearance`).
    """
    recs = []
    for m, mrows in zip(maps, rows):
        for case in cases:
            for law in laws:
                sel = [r for r in mrows if r.case == case and r.law == law]
                recs.append({"map": m.name, "class": m.kind, "case": case, "law": law, **_record(sel)})
    return recs


def class_statistics(
    maps: Sequence[StudyMap], rows: Sequence[Sequence[RunRow]], laws: Sequence[str], cases: Sequence[str]
) -> list[dict]:
    """The statistics pooled over the maps of each class and over every map (``class`` ``"all maps"``).

    Parameters
    ----------
    maps, rows, laws, cases
        As :func:`map_statistics`.

    Returns
    -------
    list of dict
        ``class``, ``maps`` (how many), ``case``, ``law`` and the statistics.
    """
    classes = list(dict.fromkeys(m.kind for m in maps))
    groups = [(k, [i for i, m in enumerate(maps) if m.kind == k]) for k in classes]
    if len(classes) > 1:
        groups.append(("all maps", list(range(len(maps)))))
    recs = []
    for kind, idx in groups:
        for case in cases:
            for law in laws:
                sel = [r for i in idx for r in rows[i] if r.case == case and r.law == law]
                recs.append({"class": kind, "maps": len(idx), "case": case, "law": law, **_record(sel)})
    return recs


def _fmt(key: str, x) -> str:
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x:.2f}"


def table_markdown(stats: Sequence[dict], laws: Sequence[str], labels: dict | None = None, by: str = "map") -> str:
    """Markdown tables of the statistics, one per case: a row per group (``by``: ``"map"`` or ``"class"``) and law.

    Parameters
    ----------
    stats : sequence of dict
        Records of :func:`map_statistics` (``by="map"``) or :func:`class_statistics` (``by="class"``).
    laws : sequence of str
        Laws, in row order.
    labels : dict or None, optional
        Display name of each law (default: the names).
    by : str, optional
        The record key of the groups (default ``"map"``).

    Returns
    -------
    str
        The tables; each row also gives the outcomes that were not a safe landing.
    """
    labels = labels or {}
    head = f"| {by} | law | runs | " + " | ".join(lab for _, lab in METRICS) + " | outcomes |"
    rule = "|---|---|---:|" + "---:|" * len(METRICS) + "---|"
    out = []
    for case in dict.fromkeys(r["case"] for r in stats):
        out += [f"**{CASE_TEXT.get(case, case)}**\n", head, rule]
        for rec in stats:
            if rec["case"] != case:
                continue
            cells = [rec[by], labels.get(rec["law"], rec["law"]), str(rec["runs"])]
            cells += [_fmt(k, rec[k]) for k, _ in METRICS]
            cells.append(outcome_text(rec["outcomes"]))
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def table_csv(stats: Sequence[dict]) -> str:
    """CSV of the records (one row per record; ``outcomes`` as ``status:count`` pairs).

    Parameters
    ----------
    stats : sequence of dict
        Records of :func:`map_statistics` or :func:`class_statistics`.

    Returns
    -------
    str
        The CSV text.
    """
    if not stats:
        return ""
    keys = [k for k in stats[0] if k != "outcomes"] + ["outcomes"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for rec in stats:
        row = [rec[k] for k in keys[:-1]]
        row.append(";".join(f"{s}:{c}" for s, c in rec["outcomes"].items()))
        w.writerow(row)
    return buf.getvalue()
