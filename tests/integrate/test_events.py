"""Events between output samples (issue 16, item 1): first touchdown, terrain contact, path minima."""

import functools
import math

import casadi as ca
import numpy as np
import pytest

from mss_casadi.integrate import fastsim
from mss_casadi.integrate.events import hermite, locate_touchdown, segment_minima_function
from mss_casadi.integrate.fastsim import simulate_fast
from mss_casadi.integrate.simulate import simulate
from mss_casadi.integrate.stepper import switching_functions
from mss_casadi.model.barriers import terrain_model
from mss_casadi.model.config import Config
from mss_casadi.model.plant import STATE

Z_TD = 0.05


def _state(z, vz, r_xy=(0.0, 0.0), v_xy=(0.0, 0.0)):
    x = np.zeros(STATE.size)
    x[STATE.r] = (*r_xy, z)
    x[STATE.v] = (*v_xy, vz)
    return x


# ----------------------------------------------------------- first crossing
def _down_up_down(rng):
    """r_z(t) = z_td - c (s - s1)(s - s2)(s - s3), s = t / L: down at s1, up at s2, down again at s3."""
    s_roots = np.sort(rng.uniform(0.02, 0.98, 3))
    c, L = rng.uniform(0.5, 50.0), rng.uniform(0.005, 0.2)

    def run(t):
        s = t / L
        z = Z_TD - c * np.prod(s - s_roots)
        dz = -c * sum(np.prod([s - r for k, r in enumerate(s_roots) if k != j]) for j in range(3)) / L
        return _state(z, dz)

    return run, L, s_roots[0] * L


def test_locate_touchdown_gives_the_first_of_three_crossings():
    """2000 synthetic down-up-down brackets (the issue's test): always the first crossing, to 1e-9 s.

    The Newton search before this change returned a later crossing in about half of them.
    """
    rng = np.random.default_rng(16)
    for _ in range(2000):
        run, L, first = _down_up_down(rng)
        t, x = locate_touchdown(run, run(0.0), L, Z_TD)
        assert abs(t - first) < 2e-9
        assert abs(STATE.altitude(x) - Z_TD) < 1e-6


def test_locate_touchdown_on_a_smooth_oscillation_and_a_dip_that_stays_above():
    # r_z = z_td + 0.01 + 0.5 (1 + cos(w t)): comes within 1 cm of z_td three times, never reaches it
    def above(t):
        w = 2 * math.pi / 0.03
        return _state(Z_TD + 0.01 + 0.5 * (1 + math.cos(w * t)), -0.5 * w * math.sin(w * t))

    assert locate_touchdown(above, above(0.0), 0.1, Z_TD) is None

    # r_z = z_td + 0.1 - 0.3 sin(2 pi t / 0.04): first below z_td at t = asin(1/3) 0.04 / (2 pi)
    def wave(t):
        w = 2 * math.pi / 0.04
        return _state(Z_TD + 0.1 - 0.3 * math.sin(w * t), -0.3 * w * math.cos(w * t))

    t, _ = locate_touchdown(wave, wave(0.0), 0.1, Z_TD)
    assert t == pytest.approx(math.asin(1 / 3) / (2 * math.pi / 0.04), abs=2e-9)


# --------------------------------------------------------------- path minima
def test_segment_minima_against_dense_sampling():
    """Closed-form minima of straight pieces (the Hermite cubic is then the chord) against 20001 points.

    Pieces through the step edges of the default terrain (w = 600, 1000 m; h = 500, 1000 m),
    in any direction, 5 ms to 0.1 s long; the dense values come from the terrain model's clearance.
    """
    cfg = Config()
    F = segment_minima_function(cfg.terrain)
    clearance = terrain_model(cfg.terrain, cfg.barrier).clearance_np
    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 1.0, 20001)[:, None]
    for _ in range(300):
        ra = np.array([*rng.uniform(-1100, 1100, 2), rng.uniform(0, 1100)])
        L = rng.uniform(0.005, 0.1)
        v = rng.normal(0, 150, 3)
        rb = ra + v * L
        got = np.asarray(F(_state(ra[2], v[2], ra[:2], v[:2]), _state(rb[2], v[2], rb[:2], v[:2]), L)).ravel()
        path = ra + s * (rb - ra)
        c = clearance(path)
        over = np.max(np.abs(path[:, :2]), axis=1) >= cfg.terrain.widths[0]
        assert got[0] == pytest.approx(min(ra[2], rb[2]), abs=1e-9)
        assert got[1] == pytest.approx(c.min(), abs=np.abs(rb - ra).max() * 2e-4)
        if over.any():
            assert got[2] == pytest.approx(c[over].min(), abs=np.abs(rb - ra).max() * 2e-4)
        else:
            assert got[2] == math.inf


def test_segment_minima_finds_the_bottom_of_a_dip():
    """A parabola (exact for the Hermite cubic) that goes down to 0.02 m and back up inside the piece."""
    F = segment_minima_function(Config().terrain)
    a, L = 4.0, 0.1  # z = 0.02 + a (t - 0.04)^2
    z = lambda t: 0.02 + a * (t - 0.04) ** 2  # noqa: E731
    dz = lambda t: 2 * a * (t - 0.04)  # noqa: E731
    zmin, cmin, smin = np.asarray(F(_state(z(0), dz(0)), _state(z(L), dz(L)), L)).ravel()
    assert zmin == pytest.approx(0.02, abs=1e-12) and cmin == pytest.approx(0.02, abs=1e-12)
    assert smin == math.inf


# ---------------------------------------------------------- both integrators
TOUCH_AND_GO = Config().with_(scenario={"r0": (0.0, 0.0, 0.052), "v0": (0.0, 0.0, -0.3), "thrust_error": False})
CORNER = Config().with_(scenario={"r0": (1006.0, 0.0, 1004.0), "v0": (-100.0, 0.0, -100.0)})


def test_first_touchdown_between_samples():
    """aug. OSG from 2 mm above the touchdown altitude, sinking at 0.3 m/s: r_z = 0.05 m at about 8 ms.

    Before this change both integrators tested r_z only at the 0.1 s samples and reported the
    touchdown at 99.70 s, 323.5 kg later.
    """
    ref = simulate("aug-osg", TOUCH_AND_GO).summary
    fast = fastsim.simulate_many("aug-osg", [TOUCH_AND_GO])[0]
    for s in (ref, fast):
        assert s.touchdown_time_s == pytest.approx(0.008, abs=5e-4)
        assert s.final_position_m[2] == pytest.approx(Z_TD, abs=1e-8)
        assert s.fuel_used_kg < 1.0
    assert abs(ref.touchdown_time_s - fast.touchdown_time_s) < 1e-7


@pytest.mark.parametrize("law", ["mss-otalg", "aug-osg", "ogl"])
def test_terrain_contact_between_samples(law):
    """From 4 m above the plateau's corner, diving at 100 m/s each way: 2 m inside the corner at 0.06 s.

    The contact lasts from 0.04 to 0.06 s, between the first two samples; before this change both
    integrators reported terrain_violated = False.
    """
    ref = simulate(law, CORNER).summary
    fast = fastsim.simulate_many(law, [CORNER])[0]
    for s in (ref, fast):
        assert s.terrain_violated
        assert s.status == "terrain"
        assert s.min_step_clearance_m == pytest.approx(-2.0, abs=0.1)
        assert s.min_terrain_clearance_m == s.min_step_clearance_m
    assert abs(ref.min_terrain_clearance_m - fast.min_terrain_clearance_m) < 1e-6


# ------------------------------------------------------ switching functions
def test_switching_functions_are_read_off_the_graph():
    """The switches of the model are zeros of some sigma: a point on each surface gives one sigma = 0."""
    cfg = Config()
    n_ogl = switching_functions("ogl", cfg).size1_out(0)
    assert n_ogl == 2  # thrust clip and t_go floor
    sig = switching_functions("mss-otalg", cfg)
    eps, lam, t_f = cfg.mss.eps, cfg.mss.Lambda, cfg.scenario.t_f
    t = 40.0
    base = np.array([300.0, -200.0, 700.0, 5.0, 3.0, -20.0, 1800.0, 0.1, 0.2, 1.0])
    points = {
        "r_x = 0": dict(i=0, value=0.0),
        "r_z = h_1": dict(i=2, value=cfg.terrain.heights[0]),
        "sat(s2_z / eps) = 1": dict(i=5, value=eps - lam / (t_f - t) * base[2]),
    }
    for name, pt in points.items():
        x = base.copy()
        x[pt["i"]] = pt["value"]
        s = np.asarray(sig(t, x, np.zeros(4))).ravel()
        assert np.min(np.abs(s)) < 1e-9, name
    q = ca.DM(base)
    assert np.min(np.abs(np.asarray(sig(t, q, np.zeros(4))))) > 1e-6  # a generic point is on none


# ------------------------------------------- a contact inside one piece (issue 26, item 16)
def _graze(a_x: float = 1.3606, t_peak: float = 0.0025, past: float = 1.1e-6) -> Config:
    """mss-otalg beside the 1000 m plateau's face, 0.13 m below its top, drifting out at 3.4 mm/s: its command
    (a_x = -1.36 m/s^2) turns it back at t = 2.5 ms, 1.1e-6 m past the edge x = 1000 m; x > 1000 m from 1.2 to 3.8 ms,
    inside the first 5 ms piece, whose ends (t = 0, 5 ms) are 3.2e-6 m short of the edge."""
    v_x = a_x * t_peak
    x0 = 1000.0 + past - v_x**2 / (2 * a_x)
    return Config().with_(scenario={"r0": (x0, 0.0, 999.87 + 10.0 * t_peak), "v0": (v_x, 0.0, -10.0)})


@functools.lru_cache(maxsize=1)
def _dense_clearance(t_end: float = 0.005) -> tuple[float, float]:
    """(smallest clearance, time above the plateau) before t_end on the Hermite path through CVODES's 0.5 ms samples."""
    res = simulate("mss-otalg", _graze().with_(simulation={"output_dt": 0.0005}))
    tr, cfg = res.trajectory, res.config
    clearance = terrain_model(cfg.terrain, cfg.barrier).clearance_np
    lows, above = [], 0.0
    for k in np.nonzero(tr.t[1:] <= t_end + 1e-12)[0]:
        L = tr.t[k + 1] - tr.t[k]
        s = np.linspace(0.0, 1.0, 4001)
        r = np.column_stack([hermite(tr.r[k, i], tr.v[k, i], tr.r[k + 1, i], tr.v[k + 1, i], L, s) for i in range(3)])
        lows.append(clearance(r).min())
        above += L * np.mean(np.max(np.abs(r[:, :2]), axis=1) >= cfg.terrain.widths[1])
    return float(min(lows)), above


@pytest.mark.parametrize("integrator", [simulate, simulate_fast], ids=["cvodes", "campaign"])
def test_contact_inside_one_piece_that_crosses_no_piece_end(integrator):
    """x goes 1.1e-6 m past the plateau's edge and back between two 5 ms grid points, 0.13 m below the top.

    The reference is the Hermite path through CVODES's 0.5 ms samples (1.1e-6 m past the edge for 2.6 ms,
    smallest clearance -0.1431 m where the path leaves the plateau). Before the per-axis extremum of the
    Hermite piece (``needs_interior``) both integrators saw no piece end on the plateau: ``landed``.
    """
    want, above = _dense_clearance()
    assert 2.4e-3 < above < 2.8e-3 and want == pytest.approx(-0.1431, abs=1e-3)
    s = integrator("mss-otalg", _graze()).summary
    assert s.status == "terrain" and s.terrain_violated
    assert s.min_terrain_clearance_m == pytest.approx(want, abs=1e-5)
    assert s.min_step_clearance_m == s.min_terrain_clearance_m
