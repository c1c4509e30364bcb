"""Figures of the terrain study (:mod:`mss_casadi.studies.terrain`): plan views, clearance over time, box plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import Normalize

from mss_casadi.laws.registry import law_labels
from mss_casadi.model.mapsite import map_site
from mss_casadi.plotting.common import plt, save_figure
from mss_casadi.plotting.terrainmap import hillshade
from mss_casadi.status import FAILED, LANDED

__all__ = ["plot_plans", "plot_clearance", "plot_boxes", "until_contact"]

#: The plan views cover the flights' region times this.
MARGIN = 1.15
#: Smallest clearance drawn on the logarithmic axis [m] (the touchdown height is 0.05 m).
CLEARANCE_FLOOR_M = 0.01
#: Smallest half-width of a plan view [m].
PLAN_MIN_M = 500.0
#: Linear range of the symmetric-log clearance axis of the box plots [m] (contacts are negative).
SYMLOG_M = 0.1


def _colours(laws) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {law: cmap(i % 10) for i, law in enumerate(laws)}


def until_contact(f) -> int:
    """Number of samples of a flight up to its first point below the map (all of them if none).

    Parameters
    ----------
    f : Flight
        A flight of the terrain study (:class:`mss_casadi.studies.terrain.Flight`): its ``clearance`` [m].

    Returns
    -------
    int
        The samples to draw: through the first one with a negative clearance.
    """
    below = np.flatnonzero(f.clearance < 0)
    return int(below[0]) + 1 if below.size else len(f.t)


def _legend(laws, labels, colours) -> list:
    return [plt.Line2D([], [], color=colours[law], lw=1.6, label=labels.get(law, law)) for law in laws]


def _grid(n: int, per_row: int = 3) -> tuple[int, int]:
    cols = min(n, per_row)
    return math.ceil(n / cols), cols


def plot_plans(result, path: str | Path) -> list[Path]:
    """One plan view per map: the map (hillshade, contours) around the site with every law's ground track.

    Parameters
    ----------
    result : TerrainStudy
        The study, with its flights (the first state of each map, a_p = 0).
    path : str or pathlib.Path
        Output path (PNG and PDF).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    labels, colours = law_labels(), _colours(result.laws)
    rows, cols = _grid(len(result.maps))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 4.8 * rows + 0.6), squeeze=False)
    for i, (m, cc) in enumerate(zip(result.maps, result.campaigns)):
        ax = axes.flat[i]
        ms = map_site(cc.base.terrain)
        mine = [f for f in result.flights if f.map_index == i]
        reach = max([float(np.max(np.abs(f.r[:, :2]))) for f in mine] + [PLAN_MIN_M])
        half = min(MARGIN * reach, ms.room_m)
        z = np.asarray(ms.tmap.z) - ms.site_height_m
        norm = Normalize(float(np.percentile(z, 1)), float(np.percentile(z, 99)))
        hillshade(ax, ms, half, norm, contours=8)
        for f in mine:
            k = until_contact(f)
            ls = "-" if f.status == LANDED else ":"
            ax.plot(f.r[:k, 0], f.r[:k, 1], ls, color=colours[f.law], lw=1.4)
            ax.plot(f.r[0, 0], f.r[0, 1], "o", color=colours[f.law], ms=3)
            if k < len(f.t):  # the first contact with the map
                ax.plot(f.r[k - 1, 0], f.r[k - 1, 1], "*", color=colours[f.law], ms=11, mec="k", mew=0.6)
        ax.plot(0, 0, "x", color="k", ms=8, mew=2)
        ax.set(xlim=(-half, half), ylim=(-half, half), aspect="equal", title=m.name)
        ax.set_xlabel("east of the site [m]", fontsize=8)
        ax.set_ylabel("north of the site [m]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(result.maps) :]:
        ax.set_visible(False)
    handles = _legend(result.laws, labels, colours)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=8, frameon=False)
    fig.suptitle(
        "Ground tracks of the first state of each map (a_p = 0; dotted: not landed safely; star: first contact "
        "with the map; x: the site)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.1 if rows == 1 else 0.06, 1, 0.96), h_pad=2.5)
    return save_figure(fig, path)


def plot_clearance(result, path: str | Path) -> list[Path]:
    """Height above the map against time to touchdown, one panel per law, one line per map, their envelope shaded.

    Parameters
    ----------
    result : TerrainStudy
        The study, with its flights.
    path : str or pathlib.Path
        Output path (PNG and PDF).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    labels = law_labels()
    rows, cols = _grid(len(result.laws), 4)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows + 0.5), squeeze=False, sharey=True)
    cmap = plt.get_cmap("viridis")
    grid_tgo = np.linspace(0.0, 1.0, 400)
    for k, law in enumerate(result.laws):
        ax = axes.flat[k]
        mine = [f for f in result.flights if f.law == law]
        curves = []
        for f in mine:
            k = until_contact(f)
            tgo = f.t[k - 1] - f.t[:k]
            c = np.maximum(f.clearance[:k], CLEARANCE_FLOOR_M)
            colour = cmap(f.map_index / max(1, len(result.maps) - 1))
            ax.plot(tgo, c, color=colour, lw=1.0, ls="-" if f.status == LANDED else ":")
            if k < len(f.t):
                ax.plot(0.0, CLEARANCE_FLOOR_M, "*", color=colour, ms=10, mec="k", mew=0.6, clip_on=False)
            curves.append((tgo[::-1], c[::-1]))
        if len(curves) > 1:  # the envelope over the maps, on the common span of time to go
            span = min(t[-1] for t, _ in curves)
            tg = grid_tgo * span
            stack = np.array([np.interp(tg, t, c) for t, c in curves])
            ax.fill_between(tg, stack.min(axis=0), stack.max(axis=0), color="0.8", alpha=0.5, lw=0)
        ax.set_yscale("log")
        ax.set_xlim(left=0.0)
        ax.invert_xaxis()
        ax.set_title(labels.get(law, law), fontsize=9)
        ax.set_xlabel("time to touchdown [s]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[: len(result.laws) : cols]:
        ax.set_ylabel("height above the map [m]", fontsize=8)
    for ax in axes.flat[len(result.laws) :]:
        ax.set_visible(False)
    handles = [
        plt.Line2D([], [], color=cmap(i / max(1, len(result.maps) - 1)), label=m.name)
        for i, m in enumerate(result.maps)
    ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), fontsize=8, frameon=False)
    fig.suptitle(
        "Height above the map against time to touchdown (or to the first contact, star), first state of each map "
        "(a_p = 0; grey: the envelope over the maps)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    return save_figure(fig, path)


def _box(ax, data, positions, colour, width: float) -> None:
    kept = [(d, p) for d, p in zip(data, positions) if len(d)]
    if not kept:
        return
    bp = ax.boxplot([d for d, _ in kept], positions=[p for _, p in kept], widths=width, patch_artist=True)
    for patch in bp["boxes"]:
        patch.set(facecolor=colour, alpha=0.6)
    for med in bp["medians"]:
        med.set(color="k")


def plot_boxes(result, path: str | Path) -> list[Path]:
    """Box plots per law and map class: fuel of the safe landings, smallest clearance of the runs that did not fail.

    Parameters
    ----------
    result : TerrainStudy
        The study.
    path : str or pathlib.Path
        Output path (PNG and PDF).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    labels = law_labels()
    classes = list(dict.fromkeys(m.kind for m in result.maps))
    cmap = plt.get_cmap("Set2")
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(max(8.0, 0.75 * len(result.laws) * max(1, len(classes))), 9.5))
    width = 0.8 / max(1, len(classes))
    for c, kind in enumerate(classes):
        rows = [r for i, m in enumerate(result.maps) if m.kind == kind for r in result.rows[i]]
        fuel = [[r.fuel_used_kg for r in rows if r.law == law and r.status == LANDED] for law in result.laws]
        clear = [
            [r.min_terrain_clearance_m for r in rows if r.law == law and r.status != FAILED] for law in result.laws
        ]
        speed = [
            [float(np.linalg.norm(r.final_velocity_mps)) for r in rows if r.law == law and r.status != FAILED]
            for law in result.laws
        ]
        pos = [k + (c - (len(classes) - 1) / 2) * width for k in range(len(result.laws))]
        _box(a1, fuel, pos, cmap(c), 0.85 * width)
        _box(a2, clear, pos, cmap(c), 0.85 * width)
        _box(a3, speed, pos, cmap(c), 0.85 * width)
    ticks = [labels.get(law, law) for law in result.laws]
    for ax in (a1, a2, a3):
        ax.set_xticks(range(len(result.laws)), ticks if ax is a3 else [], rotation=20, fontsize=8)
        ax.set_xlim(-0.6, len(result.laws) - 0.4)
        ax.grid(axis="y", alpha=0.3)
    a1.set_ylabel("fuel used [kg]\n(safe landings)", fontsize=9)
    a2.set_ylabel("smallest height above\nthe map [m] (< 0: contact)", fontsize=9)
    a2.set_yscale("symlog", linthresh=SYMLOG_M)
    a2.axhline(0.0, color="tab:red", lw=0.8)
    a3.set_ylabel("speed at the end\n[m/s] (runs not failed)", fontsize=9)
    a3.set_yscale("log")
    handles = [plt.Rectangle((0, 0), 1, 1, facecolor=cmap(c), alpha=0.6, label=k) for c, k in enumerate(classes)]
    a1.legend(handles=handles, fontsize=8, loc="best")
    n = result.grid.n
    fig.suptitle(f"Across the maps: {len(result.maps)} maps x {n} states x {len(result.grid.cases)} cases per law")
    fig.tight_layout()
    return save_figure(fig, path)
