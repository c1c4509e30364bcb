"""The terrain study (not in the paper): every law over synthetic maps and a real DEM (:mod:`mss_casadi.analyses.terrain`).

``run`` writes the synthetic maps (once), runs or resumes one Monte Carlo campaign per map into one store
(:func:`mss_casadi.campaign.campaigns.run_stored`, one call and one progress bar per map, since each map has
its own sample of Table 1's states) and re-flies the first state of every map with every law (a_p = 0, the
campaign integrator) for the figures; ``write`` writes the tables (Markdown, CSV) and the figures;
``report`` is the section of ``report.md``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mss_casadi.analyses.terrain import (
    CLASS_STEM,
    DEFAULT_STORE,
    DEM_CLASS,
    DEM_FILE,
    TABLE_STEM,
    TERRAIN_LAWS,
    StudyMap,
    TerrainGrid,
    class_statistics,
    map_campaign,
    map_statistics,
    study_maps,
    table_csv,
    table_markdown,
)
from mss_casadi.campaign.campaigns import Executed, run_stored
from mss_casadi.campaign.rows import RunRow, run_config
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.integrate.fastsim import DEFAULT_BATCH
from mss_casadi.laws.registry import law_labels
from mss_casadi.laws.userlaws import resolve_laws
from mss_casadi.model.config import Config
from mss_casadi.outputs import output_dir

__all__ = ["TerrainStudy", "Flight", "MAPS_FOLDER", "run", "write", "report"]

#: Folder of the synthetic maps, beside the store (``results/terrain-maps/``).
MAPS_FOLDER = "terrain-maps"
#: File stems of the figures (:mod:`mss_casadi.plotting.terrain`).
PLAN_FIGURE, CLEARANCE_FIGURE, BOX_FIGURE = "terrain_plans", "terrain_clearance", "terrain_boxes"
#: The interactive 3-D view of the first map's flights (written when plotly, the extra "3d", is installed).
HTML_VIEW = "terrain_3d.html"


@dataclass
class Flight:
    """One re-flown flight of the figures: the first state of a map, one law, a_p = 0."""

    map_index: int
    """Index of the map in :attr:`TerrainStudy.maps`."""
    law: str
    """The law."""
    status: str
    """Its outcome."""
    t: np.ndarray
    """Times [s]."""
    r: np.ndarray
    """Positions (N x 3) in the site's frame [m]."""
    clearance: np.ndarray
    """Height above the map along the path [m] (NaN off the map)."""


@dataclass
class TerrainStudy(Executed):
    """Every map's campaign, rows and statistics, and the figures' flights; ``executed``, ``wall_time_s`` and
    ``store_path`` as in :class:`~mss_casadi.campaign.campaigns.Executed`."""

    grid: TerrainGrid
    """The maps and the sample."""
    laws: tuple[str, ...]
    """The laws flown, in table order."""
    maps: list[StudyMap]
    """The maps, in table order."""
    campaigns: list[CampaignConfig]
    """The campaign of each map."""
    rows: list[list[RunRow]]
    """Stored rows of each map (laws x cases x n)."""
    statistics: list[dict]
    """One record per map, case and law (:func:`~mss_casadi.analyses.terrain.map_statistics`)."""
    classes: list[dict]
    """One record per map class (and all maps), case and law (:func:`~mss_casadi.analyses.terrain.class_statistics`)."""
    flights: list[Flight] = field(default_factory=list)
    """The figures' flights (first state of each map, every law, a_p = 0)."""

    def to_dict(self) -> dict:
        """The grid, laws, maps, every record and what this call computed (``--json``)."""
        return {
            "grid": {f.name: getattr(self.grid, f.name) for f in fields(self.grid)},
            "laws": list(self.laws),
            "maps": [
                {
                    "name": m.name,
                    "class": m.kind,
                    "map": DEM_FILE if m.kind == DEM_CLASS else m.spec,  # not this machine's path of matplotlib
                    "site": list(m.site),
                    "campaign_id": cc.campaign_id,
                    "envelope": {"heights": list(cc.base.terrain.heights), "widths": list(cc.base.terrain.widths)},
                }
                for m, cc in zip(self.maps, self.campaigns)
            ],
            "store": str(self.store_path) if self.store_path else None,
            "statistics": self.statistics,
            "classes": self.classes,
            "executed": self.executed,
            "wall_time_s": self.wall_time_s,
        }


def _fly(task: tuple) -> Flight | None:
    """The flight of a law from a state on a campaign's map (a_p = 0), for the figures; None if it cannot fly."""
    from mss_casadi.integrate.fastsim import simulate_fast
    from mss_casadi.laws.userlaws import ensure_laws
    from mss_casadi.model.mapsite import map_site

    cc, state, law, index = task
    try:
        ensure_laws((law,), cc.law_sources)  # a worker process re-loads a user law from its source
        cfg = run_config(cc, state, "zero", law)
        res = simulate_fast(law, cfg, steps_per_period=cc.steps_per_period)
    except Exception:  # a flight that cannot be integrated is left out of the figure; its row is in the store
        return None
    ms = map_site(cfg.terrain)
    r = np.asarray(res.trajectory.r, float)
    on = ms.tmap.contains(ms.site[0] + r[:, 0], ms.site[1] + r[:, 1])
    clearance = np.full(r.shape[0], math.nan)
    if on.any():
        clearance[on] = ms.clearance(r[on])
    return Flight(index, law, res.summary.status, np.asarray(res.trajectory.t, float), r, clearance)


def _flights(campaigns, states_per_map, laws, workers: int | None, progress: bool) -> list[Flight]:
    """The figures' flights (the first state of each map, every law), on ``workers`` processes (0: here)."""
    import concurrent.futures as cf
    import multiprocessing
    import os

    tasks = [(cc, states_per_map[i][0], law, i) for i, cc in enumerate(campaigns) for law in laws if states_per_map[i]]
    n = min(len(tasks), os.cpu_count() or 1) if workers is None else min(workers, len(tasks))
    bar = tqdm(total=len(tasks), desc="terrain: figure flights", unit="run", file=sys.stderr, disable=not progress)
    with bar:
        if n <= 1:
            out = []
            for t in tasks:
                out.append(_fly(t))
                bar.update()
        else:
            with cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) as ex:
                out = []
                for f in ex.map(_fly, tasks):  # in task order
                    out.append(f)
                    bar.update()
    return [f for f in out if f is not None]


def _run_maps(maps, campaigns, store, progress, workers, scheduler, chunk) -> tuple[list, list, int, float]:
    """Each map's campaign in turn (each has its own sample): rows, states, runs computed, wall time."""
    rows, states, executed, wall = [], [], 0, 0.0
    for i, cc in enumerate(campaigns):
        done = run_stored(
            [cc],
            store,
            multi=True,
            workers=workers,
            scheduler=scheduler,
            chunk=chunk,
            default_chunk=min(cc.n, DEFAULT_BATCH),
            progress=progress,
            desc=f"terrain {i + 1}/{len(maps)}",
            map=maps[i].name,
        )
        rows.append(done.rows[0])
        states.append(done.states)
        executed += done.executed
        wall += done.wall_time_s
    return rows, states, executed, wall


def run(
    cfg: Config | None = None,
    *,
    grid: TerrainGrid | None = None,
    laws: Sequence[str] | None = None,
    store: str | Path | None = DEFAULT_STORE,
    maps_dir: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    flights: bool = True,
    progress: bool = False,
    **campaign_options,
) -> TerrainStudy:
    """Run (or resume from ``store``) every map of ``grid`` on the base configuration ``cfg``.

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model (its ``[terrain]`` map and site are each
        map's).
    grid : TerrainGrid or None, optional
        Maps and sample; None for the default :class:`~mss_casadi.analyses.terrain.TerrainGrid`.
    laws : sequence of str or None, optional
        Law names or ``FILE.py:NAME`` specs; None for ``grid.laws``, else
        :data:`~mss_casadi.analyses.terrain.TERRAIN_LAWS`.
    store : str or pathlib.Path or None, optional
        The study's SQLite file (default ``results/terrain.sqlite``), resumed if it exists; None keeps the rows in
        memory.
    maps_dir : str or pathlib.Path or None, optional
        Folder of the synthetic maps (None: :data:`MAPS_FOLDER` beside the store, or in ``results/``).
    workers, scheduler, chunk
        As :func:`mss_casadi.campaign.campaigns.run_stored`.
    flights : bool, optional
        Re-fly the first state of each map with every law for the figures (default True).
    progress : bool, optional
        Show progress bars on stderr (default False).
    **campaign_options
        Further fields of every map's :class:`~mss_casadi.campaign.spec.CampaignConfig`.

    Returns
    -------
    TerrainStudy
        Every map's campaign, rows and statistics, and the figures' flights.

    Raises
    ------
    ConfigError
        If a law cannot be loaded, a map cannot be read or an option is out of range.
    """
    grid = grid or TerrainGrid()
    base = cfg or Config()
    names = resolve_laws(laws if laws is not None else grid.laws) or TERRAIN_LAWS
    folder = Path(maps_dir) if maps_dir is not None else (Path(store).parent if store else DEFAULT_STORE.parent)
    maps = study_maps(grid, folder / MAPS_FOLDER if maps_dir is None else folder)
    campaigns = [map_campaign(grid, m, base, names, **campaign_options) for m in maps]
    rows, states, executed, wall = _run_maps(maps, campaigns, store, progress, workers, scheduler, chunk)
    return TerrainStudy(
        grid=grid,
        laws=tuple(names),
        maps=maps,
        campaigns=campaigns,
        rows=rows,
        statistics=map_statistics(maps, rows, names, grid.cases),
        classes=class_statistics(maps, rows, names, grid.cases),
        flights=_flights(campaigns, states, names, workers, progress) if flights else [],
        executed=executed,
        wall_time_s=wall,
        store_path=Path(store) if store else None,
    )


def write(result: TerrainStudy, out: str | Path, *, figures: bool = True) -> list[Path]:
    """Write ``terrain_table.md``/``.csv``, ``terrain_classes.md``/``.csv`` and the figures (PNG and PDF).

    Parameters
    ----------
    result : TerrainStudy
        Result of :func:`run`.
    out : str or pathlib.Path
        Output folder (created if needed).
    figures : bool, optional
        Also draw the plan views, the clearance over time and the box plots, and, when plotly is installed, the
        3-D view of the first map's flights ``terrain_3d.html`` (default True).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = output_dir(out)
    labels = law_labels()
    texts = [
        (f"{TABLE_STEM}.md", table_markdown(result.statistics, result.laws, labels, by="map")),
        (f"{TABLE_STEM}.csv", table_csv(result.statistics)),
        (f"{CLASS_STEM}.md", table_markdown(result.classes, result.laws, labels, by="class")),
        (f"{CLASS_STEM}.csv", table_csv(result.classes)),
    ]
    files = []
    for name, text in texts:
        path = out / name
        path.write_text(text, encoding="utf-8")
        files.append(path)
    if figures:
        from mss_casadi.plotting.terrain import plot_boxes, plot_clearance, plot_plans

        if result.flights:
            files += plot_plans(result, out / PLAN_FIGURE)
            files += plot_clearance(result, out / CLEARANCE_FIGURE)
        files += plot_boxes(result, out / BOX_FIGURE)
        files += _html(result, out / HTML_VIEW)
    return files


def _html(result: TerrainStudy, path: Path) -> list[Path]:
    """The 3-D view of the first map's flights (:mod:`mss_casadi.plotting.flight3d`), when plotly is installed."""
    import importlib.util

    mine = [f for f in result.flights if f.map_index == 0]
    if not mine or importlib.util.find_spec("plotly") is None:  # the optional extra "3d"
        return []
    from mss_casadi.model.mapsite import map_site
    from mss_casadi.plotting.flight3d import write_flight_html
    from mss_casadi.plotting.terrain import until_contact

    labels = law_labels()
    flights = [(labels.get(f.law, f.law), f.r[: until_contact(f)]) for f in mine]
    ms = map_site(result.campaigns[0].base.terrain)
    return [write_flight_html(ms, flights, path, title=f"{result.maps[0].name}: the first state, every law")]


def report(result: TerrainStudy) -> str:
    """The study's section of ``report.md``: the maps, the class table and the figures.

    Parameters
    ----------
    result : TerrainStudy
        Result of :func:`run`.

    Returns
    -------
    str
        The Markdown section.
    """
    g = result.grid
    names = ", ".join(f"{m.name} (site {m.site[0]:g}, {m.site[1]:g})" for m in result.maps)
    md = [
        "## Terrain: every law over synthetic maps and a real DEM (not in the paper)\n",
        f"{len(result.maps)} maps ({names}) x {len(result.laws)} laws x {len(g.cases)} cases x {g.n} Table 1 "
        f"states per map (seed {g.seed}); statistics over the safe landings, every outcome counted; clearance: "
        "the smallest height above the map over each run that did not fail.\n",
        table_markdown(result.classes, result.laws, law_labels(), by="class"),
        f"Per map: [{TABLE_STEM}.md]({TABLE_STEM}.md).\n",
        f"![{PLAN_FIGURE}]({PLAN_FIGURE}.png)\n",
        f"![{CLEARANCE_FIGURE}]({CLEARANCE_FIGURE}.png)\n",
        f"![{BOX_FIGURE}]({BOX_FIGURE}.png)\n",
    ]
    return "\n".join(md)
