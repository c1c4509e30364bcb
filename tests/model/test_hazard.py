"""Hazard detection at the lander's scale (ALHAT's deterministic rule) on maps built here, worked by hand."""

import math

import numpy as np
import pytest

from mss_casadi.errors import ConfigError
from mss_casadi.model.hazard import hazard_map, site_safety
from mss_casadi.model.terrainmap import TerrainMap

X = np.arange(0.0, 201.0, 1.0)


def test_a_plane_has_its_slope_and_no_roughness():
    # z = 0.1 x + 0.05 y: slope atan(hypot(0.1, 0.05)) = 6.38 deg everywhere, a plane fits exactly (roughness 0)
    m = TerrainMap(0.1 * X[None, :] + 0.05 * X[:, None], X, X)
    hm = hazard_map(m, (100.0, 100.0), 20.0)
    np.testing.assert_allclose(hm.slope_deg, math.degrees(math.atan(math.hypot(0.1, 0.05))), rtol=1e-9)
    assert np.max(np.abs(hm.roughness_m)) < 1e-9 and hm.safe.all()
    assert hm.footprint_m == 10.0  # 5 cells either side of a 1 m grid: the lander's 10 m


def test_a_steep_plane_is_unsafe():
    m = TerrainMap(math.tan(math.radians(12.0)) * X[None, :] + 0.0 * X[:, None], X, X)
    hm = hazard_map(m, (100.0, 100.0), 20.0)
    np.testing.assert_allclose(hm.slope_deg, 12.0, rtol=1e-9)
    assert not hm.safe.any()


def test_a_rock_is_roughness_and_the_nearest_safe_cell_is_beside_it():
    # flat ground and a 1 m block (3 x 3 cells) at (100, 100): under a lander over it the plane fitted to the
    # 11 x 11 points lies a little above 0 (9 of 121 points at 1 m: 9/121 m at the centre), the block's top
    # 1 - 9/121 m above it (by hand: the plane is flat by symmetry, its height the mean)
    z = np.zeros((X.size, X.size))
    z[99:102, 99:102] = 1.0
    m = TerrainMap(z, X, X)
    rep = site_safety(m, (100.0, 100.0), 30.0)
    assert rep["roughness_m"] == pytest.approx(1.0 - 9.0 / 121.0, abs=1e-12) and rep["slope_deg"] < 1e-9
    assert not rep["safe"]
    # the nearest cell whose footprint misses the block: 7 cells away along an axis (the block's edge at 101,
    # the footprint's at 107 - 5 = 102)
    assert rep["nearest_safe_distance_m"] == pytest.approx(7.0)
    assert 0.9 < rep["safe_fraction"] < 1.0


def test_a_map_coarser_than_the_lander_uses_three_cells():
    x = np.arange(0.0, 1001.0, 50.0)
    hm = hazard_map(TerrainMap(0.0 * x[None, :] + 0.0 * x[:, None], x, x), (500.0, 500.0), 200.0)
    assert hm.footprint_m == 100.0


def test_a_square_off_the_map_is_refused():
    with pytest.raises(ConfigError, match="off the map"):
        hazard_map(TerrainMap(np.zeros((X.size, X.size)), X, X), (5000.0, 0.0), 10.0)
