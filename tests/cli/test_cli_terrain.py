"""``mss-casadi terrain`` from the command line: options to the grid, JSON, the store resumed."""

from __future__ import annotations

import json

from mss_casadi.cli import build_parser, main
from mss_casadi.cli.terrain import grid_from_args

SMALL = ["--maps", "1", "--reliefs", "50", "--no-dem", "--n", "1", "--laws", "ogl", "--cases", "zero"]


def test_options_make_the_grid():
    args = build_parser().parse_args(["terrain", "--quick"])
    g = grid_from_args(args)
    assert (g.maps, g.reliefs_m, g.dem, g.n, g.resolution_m) == (1, (200.0,), True, 2, 20.0)
    args = build_parser().parse_args(["terrain", "--reliefs", "20,80", "--crater-density", "0", "--no-dem", "--n", "3"])
    g = grid_from_args(args)
    assert (g.maps, g.reliefs_m, g.crater_density, g.dem, g.n) == (2, (20.0, 80.0), 0.0, False, 3)


def test_json_and_resume(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["terrain", *SMALL, "--workers", "0", "--no-figures", "--no-progress", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["executed"] == 1 and [m["class"] for m in out["maps"]] == ["relief 50 m"]
    assert {r["law"] for r in out["statistics"]} == {"ogl"} and out["store"].endswith("terrain.sqlite")
    assert (tmp_path / "results" / "terrain-maps" / "synthetic-s0-r50-c1.npz").is_file()
    assert (tmp_path / "results" / "terrain" / "terrain_table.md").is_file()
    assert main(argv) == 0  # the same study again: nothing to run
    assert json.loads(capsys.readouterr().out)["executed"] == 0
