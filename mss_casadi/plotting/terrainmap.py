"""Figure of a flight over an elevation map: the map's radial profile and step envelope, a plan view, a 3-D view.

The flight was flown over the map's nested-step envelope (:func:`mss_casadi.model.mapsite.map_terrain`); the
figure shows it against the map itself. Every height is in the site's frame: the map's height minus the site's
height, so the landing site is at z = 0 and the flight frame's positions are drawn as they are.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import LightSource, Normalize
from matplotlib.ticker import MaxNLocator

from mss_casadi.errors import ConfigError
from mss_casadi.model.envelope import radial_profile
from mss_casadi.model.mapsite import MapSite
from mss_casadi.plotting.common import plt, save_figure, terrain_outline

__all__ = ["map_flight_figure", "plot_map_flight", "hillshade", "map_region", "CMAP"]

#: Largest number of grid points per side of the 3-D surface (the map is subsampled to it, for speed).
SURFACE_POINTS = 150
#: Largest number of grid points per side of the plan view's hillshade and contours.
PLAN_POINTS = 800
#: The plan and 3-D views cover the flight's region times this (so the last step, beyond its edge, is seen).
MARGIN = 1.25
#: The profile panel shows heights up to this many times the highest step (the flight above it is cut off).
PROFILE_HEADROOM = 3.0
#: Colour map of the heights (plan view and 3-D surface).
CMAP = "gist_earth"
#: Colour of the flight in every panel (it stands out from the colour map), and of the envelope's steps.
FLIGHT = "magenta"
STEPS = "tab:red"
#: The plan view gets an inset zoomed on the ground track when the track spans less than this fraction of it.
ZOOM_BELOW = 0.3
#: The profile's distance axis is logarithmic beyond the pad when it spans more than this many pad widths.
LOG_ABOVE = 30.0


def _region(site: MapSite, half_width: float):
    """Map axes and heights (site frame: offsets from the site, heights minus its height) of a square on the map."""
    sx, sy = site.site
    x, y = np.asarray(site.tmap.x), np.asarray(site.tmap.y)
    jx = np.flatnonzero(np.abs(x - sx) <= half_width)
    iy = np.flatnonzero(np.abs(y - sy) <= half_width)
    z = np.asarray(site.tmap.z)[iy[0] : iy[-1] + 1, jx[0] : jx[-1] + 1]
    return x[jx] - sx, y[iy] - sy, z - site.site_height_m


def _subsample(x: np.ndarray, y: np.ndarray, z: np.ndarray, n: int):
    """Every k-th grid point (the same k on both axes) so that neither side has more than about ``n`` points."""
    k = max(1, math.ceil(max(z.shape) / n))
    return x[::k], y[::k], z[::k, ::k]


def map_region(site: MapSite, half_width: float, points: int):
    """The map around the site in the site's frame, subsampled to at most about ``points`` per side.

    Parameters
    ----------
    site : MapSite
        The map and the site.
    half_width : float
        Half-width of the square around the site [m].
    points : int
        Largest number of grid points per side (every k-th point is kept, the same k on both axes).

    Returns
    -------
    tuple of numpy.ndarray
        ``(x, y, z)``: offsets from the site [m] and heights minus the site's height [m], ``z[i, j]`` at
        ``(x[j], y[i])``.
    """
    return _subsample(*_region(site, half_width), points)


def _flight_radius(site: MapSite, result) -> float:
    """Half-width [m] of the square drawn: the flight's region (:meth:`MapSite.reach_radius`, path included) + MARGIN."""
    r = np.asarray(result.trajectory.r)
    q = float(np.max(np.maximum(np.abs(r[:, 0]), np.abs(r[:, 1])))) if r.size else 0.0
    return MARGIN * max(site.reach_radius(result.config.scenario.r0), q)


def _profile_panel(ax, site: MapSite, result) -> None:
    """(a): the map's highest ground within each infinity-norm radius, the step envelope over it, and the flight."""
    q, h = radial_profile(site.tmap, site.site)
    ter = site.terrain
    r = np.asarray(result.trajectory.r)
    q_flight = np.maximum(np.abs(r[:, 0]), np.abs(r[:, 1]))
    top = min(float(q[-1]), 1.1 * max(float(ter.widths[-1]), float(q_flight.max(initial=0.0))))
    ax.fill_between(q, h, min(0.0, float(h.min())), color="0.8", lw=0, label="map: highest ground within q")
    ax.plot(q, h, color="0.35", lw=1.0)
    xs, zs = terrain_outline(ter, extent=max(top, float(ter.widths[-1])))
    keep = xs >= 0
    ax.plot(xs[keep], zs[keep], color=STEPS, lw=1.6, label="step envelope (flown)")
    for w, hj in zip(ter.widths, ter.heights, strict=True):
        ax.annotate(
            f"{hj:g} m", (w, hj), xytext=(-3, 3), textcoords="offset points", ha="right", fontsize=7, color=STEPS
        )
    ax.plot(q_flight, r[:, 2], color=FLIGHT, lw=1.2, label="flight: max(|x|, |y|) against z")
    ax.plot([0], [0], "kx", ms=7, label="landing site")
    ax.set_xlim(0.0, top)
    ground = max(float(ter.heights[-1]), float(h.max()))
    ceiling = PROFILE_HEADROOM * ground
    if float(r[:, 2].max()) > ceiling:  # the flight starts far above the ground: keep the steps readable
        ax.set_ylim(-0.03 * ceiling, ceiling)
        ax.text(
            0.98,
            0.03,
            f"the flight starts at z = {r[0, 2]:.0f} m, above this panel",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=8,
            color=FLIGHT,
        )
    lin = max(float(ter.widths[0]), min(site.tmap.spacing))
    log = top > LOG_ABOVE * lin
    if log:  # steps from the pad to kilometres: linear up to the pad, logarithmic beyond
        ax.set_xscale("symlog", linthresh=lin, linscale=0.5)
    ax.set(
        title="(a) radial profile and step envelope",
        xlabel="infinity-norm distance from the site q = max(|x|, |y|) [m]"
        + (f" (logarithmic beyond {lin:.0f} m)" if log else ""),
        ylabel="height above the site [m]",
    )
    ax.legend(fontsize=8, loc="upper right")


def hillshade(ax, site: MapSite, half_width: float, norm: Normalize, contours: int) -> tuple[float, ...]:
    """Hillshade of the square of ``half_width`` around the site on ``ax``, with ``contours`` contour levels.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axis (east against north of the site, metres).
    site : MapSite
        The map and the site; heights are drawn in the site's frame (the map minus the site's height).
    half_width : float
        Half-width of the square [m].
    norm : matplotlib.colors.Normalize
        The heights' colour scale (:data:`CMAP`).
    contours : int
        Number of contour levels (0: none).

    Returns
    -------
    tuple of float
        The image's extent ``(x0, x1, y0, y1)`` [m] from the site.
    """
    x, y, z = _subsample(*_region(site, half_width), PLAN_POINTS)
    dx, dy = float(x[1] - x[0]), float(y[1] - y[0])
    ls = LightSource(azdeg=315, altdeg=45)
    # shade() takes row 0 as the top (north) of the image; our row 0 is the south: flip to shade, flip back
    rgb = ls.shade(z[::-1], cmap=plt.get_cmap(CMAP), norm=norm, blend_mode="soft", vert_exag=1.0, dx=dx, dy=dy)
    ext = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    ax.imshow(rgb[::-1], origin="lower", extent=ext, interpolation="bilinear")
    if contours and z.max() > z.min():
        levels = np.linspace(float(z.min()), float(z.max()), contours + 2)[1:-1]
        cs = ax.contour(x, y, z, levels=levels, colors="k", linewidths=0.4, alpha=0.6)
        ax.clabel(cs, fontsize=6, fmt="%.0f")
    return ext


def _track(ax, site: MapSite, result, *, labels: bool) -> None:
    """The envelope's step edges, the ground track, its start and the site on a plan view."""
    for j, w in enumerate(site.terrain.widths):
        sq = np.array([[-w, -w], [w, -w], [w, w], [-w, w], [-w, -w]])
        label = "envelope step edges" if labels and j == 0 else None
        ax.plot(sq[:, 0], sq[:, 1], color=STEPS, lw=0.9, ls="--", label=label)
    r = np.asarray(result.trajectory.r)
    ax.plot(r[:, 0], r[:, 1], color=FLIGHT, lw=1.8, label="ground track" if labels else None)
    ax.plot(r[0, 0], r[0, 1], "o", color=FLIGHT, ms=5, label="start" if labels else None)
    ax.plot(0, 0, "x", color="k", ms=9, mew=2, label="landing site" if labels else None)


def _plan_panel(fig, ax, site: MapSite, result, half_width: float, norm: Normalize) -> None:
    """(b): the map as a hillshade with contours, the envelope's step edges and the flight's ground track."""
    ext = hillshade(ax, site, half_width, norm, contours=10)
    _track(ax, site, result, labels=True)
    ax.set_xlim(ext[0], ext[1])
    ax.set_ylim(ext[2], ext[3])
    ax.set_aspect("equal")
    ax.set(title="(b) plan view: hillshade, contours [m], ground track", xlabel="east of the site x [m]")
    ax.set_ylabel("north of the site y [m]")
    ax.legend(fontsize=8, loc="upper left", framealpha=0.85)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=CMAP), ax=ax, shrink=0.8, label="height above the site [m]")
    r = np.asarray(result.trajectory.r)
    near = 1.2 * max(float(np.max(np.abs(r[:, :2]))), site.pad_m)
    if near < ZOOM_BELOW * half_width:  # the track is small on the region: zoom on it in an inset
        ins = ax.inset_axes((0.56, 0.02, 0.42, 0.42))
        hillshade(ins, site, near, norm, contours=6)
        _track(ins, site, result, labels=False)
        ins.set_xlim(-near, near)
        ins.set_ylim(-near, near)
        ins.set_aspect("equal")
        ins.tick_params(labelsize=6, pad=1)
        ins.xaxis.set_major_locator(MaxNLocator(4))
        ins.yaxis.set_major_locator(MaxNLocator(4))
        ins.text(
            0.03,
            0.97,
            f"zoom on the track: {2 * near:.0f} m square",
            transform=ins.transAxes,
            fontsize=7,
            va="top",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85},
        )
        ax.indicate_inset_zoom(ins, edgecolor="k", lw=0.8)


def _surface_panel(fig, spec, site: MapSite, result, half_width: float, norm: Normalize) -> None:
    """(c): the map's surface (subsampled to about SURFACE_POINTS per side) and the flight, in 3-D."""
    x, y, z = _subsample(*_region(site, half_width), SURFACE_POINTS)
    ax = fig.add_subplot(spec, projection="3d")
    ax.computed_zorder = False  # draw the flight over the surface, not sorted into it
    xx, yy = np.meshgrid(x, y)
    ax.plot_surface(
        xx, yy, z, cmap=CMAP, norm=norm, linewidth=0, antialiased=False, rcount=z.shape[0], ccount=z.shape[1], zorder=1
    )
    r = np.asarray(result.trajectory.r)
    ax.plot(r[:, 0], r[:, 1], r[:, 2], color=FLIGHT, lw=2.0, zorder=5, label=f"flight ({result.summary.law})")
    ax.scatter([r[0, 0]], [r[0, 1]], [r[0, 2]], color=FLIGHT, marker="o", s=20, zorder=6, label="start")
    ax.scatter([0], [0], [0], color="k", marker="x", s=50, zorder=6, label="landing site")
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
    aspect = 0.6
    z_span = max(float(z.max()), float(r[:, 2].max())) - min(float(z.min()), 0.0)
    exaggeration = aspect * float(x[-1] - x[0]) / z_span if z_span > 0 else 1.0
    ax.set_title(f"(c) the map and the flight in 3-D (z above the site, heights x {exaggeration:.2g})", pad=0)
    ax.set_box_aspect((1, 1, aspect), zoom=0.92)
    ax.view_init(elev=30, azim=-60)
    ax.legend(fontsize=8, loc="upper left")


def map_flight_figure(site: MapSite, result):
    """The figure of a flight over a map (a matplotlib Figure); :func:`plot_map_flight` writes it.

    Panels: (a) the map's radial profile around the site (:func:`~mss_casadi.model.envelope.radial_profile`,
    the highest ground within each infinity-norm distance) with the step envelope flown over it and the flight;
    (b) the plan view: the map as a hillshade with contours, the envelope's step edges and the ground track;
    (c) the map's surface and the flight in 3-D. (b) and (c) cover the square of the flight's region around the
    site (:meth:`~mss_casadi.model.mapsite.MapSite.reach_radius`, the path included) and a quarter more, as far
    as the map goes; (b) has an inset zoomed on the ground track when the track is small on that square.

    Parameters
    ----------
    site : MapSite
        The map, the site and the envelope the flight was flown over.
    result : SimulationResult
        The flight (:func:`mss_casadi.integrate.simulate.simulate` over the envelope).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    half_width = _flight_radius(site, result)
    _, _, z = _region(site, half_width)
    norm = Normalize(vmin=float(z.min()), vmax=float(z.max()) if z.max() > z.min() else float(z.min()) + 1.0)
    fig = plt.figure(figsize=(19, 6.2), layout="constrained")
    gs = fig.add_gridspec(1, 3, width_ratios=[1.0, 1.1, 1.1])
    _profile_panel(fig.add_subplot(gs[0, 0]), site, result)
    _plan_panel(fig, fig.add_subplot(gs[0, 1]), site, result, half_width, norm)
    _surface_panel(fig, gs[0, 2], site, result, half_width, norm)
    s = result.summary
    try:
        clearance = f"{site.min_clearance(result.trajectory.r)[0]:.2f} m"
    except ConfigError:
        clearance = "not known (the path leaves the map)"
    name = Path(site.spec).name
    fig.suptitle(
        f"{s.law} over the map {name}: site ({site.site[0]:.1f}, {site.site[1]:.1f}) m at "
        f"{site.site_height_m:.1f} m; {s.status}, fuel {s.fuel_used_kg:.1f} kg, "
        f"smallest height above the map {clearance}"
    )
    return fig


def plot_map_flight(site: MapSite, result, path: str | Path) -> list[Path]:
    """The figure of a flight over a map (:func:`map_flight_figure`) as ``path`` (PNG and PDF).

    Parameters
    ----------
    site : MapSite
        The map, the site and the envelope the flight was flown over.
    result : SimulationResult
        The flight (:func:`mss_casadi.integrate.simulate.simulate` over the envelope).
    path : str or pathlib.Path
        The figure's file; the suffix is replaced by ``.png`` and ``.pdf``.

    Returns
    -------
    list of pathlib.Path
        The files written: the PNG, then the PDF.

    Examples
    --------
    The paper's two steps as a map (20 m cells): their envelope is the steps themselves, flown from near them.

    >>> import pathlib, tempfile
    >>> from mss_casadi.integrate.simulate import simulate
    >>> from mss_casadi.model.config import Config, Terrain
    >>> from mss_casadi.model.envelope import step_envelope, steps_as_map
    >>> from mss_casadi.model.mapsite import MapSite
    >>> tmap = steps_as_map(Terrain((300.0, 600.0), (400.0, 800.0)), half_width_m=1500.0, resolution_m=20.0)
    >>> site = MapSite("steps", tmap, (0.0, 0.0), 0.0, step_envelope(tmap, n=2))
    >>> cfg = Config().with_(terrain={"heights": site.terrain.heights, "widths": site.terrain.widths},
    ...                      scenario={"r0": (600.0, 300.0, 1500.0), "v0": (-40.0, -10.0, 5.0)})
    >>> res = simulate("mss-otalg", cfg)
    >>> files = plot_map_flight(site, res, pathlib.Path(tempfile.mkdtemp()) / "flight")
    >>> site.terrain.widths, res.summary.status, [f.suffix for f in files]
    ((400.0, 800.0), 'landed', ['.png', '.pdf'])
    """
    return save_figure(map_flight_figure(site, result), path)
