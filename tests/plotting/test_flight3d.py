"""The interactive 3-D view (issue 23, section 3): one self-contained HTML file that renders offline.

The render test opens the file in headless Chromium (Debian's ``chromium``; ``.ci/run`` installs it where it
can) with the network off and reads its screenshot: the map's surface (the "earth" colour scale) and the
magenta flight must both be on it. A page whose script failed (plotly.js not embedded, a JavaScript error) is
blank white.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from mss_casadi.model.config import Terrain
from mss_casadi.model.mapsite import MapSite
from mss_casadi.model.terrainmap import TerrainMap

plotly = pytest.importorskip("plotly")

from mss_casadi.plotting.flight3d import flight_figure, write_flight_html  # noqa: E402


def _site() -> MapSite:
    x = np.arange(-1000.0, 1001.0, 10.0)
    X, Y = np.meshgrid(x, x)
    z = 150.0 * np.exp(-((X - 400.0) ** 2 + (Y + 300.0) ** 2) / 2.0e5) + 20.0 * np.sin(X / 150.0)
    tmap = TerrainMap(z=z, x=x, y=x, source="test hill")
    return MapSite(spec="test hill", tmap=tmap, site=(0.0, 0.0), site_height_m=float(z[100, 100]), terrain=Terrain())


def _flight() -> np.ndarray:
    s = np.linspace(0.0, 1.0, 200)[:, None]
    return np.hstack([700.0 * (1 - s), -500.0 * (1 - s) ** 2, 900.0 * (1 - s) ** 1.5])


def test_the_figure_holds_the_surface_the_flight_and_the_site():
    fig = flight_figure(_site(), [("mss-otalg", _flight())], title="t")
    kinds = [type(d).__name__ for d in fig.data]
    assert kinds == ["Surface", "Scatter3d", "Scatter3d"]
    assert fig.data[1].name == "mss-otalg" and len(fig.data[1].x) == 200
    assert max(fig.data[0].z.shape) <= 200  # subsampled


def test_the_file_embeds_plotly_js(tmp_path):
    path = write_flight_html(_site(), [("law", _flight())], tmp_path / "v.html")
    text = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 3_000_000  # plotly.js itself, not a link to a CDN
    assert '<script src="http' not in text and "<script src='http" not in text  # no script fetched from a network


def test_a_bad_flight_is_refused(tmp_path):
    from mss_casadi.errors import ConfigError

    with pytest.raises(ConfigError, match="N x 3"):
        flight_figure(_site(), [("law", np.zeros((5, 2)))])


@pytest.mark.skipif(shutil.which("chromium") is None, reason="headless Chromium (Debian's chromium) not installed")
def test_it_renders_in_headless_chromium(tmp_path):
    path = write_flight_html(_site(), [("law", _flight())], tmp_path / "v.html")
    shot = tmp_path / "shot.png"
    cmd = [
        "chromium", "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars",
        "--window-size=1000,800", "--virtual-time-budget=15000", f"--screenshot={shot}", path.as_uri(),
    ]  # fmt: skip
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert shot.is_file(), "Chromium wrote no screenshot"
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    magenta = (r > 0.8) & (g < 0.35) & (b > 0.8)
    coloured = (np.abs(r - g) > 0.08) | (np.abs(g - b) > 0.08)  # not white, grey or black (blank page: < 1 %)
    assert magenta.sum() > 100, f"no flight on the screenshot ({int(magenta.sum())} magenta pixels)"
    assert coloured.mean() > 0.05, f"no surface on the screenshot ({coloured.mean():.1%} coloured pixels)"
