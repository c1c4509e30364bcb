"""The terrain study (issue 23, section 3): its grid, maps, statistics and a small study end to end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mss_casadi.analyses.terrain import (
    DEM_CLASS,
    QUICK_GRID,
    StudyMap,
    TerrainGrid,
    class_statistics,
    map_statistics,
    p5_clearance,
    study_maps,
    table_csv,
    table_markdown,
)
from mss_casadi.campaign.rows import RunRow
from mss_casadi.errors import ConfigError
from mss_casadi.model.mapfiles import load_map
from mss_casadi.model.mapsite import PAD_HINT_M


@pytest.mark.parametrize(
    ("kw", "fragment"),
    [
        ({"maps": -1}, "maps = -1"),
        ({"maps": 101}, "[0, 100]"),
        ({"reliefs_m": (50.0, 2000.0)}, "[0, 1000] m"),
        ({"reliefs_m": (50.0, 50.0)}, "repeat a level"),
        ({"crater_density": 11.0}, "[0, 10]"),
        ({"resolution_m": 7.0}, "resolution_m = 7.0"),
        ({"maps": 0, "dem": False}, "has no map"),
        ({"n": 0}, "n = 0"),
        ({"cases": ("sideways",)}, "'sideways'"),
    ],
)
def test_bad_grids_are_refused_by_name(kw, fragment):
    with pytest.raises(ConfigError) as e:
        TerrainGrid(**kw)
    assert fragment in str(e.value)


def _row(law, case, status, clearance, fuel=400.0, idx=0, speed=(0.0, 0.0, -1.0)):
    return RunRow(
        campaign_id="c",
        law=law,
        case=case,
        idx=idx,
        seed=idx,
        r0=(0.0, 0.0, 2500.0),
        v0=(0.0, 0.0, -80.0),
        status=status,
        reason="",
        fuel_used_kg=fuel,
        final_velocity_mps=speed,
        miss_distance_m=0.1,
        horizontal_miss_m=0.1,
        min_terrain_clearance_m=clearance,
    )


def test_p5_clearance_is_over_the_runs_that_did_not_fail():
    rows = [_row("a", "zero", "landed", c, idx=i) for i, c in enumerate([0.05, 0.06, 0.07, 0.08, -2.0])]
    rows.append(_row("a", "zero", "failed", -500.0, idx=9))  # a failed run has no trustworthy path: left out
    # numpy's linear percentile of [-2, 0.05, 0.06, 0.07, 0.08] at 5 %: -2 + 0.2 * (0.05 + 2) = -1.59
    assert p5_clearance(rows) == pytest.approx(-1.59)
    assert math.isnan(p5_clearance([]))


def test_statistics_per_map_and_pooled_per_class():
    maps = [
        StudyMap("s0", "relief 50 m", "a.npz", (0.0, 0.0)),
        StudyMap("s1", "relief 50 m", "b.npz", (0.0, 0.0)),
        StudyMap("dem", DEM_CLASS, "c.npz", (0.0, 0.0)),
    ]
    rows = [
        [_row("x", "zero", "landed", 0.05, fuel=300.0), _row("x", "zero", "terrain", -3.0, idx=1)],
        [_row("x", "zero", "landed", 0.05, fuel=500.0)],
        [_row("x", "zero", "landed", 0.05, fuel=350.0)],
    ]
    per_map = map_statistics(maps, rows, ["x"], ["zero"])
    assert [(r["map"], r["runs"], r["unsafe"]) for r in per_map] == [("s0", 2, 1), ("s1", 1, 0), ("dem", 1, 0)]
    pooled = {r["class"]: r for r in class_statistics(maps, rows, ["x"], ["zero"])}
    assert set(pooled) == {"relief 50 m", DEM_CLASS, "all maps"}
    assert pooled["relief 50 m"]["maps"] == 2 and pooled["relief 50 m"]["runs"] == 3
    assert pooled["relief 50 m"]["mean_fuel_kg"] == pytest.approx(400.0)  # (300 + 500) / 2, safe landings only
    assert pooled["all maps"]["mean_fuel_kg"] == pytest.approx((300.0 + 500.0 + 350.0) / 3)
    md = table_markdown(per_map, ["x"], by="map")
    assert "| s0 | x | 2 | 300.00 |" in md and "1 terrain" in md
    assert table_csv(per_map).splitlines()[0].startswith("map,class,case,law,runs")


def test_study_maps_are_written_once_with_a_high_site(tmp_path):
    grid = TerrainGrid(maps=1, reliefs_m=(50.0,), dem=False, n=1)
    (m,) = study_maps(grid, tmp_path)
    path = tmp_path / "synthetic-s0-r50-c1.npz"
    assert m.spec == str(path) and m.kind == "relief 50 m"
    stamp = path.stat().st_mtime_ns
    assert study_maps(grid, tmp_path) == [m] and path.stat().st_mtime_ns == stamp  # kept, not rewritten
    tmap = load_map(m.spec)
    assert tmap.shape == (1201, 1201) and tmap.bounds == (-6000.0, 6000.0, -6000.0, 6000.0)
    # the site is a node with no higher node within the pad (so the envelope's pad is not empty)
    j, i = int(np.argmin(np.abs(tmap.x - m.site[0]))), int(np.argmin(np.abs(tmap.y - m.site[1])))
    k = math.ceil(PAD_HINT_M / 10.0)
    assert tmap.z[i, j] == tmap.z[i - k : i + k + 1, j - k : j + k + 1].max()
    assert math.hypot(*m.site) < 1000.0  # near the centre


def test_the_dem_is_in_the_quick_grid(tmp_path):
    maps = study_maps(QUICK_GRID, tmp_path)
    assert [m.kind for m in maps] == ["relief 200 m", DEM_CLASS]
    assert maps[0].spec.endswith("synthetic-s0-r200-c1-d20.npz") and load_map(maps[0].spec).shape == (601, 601)
    assert maps[1].spec.endswith("jacksboro_fault_dem.npz")


def test_a_small_study_runs_resumes_and_writes(tmp_path):
    from mss_casadi.studies import terrain

    grid = TerrainGrid(maps=1, reliefs_m=(50.0,), dem=False, n=1, cases=("zero",))
    store = tmp_path / "terrain.sqlite"
    res = terrain.run(grid=grid, laws=["ogl", "mss-otalg"], store=store, workers=0)
    assert res.executed == 2 and len(res.rows[0]) == 2
    assert {f.law for f in res.flights} == {"ogl", "mss-otalg"}
    # MSS-OTALG on the map's envelope lands terrain-clear from the first Table 1 state
    row = next(r for r in res.rows[0] if r.law == "mss-otalg")
    assert row.status == "landed" and row.min_terrain_clearance_m > 0
    again = terrain.run(grid=grid, laws=["ogl", "mss-otalg"], store=store, workers=0, flights=False)
    assert again.executed == 0 and [r.fuel_used_kg for r in again.rows[0]] == [r.fuel_used_kg for r in res.rows[0]]
    names = {p.name for p in terrain.write(res, tmp_path / "out")}
    assert {"terrain_table.md", "terrain_classes.csv", "terrain_plans.png", "terrain_boxes.pdf"} <= names
    assert res.to_dict()["maps"][0]["campaign_id"] == res.campaigns[0].campaign_id
