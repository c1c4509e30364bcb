"""``mss-casadi simulate --terrain``: flying a map's step envelope, then checking the trajectory against the map."""

import json

import matplotlib.cbook
import numpy as np
import pytest

from mss_casadi.cli import main
from mss_casadi.model.mapfiles import load_map
from mss_casadi.model.mapsite import high_site_near, map_terrain

# synthetic:0 is 2 km x 2 km around (0, 0); the paper's nominal state (r0 1,052 m east, v0 -165 m/s east) flies
# out to x = -1,425 m, off the map, so these runs start nearer: r0 (800, 400, 2000) m, v0 (-60, -10, 5) m/s
NEAR = ["--r0", "800", "400", "2000", "--v0", "-60", "-10", "5"]


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    """matplotlib's USGS DEM of the Jacksboro fault, copied to a temporary .npz."""
    path = tmp_path_factory.mktemp("dem") / "jacksboro.npz"
    with np.load(matplotlib.cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as data:
        np.savez(path, **data)
    return str(path)


def _site_argv(site):
    """``--site X Y`` with the coordinates exactly (repr round-trips a float)."""
    return ["--site", repr(site[0]), repr(site[1])]


def test_synthetic_centre_has_no_pad(capsys):
    # the map's centre is in a crater (9.9 m below the nearest local high): the ground rises within a micron of it
    code, out, err = _run(capsys, ["simulate", "--terrain", "synthetic:0", *NEAR, "--json"])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "landing pad" in err and "below one map cell (2 m)" in err and "e.g. --site -38.0 24.0" in err


def test_synthetic_map_lands(capsys):
    # the site: the grid node nearest the centre with no higher ground within 20 m (high_site_near), (-38, 24)
    site = high_site_near(map_terrain("synthetic:0").tmap, (0.0, 0.0), 20.0)
    assert site == (-38.0, 24.0)
    # the site is on a crater rim: unsafe for a 10 m lander, flown here on purpose (the next test: refused)
    argv = ["simulate", "--terrain", "synthetic:0", *_site_argv(site), *NEAR, "--json", "--allow-unsafe-site"]
    code, out, _ = _run(capsys, argv)
    res = json.loads(out)
    assert code == 0 and res["status"] == "landed" and res["map_violated"] is False
    t = res["terrain"]
    assert t["spec"] == "synthetic:0" and t["site"] == [-38.0, 24.0]
    assert t["envelope_heights"] == [6.0, 18.0, 32.0, 36.0] and t["envelope_widths"] == [33.0, 217.0, 535.0, 696.0]
    # the closest approach is the touchdown, 0.05 m up at the site (a local high: the map there not above it)
    assert 0.05 - 1e-6 <= res["map_min_clearance_m"] < 0.06 and res["min_terrain_clearance_m"] > 0
    assert res["fuel_used_kg"] == pytest.approx(306.3, abs=1.0)  # measured with this tree (flight of this state)


def test_synthetic_nominal_state_is_off_the_map(capsys):
    code, out, err = _run(
        capsys, ["simulate", "--terrain", "synthetic:0", "--site", "-38", "24", "--allow-unsafe-site"]
    )
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "flight's region" in err and "--r0 within 962 m" in err  # 1000 - 38: the west edge is nearest


def test_dem_lands_with_the_nominal_state(capsys, dem):
    tmap = load_map(dem)  # geographic: converted to a local frame centred on the map
    # the site: the grid node nearest the map's centre with no higher ground within 20 m (here: one cell)
    site = high_site_near(tmap, (0.0, 0.0), 20.0)
    code, out, _ = _run(capsys, ["simulate", "--terrain", dem, *_site_argv(site), "--json"])
    res = json.loads(out)
    assert code == 0 and res["status"] == "landed" and res["map_violated"] is False
    t = res["terrain"]
    assert t["site"] == list(site) and t["site_height_m"] == pytest.approx(443.0, abs=0.5)
    assert t["envelope_heights"] == [332.0, 550.0, 594.0, 629.0]
    assert t["envelope_widths"][0] == 171.0  # the pad: higher ground first 171 m from the site
    assert 0.05 - 1e-6 <= res["map_min_clearance_m"] < 0.06
    assert res["fuel_used_kg"] == pytest.approx(420.2, abs=1.0)  # measured with this tree


def test_dem_text_and_default_site(capsys, dem):
    code, out, err = _run(capsys, ["simulate", "--terrain", dem])
    assert code == 2 and "landing pad" in err and "--site 224.5440364513414 647.293650515299" in err
    site = ["--site", "224.5440364513414", "647.293650515299"]
    code, out, _ = _run(capsys, ["simulate", "--terrain", dem, *site, "--terrain-steps", "2"])
    assert code == 0
    rows = {ln.split("  ")[0]: ln for ln in out.splitlines()}
    assert rows["map violated"].split()[-1] == "no" and "m, widths (" in rows["envelope"]
    assert rows["map min clearance"].split()[-2] == "0.05"


def test_site_needs_a_map(capsys):
    code, _, err = _run(capsys, ["simulate", "--site", "1", "2"])
    assert code == 2 and "--site is only for a map" in err


def test_lcvx_over_a_map_checks_its_optimum_against_the_map(capsys):
    # lcvx --map: the envelope's exact-step corridor by default, the optimal path then checked against the map
    code, out, err = _run(capsys, ["lcvx", "--map", "synthetic:0", "--site", "-38", "24", *NEAR, "--json"])
    assert code == 0, err
    res = json.loads(out)
    assert res["status"] == "optimal" and res["terrain_mode"] == "exact"
    # the optimum ends on the site (r_z = 0: no stop height) and stays above the envelope, so above the map
    assert -1e-6 <= res["map_min_clearance_m"] < 1e-3 and res["map_violated"] is False
    assert res["terrain"]["envelope_heights"] == [6.0, 18.0, 32.0, 36.0]


def test_lcvx_map_is_for_the_paper_case(capsys):
    code, out, err = _run(capsys, ["lcvx", "--case", "ap07", "--map", "synthetic:0"])
    assert code == 2 and "--case paper only" in err and "Traceback" not in err


@pytest.mark.parametrize("command", ["gap", "realism"])
def test_gap_and_realism_take_a_map(command, capsys):
    # a site off the map is refused before any run: proof that the option reached the configuration
    flag = "--map" if command == "gap" else "--terrain"
    code, out, err = _run(capsys, [command, flag, "synthetic:0", "--site", "5000", "0", "--quick"])
    assert code == 2 and "off the terrain map synthetic:0" in err and "Traceback" not in err


def test_an_unsafe_site_is_refused_and_a_safe_one_flown(capsys):
    # (-38, 24) is on a crater rim: 13.7 deg and 2.03 m of roughness under a 10 m lander (limits 10 deg, 0.2 m)
    code, out, err = _run(capsys, ["simulate", "--terrain", "synthetic:0", "--site", "-38", "24", *NEAR])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "unsafe for a 10 m lander: slope 13.7 deg" in err and "--allow-unsafe-site" in err
    assert "the nearest safe cell is (-50, 46) m" in err
    # (52, 76): safe (4.45 deg, 0.197 m) and a high point with a one-cell pad: it lands (measured 306.26 kg)
    code, out, err = _run(capsys, ["simulate", "--terrain", "synthetic:0", "--site", "52", "76", *NEAR, "--json"])
    res = json.loads(out)
    assert code == 0 and res["status"] == "landed" and res["min_terrain_clearance_m"] > 0
    assert res["touchdown_slope_deg"] < 10.0


def test_site_command_prints_and_draws(capsys, tmp_path):
    code, out, err = _run(
        capsys, ["site", "--terrain", "synthetic:0", "--site", "52", "76", "--json", "--out", str(tmp_path)]
    )
    assert code == 0, err
    rep = json.loads(out)
    assert rep["safe"] is True and rep["slope_deg"] == pytest.approx(4.45, abs=0.01) and rep["footprint_m"] == 12.0
    assert (tmp_path / "site_hazard.png").stat().st_size > 10000
