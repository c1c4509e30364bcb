"""An interactive 3-D view of flights over their map: one self-contained HTML file (plotly) that opens offline.

The optional extra ``3d`` (``pip install -e ".[3d]"``) installs plotly. The file embeds plotly.js (about 4.7 MB),
so it opens in any browser with no network. The map is drawn as a surface in the site's frame (heights minus the
site's height), subsampled to at most :data:`SURFACE_POINTS` per side over the flights' region; each flight is a
line, the site a marker.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.mapsite import MapSite
from mss_casadi.plotting.terrainmap import map_region

__all__ = ["SURFACE_POINTS", "flight_figure", "write_flight_html"]

#: Largest number of grid points per side of the surface.
SURFACE_POINTS = 200
#: The surface covers the flights' region times this.
MARGIN = 1.15
#: Colours of the flights, in turn (the first is magenta: it stands out from the height colour map).
COLOURS = ("magenta", "orange", "cyan", "red", "gold", "lime", "saddlebrown", "blue")


def _plotly():
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise ConfigError(
            "the 3-D view needs plotly, the optional extra '3d': pip install -e \".[3d]\" (or pip install plotly)"
        ) from None
    return go


def _paths(flights) -> list[tuple[str, np.ndarray]]:
    """The flights' positions as float arrays, each checked to be N x 3."""
    paths = []
    for name, r in flights:
        r = np.asarray(r, dtype=float)
        if r.ndim != 2 or r.shape[1] != 3 or r.shape[0] < 1:
            raise ConfigError(f"flight {name!r}: positions must be an N x 3 array, got shape {r.shape}")
        paths.append((name, r))
    return paths


def flight_figure(ms: MapSite, flights: Sequence[tuple[str, np.ndarray]], title: str = ""):
    """The plotly figure of ``flights`` over the map of ``ms``.

    Parameters
    ----------
    ms : MapSite
        The map and the site (:func:`~mss_casadi.model.mapsite.map_site`).
    flights : sequence of (str, numpy.ndarray)
        Each flight's name and its positions (N x 3) in the site's frame [m].
    title : str, optional
        The figure's title.

    Returns
    -------
    plotly.graph_objects.Figure
        The surface, the flights and the site.

    Raises
    ------
    ConfigError
        If plotly is not installed (the fix names the extra), or a flight is not an N x 3 array.
    """
    go = _plotly()
    paths = _paths(flights)
    reach = max([float(np.max(np.abs(r[:, :2]))) for _, r in paths] + [100.0])
    x, y, z = map_region(ms, min(MARGIN * reach, ms.room_m), SURFACE_POINTS)
    data = [
        go.Surface(
            x=x,
            y=y,
            z=z,
            colorscale="earth",
            showscale=True,
            colorbar={"title": {"text": "height [m]"}},
            name="map",
            opacity=1.0,
        )
    ]
    for i, (name, r) in enumerate(paths):
        data.append(
            go.Scatter3d(
                x=r[:, 0],
                y=r[:, 1],
                z=r[:, 2],
                mode="lines",
                name=name,
                line={"color": COLOURS[i % len(COLOURS)], "width": 6},
            )
        )
    data.append(
        go.Scatter3d(
            x=[0.0],
            y=[0.0],
            z=[0.0],
            mode="markers",
            name="landing site",
            marker={"color": "black", "size": 5, "symbol": "x"},
        )
    )
    top = max(float(z.max()), max(float(r[:, 2].max()) for _, r in paths))
    fig = go.Figure(data=data)
    fig.update_layout(
        title={"text": title},
        scene={
            "xaxis": {"title": {"text": "east of the site [m]"}},
            "yaxis": {"title": {"text": "north of the site [m]"}},
            "zaxis": {"title": {"text": "height above the site [m]"}, "range": [float(z.min()), top * 1.05]},
            "aspectmode": "manual",
            "aspectratio": {"x": 1.0, "y": 1.0, "z": 0.6},
        },
        legend={"x": 0.0, "y": 1.0},
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
    )
    return fig


def write_flight_html(
    ms: MapSite, flights: Sequence[tuple[str, np.ndarray]], path: str | Path, title: str = ""
) -> Path:
    """Write :func:`flight_figure` as one self-contained HTML file (plotly.js embedded: it opens offline).

    Parameters
    ----------
    ms : MapSite
        The map and the site.
    flights : sequence of (str, numpy.ndarray)
        Each flight's name and positions (N x 3) in the site's frame [m].
    path : str or pathlib.Path
        The file (``.html``); missing folders are created.
    title : str, optional
        The figure's title.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    fig = flight_figure(ms, flights, title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.write_html(str(path), include_plotlyjs=True, full_html=True)
    return path
