"""The online terrain barrier update (OTBU) at hand-worked points, its command, its update intervals, and flights.

Hand-worked values: the barrier formulas of the authors' Algorithm 1 (README section 3.5 of
zeeshanbasar/atla_unity_implementation) with r_f = 0 and m = 0.5, ``rho = sign(b) (|b|^m r_z / b_z)^(1/m)``;
peak detection on a map built here with hills of known centres and heights.
"""

import math

import numpy as np
import pytest

from mss_casadi import Config, simulate
from mss_casadi.laws.otbu import (
    OTBUController,
    OTBUOptions,
    find_peaks,
    lateral_barrier,
    otbu_barriers,
    otbu_command_function,
)
from mss_casadi.laws.registry import guidance_expressions, law_names
from mss_casadi.lcvx.autotf import energy_optimal_tgo, resolve_tf
from mss_casadi.model.barriers import barrier_distances

OPTS = OTBUOptions()


def _hills(x, y, hills):
    """Cosine bumps H cos^2(pi r / 2R) for r < R, zero elsewhere (compact: flat ground between them)."""
    X, Y = np.meshgrid(x, y)
    z = np.zeros_like(X)
    for cx, cy, H, R in hills:
        rr = np.hypot(X - cx, Y - cy)
        z += np.where(rr < R, H * np.cos(np.pi * rr / (2 * R)) ** 2, 0.0)
    return z


def test_the_otbu_laws_are_registered():
    assert {"mss-otalg-otbu", "otalg-otbu", "mss-otalg-otbu-k3"} <= set(law_names())


def test_peaks_are_the_hills_highest_first_and_small_bumps_are_suppressed():
    x = y = np.arange(-100.0, 101.0, 2.0)
    # hills 50 m at (-40, 30) and 30 m at (50, -20); a 5 m bump at (0, -70), below alpha = 10 m
    z = _hills(x, y, [(-40.0, 30.0, 50.0, 20.0), (50.0, -20.0, 30.0, 20.0), (0.0, -70.0, 5.0, 10.0)])
    peaks = find_peaks(x, y, z, alpha=OPTS.alpha_m, k=3)
    np.testing.assert_allclose(peaks, [[-40.0, 30.0, 50.0], [50.0, -20.0, 30.0]], atol=1e-9)
    # k = 1: the highest only
    np.testing.assert_allclose(find_peaks(x, y, z, alpha=10.0, k=1), [[-40.0, 30.0, 50.0]], atol=1e-9)


def test_a_map_without_a_deep_maximum_gives_its_highest_point():
    x = y = np.arange(0.0, 10.0, 1.0)
    z = 0.1 * x[None, :] + 0.0 * y[:, None]  # a tilted plane: no regional maximum of depth 10 m
    np.testing.assert_allclose(find_peaks(x, y, z, alpha=10.0), [[9.0, 0.0, 0.9]], atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_the_centroids_are_regionprops_bit_for_bit(seed):
    """``_centroids`` replaced ``skimage.measure.regionprops`` (the cost of a rough map's dozens of regions): the
    same centroids to the last bit, in the same order, over rough noisy maps with many H-maxima regions."""
    from skimage.measure import label, regionprops
    from skimage.morphology import h_maxima

    from mss_casadi.laws.otbu import _centroids

    rng = np.random.default_rng(seed)
    x = y = np.linspace(-200.0, 200.0, 100)
    z = _hills(x, y, [(rng.uniform(-150, 150), rng.uniform(-150, 150), 80.0, 60.0) for _ in range(4)])
    z = z + rng.normal(0.0, 3.0 * (seed + 1), z.shape)  # up to dozens of regions at alpha = 5 m
    labels = label(h_maxima(z, 5.0))
    ours = _centroids(labels)
    theirs = [r.centroid for r in regionprops(labels)]
    assert len(theirs) >= 2 and len(ours) == len(theirs)
    for (row, col, i, j), (r0, c0) in zip(ours, theirs):
        assert (row, col) == (r0, c0) and (i, j) == (int(r0), int(c0))


def test_no_region_gives_no_centroid():
    from mss_casadi.laws.otbu import _centroids

    assert _centroids(np.zeros((5, 5), dtype=int)) == []


@pytest.mark.parametrize(
    "b_nu, r_z, expected",
    [
        # b = (400, ., 200): i = 400^0.5 / 200 = 0.1, j = 20 - 0.1 * 200 = 0, rho = (0.1 r_z)^2
        (400.0, 200.0, 400.0),
        (400.0, 100.0, 100.0),
        (400.0, 50.0, 25.0),
        # b_nu = -300 (the mirror case): i = sqrt(300) / 200, rho = -(i r_z)^2 = -300 (r_z / 200)^2
        (-300.0, 200.0, -300.0),
        (-300.0, 100.0, -75.0),
        (-300.0, 50.0, -18.75),
        # below the site the base is 0: the barrier meets the site's vertical
        (400.0, -10.0, 0.0),
    ],
)
def test_lateral_barrier_by_hand(b_nu, r_z, expected):
    assert lateral_barrier(b_nu, 200.0, r_z, 0.5) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_the_canyon_case_and_a_point_below_the_site_have_no_lateral_barrier():
    assert lateral_barrier(0.0, 200.0, 100.0, 0.5) == math.inf
    assert lateral_barrier(50.0, -5.0, 100.0, 0.5) == math.inf


def test_vertical_barrier_switches_from_the_orbital_high_point_to_the_local_peak():
    r_h = np.array([300.0, -200.0, 150.0])
    peak = np.array([[100.0, 0.0, 80.0]])
    # 300 m up: r_z - r_Hz = 150 > delta (95.5): rho_z = r_Hz + delta, b = r_H
    high = otbu_barriers([0.0, 0.0, 300.0], r_h, peak, OPTS)
    np.testing.assert_allclose(high[:, 0], [300.0 * (300 / 150) ** 2, -200.0 * (300 / 150) ** 2, 150.0 + 95.5])
    # 200 m up: 50 < delta: b = the local peak, rho_z = 80 + delta; its y is on the site's axis (canyon: inf)
    low = otbu_barriers([0.0, 0.0, 200.0], r_h, peak, OPTS)
    assert low[0, 0] == pytest.approx(100.0 * (200 / 80) ** 2) and low[1, 0] == math.inf
    assert low[2, 0] == pytest.approx(80.0 + 95.5)


def test_the_command_with_the_papers_barriers_is_mss_otalgs():
    # the OTBU command takes rho as an input; given the paper's own barriers at a point (rho = r - d of
    # eq. (rho_ij) and the vertical barrier) and the paper's divert constants (OTBU's are the same: 1, 9500,
    # 500), it must be the built-in MSS-OTALG's command there
    import casadi as ca

    cfg = Config()
    assert (cfg.barrier.l1[0], cfg.barrier.l2[0], cfg.barrier.l3[0]) == (OPTS.l1, OPTS.l2, OPTS.l3)
    t, r, v, m = 12.0, np.array([700.0, -300.0, 1400.0]), np.array([-80.0, 10.0, -30.0]), 1800.0
    d = np.asarray(ca.Function("d", [x := ca.SX.sym("r", 3)], [barrier_distances(x, cfg.terrain, cfg.barrier)])(r))
    rho = (r - d.ravel()).reshape(3, 1)
    got = otbu_command_function("mss-otalg", cfg, 1, OPTS)(t, r, v, m, rho, np.ones((3, 1)))
    ts, rs, vs, ms = ca.SX.sym("t"), ca.SX.sym("r", 3), ca.SX.sym("v", 3), ca.SX.sym("m")
    ref = ca.Function("ref", [ts, rs, vs, ms], [guidance_expressions("mss-otalg", cfg, ts, rs, vs, ms)["a_cmd"]])
    np.testing.assert_allclose(np.asarray(got).ravel(), np.asarray(ref(t, r, v, m)).ravel(), rtol=1e-12, atol=1e-12)


def test_updates_every_dt1_within_theta_and_dt2_beyond():
    ctl = OTBUController(Config(), "mss-otalg", OPTS)
    far, near = np.array([1500.0, 0.0, 1200.0]), np.array([300.0, 0.0, 400.0])  # |r| 1921 m, 500 m
    v = np.zeros(3)
    for k in range(21):  # 20 Hz calls over 1 s, far from the site: an update every 0.1 s
        ctl(k * 0.05, far, v, 1900.0)
    assert ctl.updates == 11
    ctl.reset()
    for k in range(21):  # near the site: every call (0.05 s)
        ctl(k * 0.05, near, v, 1900.0)
    assert ctl.updates == 21 and ctl.rate_hz == 20.0


def test_the_authors_final_time_rule():
    cfg = Config()
    tgo = energy_optimal_tgo(cfg.scenario.r0, cfg.scenario.v0, cfg.planet.gravity)
    # the quartic's root: D t^4 + A t^2 + B t + C = 0 at t = tgo (their coefficients, written out here)
    r0, v0, g = (np.array(a) for a in (cfg.scenario.r0, cfg.scenario.v0, cfg.planet.gravity))
    A, B, C, D = -2 * v0 @ v0, 12 * (-r0) @ v0, -18 * r0 @ r0, 0.5 * g @ g
    assert D * tgo**4 + A * tgo**2 + B * tgo + C == pytest.approx(0.0, abs=1e-6 * abs(C))
    assert resolve_tf("mss-otalg", cfg.with_(scenario={"t_f": "quartic"})).scenario.t_f == pytest.approx(tgo + 20.0)


@pytest.mark.slow
def test_otbu_lands_over_the_papers_steps():
    # no map in the configuration: the steps rasterised at 5 m are the map; measured 450.99 kg (MSS-OTALG on the
    # steps: 380.43 kg), terrain clear
    s = simulate("mss-otalg-otbu", Config()).summary
    assert s.status == "landed" and s.min_terrain_clearance_m > 0
    assert s.fuel_used_kg == pytest.approx(450.99, abs=0.05)


@pytest.mark.slow
def test_two_hills_the_single_peak_law_hits_the_second_the_multi_peak_one_does_not(tmp_path):
    # a canyon: hills 200 m and 190 m high (radius 80 m) at (350, +60) and (350, -60); the lander comes in from
    # the east between them, low. The single-peak law's lateral barrier from the higher (north) hill pushes it
    # south into the other; with three peaks the two repulsions balance and it flies the middle
    x = np.arange(-1000.0, 1001.0, 5.0)
    z = _hills(x, x, [(350.0, 60.0, 200.0, 80.0), (350.0, -60.0, 190.0, 80.0)])
    path = tmp_path / "canyon.npz"
    np.savez(path, z=z, x=x, y=x)
    cfg = Config().with_(
        terrain={"map": str(path), "site": (0.0, 0.0), "heights": (1.0,), "widths": (990.0,)},
        barrier={"lambdas": (20.0,)},
        scenario={"r0": (900.0, 0.0, 200.0), "v0": (-60.0, 0.0, -20.0), "t_f": 25.0},
    )
    one, three = simulate("mss-otalg-otbu", cfg), simulate("mss-otalg-otbu-k3", cfg)
    assert one.summary.status == "terrain" and one.summary.min_terrain_clearance_m < -1.0
    assert three.summary.status == "landed" and three.summary.min_terrain_clearance_m > 0
    assert np.max(np.abs(three.trajectory.r[:, 1])) < 10.0 < np.max(np.abs(one.trajectory.r[:, 1]))
