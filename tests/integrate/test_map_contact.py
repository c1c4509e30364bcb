"""Contact against a terrain map between output samples, in CVODES and in the campaign integrator.

The law flies the steps of ``[terrain] heights, widths`` while the ground of the run is the map named by
``[terrain] map`` (:mod:`mss_casadi.integrate.events`): a flat map with one feature placed under the path
half-way between two 0.1 s output samples, so the samples alone miss it. The expected clearances come from
the flight over flat ground (the feature does not change the flight: the law sees only the steps), the
feature's own geometry, and a dense NumPy evaluation of the map along the Hermite path between the samples
(:meth:`~mss_casadi.model.mapsite.MapSite.clearance`, not the integrators' event code). Also: the paper's steps
given as a map fly like the steps, and a flight that leaves its map ends failed.
"""

import functools

import numpy as np
import pytest

from mss_casadi.integrate.events import hermite
from mss_casadi.integrate.fastsim import simulate_fast
from mss_casadi.integrate.simulate import simulate
from mss_casadi.model.config import Config
from mss_casadi.model.envelope import steps_as_map
from mss_casadi.model.mapsite import map_site, resolve_terrain

LAW = "mss-otalg"
# a low, short approach (t_f 40 s, 25-30 m/s horizontally early on: samples 2.5-3 m apart) over one 100 m step
BASE = Config().with_(
    terrain={"heights": (100.0,), "widths": (200.0,)},
    barrier={"lambdas": (Config().barrier.lambdas[0],)},
    scenario={"r0": (300.0, 100.0, 500.0), "v0": (-30.0, 0.0, -10.0), "t_f": 40.0},
)
K = 10  # the feature sits between samples K and K + 1 (t = 1.0 s and 1.1 s)


def _grid_through(px: float, py: float, half: float = 320.0):
    """1 m grid axes covering [-half, half] with a node exactly at (px, py)."""
    x = px + np.arange(-np.floor(px + half), np.floor(half - px) + 1)
    y = py + np.arange(-np.floor(py + half), np.floor(half - py) + 1)
    return x, y


@functools.lru_cache(maxsize=1)
def _flat_flight():
    """The flight over the steps (ground 0 under the map features), its samples and the mid point between K, K+1."""
    res = simulate(LAW, BASE)
    tr = res.trajectory
    L = tr.t[K + 1] - tr.t[K]
    mid = np.array([float(hermite(tr.r[K, i], tr.v[K, i], tr.r[K + 1, i], tr.v[K + 1, i], L, 0.5)) for i in range(3)])
    return res, mid


def _config(tmp_path, name, z, x, y):
    path = tmp_path / name
    np.savez(path, z=z, x=x, y=y)
    return BASE.with_(terrain={"map": str(path), "site": (0.0, 0.0)})


def _dense_min_clearance(cfg, res):
    """Smallest height above the map along the Hermite path between samples K and K + 1 (10^4 points)."""
    tr = res.trajectory
    L = tr.t[K + 1] - tr.t[K]
    s = np.linspace(0.0, 1.0, 10001)
    r = np.column_stack([hermite(tr.r[K, i], tr.v[K, i], tr.r[K + 1, i], tr.v[K + 1, i], L, s) for i in range(3)])
    return float(np.min(map_site(cfg.terrain).clearance(r)))


@pytest.fixture(scope="module")
def flat():
    return _flat_flight()


@pytest.mark.parametrize("integrator", [simulate, simulate_fast], ids=["cvodes", "campaign"])
def test_boulder_between_two_samples_is_a_contact(tmp_path, flat, integrator):
    res, mid = flat
    assert res.summary.status == "landed"
    x, y = _grid_through(mid[0], mid[1])
    z = np.zeros((y.size, x.size))
    i, j = int(np.argmin(np.abs(y - mid[1]))), int(np.argmin(np.abs(x - mid[0])))
    z[i, j] = mid[2] + 0.5  # one node: a bilinear pyramid 2 m wide at its base, its top 0.5 m above the path
    cfg = _config(tmp_path, "boulder.npz", z, x, y)
    samples = map_site(cfg.terrain).clearance(res.trajectory.r)
    assert samples.min() > 0.04  # the samples (2.5 m either side of the top, off the pyramid) see flat ground
    s = integrator(LAW, cfg).summary
    # the path passes the top 0.5 m below it: the dense evaluation gives the depth, the integrator must find it
    expected = _dense_min_clearance(cfg, res)
    assert expected == pytest.approx(-0.5, abs=0.05)
    assert s.status == "terrain" and s.terrain_violated
    assert s.min_terrain_clearance_m == pytest.approx(expected, abs=0.02)
    assert s.fuel_used_kg == pytest.approx(res.summary.fuel_used_kg, rel=1e-6)  # the law never saw the boulder


@pytest.mark.parametrize("integrator", [simulate, simulate_fast], ids=["cvodes", "campaign"])
def test_crater_rim_between_two_samples_is_measured_and_cleared(tmp_path, flat, integrator):
    res, mid = flat
    x, y = _grid_through(mid[0], mid[1])
    # a north-south rim through the mid point: a Gaussian ridge (sigma 20 m) whose crest passes 0.02 m under the
    # path there (below the 0.05 m touchdown clearance, so it is the flight's smallest)
    ridge = np.exp(-0.5 * ((x - mid[0]) / 20.0) ** 2)
    z = np.tile((mid[2] - 0.02) * ridge, (y.size, 1))
    cfg = _config(tmp_path, "rim.npz", z, x, y)
    samples = map_site(cfg.terrain).clearance(res.trajectory.r)
    expected = _dense_min_clearance(cfg, res)
    assert 0.0 < expected <= 0.02 and min(samples[K], samples[K + 1]) > 0.3  # the samples either side: > 0.3 m
    s = integrator(LAW, cfg).summary
    assert s.status == "landed" and not s.terrain_violated
    assert s.min_terrain_clearance_m == pytest.approx(expected, abs=5e-3)


@pytest.mark.parametrize("integrator", [simulate, simulate_fast], ids=["cvodes", "campaign"])
def test_steps_given_as_a_map_fly_like_the_steps(tmp_path, integrator):
    # the paper's steps rasterised at 5 m (every width a multiple of 5 m: the map's envelope is the steps
    # themselves, exactly), flown as a map: the law flies the same steps, so the flight is the same to rounding
    # (1e-9 relative); the ground is the map, never above the steps, so its clearance is at least the steps'
    base = Config()
    m = steps_as_map(base.terrain, resolution_m=5.0)
    path = tmp_path / "steps.npz"
    np.savez(path, z=m.z, x=m.x, y=m.y)
    cfg = resolve_terrain(base.with_(terrain={"map": str(path), "site": (0.0, 0.0), "map_steps": base.terrain.n}))
    assert (cfg.terrain.heights, cfg.terrain.widths) == (base.terrain.heights, base.terrain.widths)
    a, b = integrator(LAW, base).summary, integrator(LAW, cfg).summary
    assert a.status == b.status == "landed"
    for field in ("fuel_used_kg", "touchdown_time_s"):
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=1e-9)
    np.testing.assert_allclose(b.final_velocity_mps, a.final_velocity_mps, rtol=1e-9, atol=1e-9)
    assert b.min_terrain_clearance_m >= a.min_terrain_clearance_m - 1e-9
    assert b.min_step_clearance_m >= a.min_step_clearance_m - 1e-9


def test_a_flight_that_leaves_the_map_fails_with_where(tmp_path):
    # a flat 800 m map around the site; starting 350 m east at 60 m/s eastward, the lander overshoots past the
    # map's east edge (400 m) before it turns back: the ground there is unknown, the run is failed, not landed
    x = np.arange(-400.0, 401.0, 50.0)
    path = tmp_path / "small.npz"
    np.savez(path, z=np.zeros((x.size, x.size)), x=x, y=x)
    cfg = resolve_terrain(
        Config().with_(
            terrain={"map": str(path), "site": (0.0, 0.0)},
            scenario={"r0": (350.0, 0.0, 1500.0), "v0": (60.0, 0.0, -20.0)},
        )
    )
    s = simulate(LAW, cfg).summary
    assert s.status == "failed" and s.reason.startswith("left the terrain map at t = ")
    assert "the map holds 400 m around it" in s.reason
