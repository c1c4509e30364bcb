"""``mss-casadi lcvx``: JSON keys, agreement with the library, infeasible problems and bad input."""

from __future__ import annotations

import json

import pytest

from mss_casadi.cli import main
from mss_casadi.lcvx.cases import ap07_case
from mss_casadi.lcvx.formulation import LCVXProblem
from mss_casadi.model.config import Planet, Vehicle
from mss_casadi.model.published import NOMINAL_R0, NOMINAL_V0
from mss_casadi.status import INFEASIBLE, OPTIMAL

KEYS = {"status", "fuel_used_kg", "tf_s", "max_thrust_n", "lossless_gap", "iterations"}


def _json(argv, capsys):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_fixed_tf_json_matches_library(capsys):
    code, out = _json(["lcvx", "--n", "50", "--json"], capsys)
    assert code == 0 and KEYS <= set(out)
    ref = LCVXProblem(Vehicle(), Planet(), n_nodes=50).solve(NOMINAL_R0, NOMINAL_V0, 1905.0, 100.0)
    assert out["status"] == OPTIMAL and out["tf_s"] == 100.0
    assert out["fuel_used_kg"] == pytest.approx(ref.fuel_used_kg, abs=1e-6)
    assert out["lossless_gap"] < 1e-6 and out["max_thrust_n"] <= Vehicle().t_max + 1e-3
    assert out["iterations"] >= 2 and out["case"] == "paper"


def test_free_tf_beats_fixed(capsys):
    _, fixed = _json(["lcvx", "--n", "50", "--json"], capsys)
    code, free = _json(["lcvx", "--n", "50", "--tf", "free", "--json"], capsys)
    assert code == 0 and free["status"] == OPTIMAL
    assert free["tf_search"]["tf_min_s"] <= free["tf_s"] < 100.0
    assert free["fuel_used_kg"] < fixed["fuel_used_kg"]


def test_ap07_case_text(capsys):
    assert main(["lcvx", "--case", "ap07", "--n", "50", "--tf", "78"]) == 0
    out = capsys.readouterr().out
    assert "ap07" in out and "fuel used" in out and "lossless gap" in out
    c = ap07_case()
    ref = LCVXProblem(c["vehicle"], c["planet"], n_nodes=50, **c["options"]).solve(c["r0"], c["v0"], c["m0"], 78.0)
    assert f"{ref.fuel_used_kg:.3f} kg" in out


def test_terrain_and_state_overrides(capsys):
    code, out = _json(
        [
            "lcvx",
            "--n",
            "30",
            "--terrain",
            "convex",
            "--r0",
            "500",
            "300",
            "2000",
            "--v0",
            "-20",
            "0",
            "-30",
            "--m0",
            "1800",
            "--json",
        ],
        capsys,
    )
    assert code == 0 and out["terrain_mode"] == "convex"
    ref = LCVXProblem(Vehicle(m0=1800.0), Planet(), n_nodes=30, terrain_mode="convex").solve(
        (500.0, 300.0, 2000.0), (-20.0, 0.0, -30.0), 1800.0, 100.0
    )
    assert out["fuel_used_kg"] == pytest.approx(ref.fuel_used_kg, abs=1e-6)
    assert out["min_terrain_clearance_m"] >= -1e-6


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["lcvx", "--n", "30", "--tf", "20"], "t_f = 20"),  # below the minimum feasible t_f
        (["lcvx", "--n", "30", "--m0", "10000"], "cannot hover"),  # thrust too weak
        (["lcvx", "--n", "30", "--glide-slope", "80"], "glide slope"),  # start below the glide slope
        (["lcvx", "--n", "30", "--json", "--case", "ap07", "--tf", "120"], "minimum thrust"),  # rho1 > 0, fuel short
    ],
)
def test_infeasible_exits_1_with_reason(argv, fragment, capsys):
    assert main(argv) == 1
    cap = capsys.readouterr()
    assert f"{INFEASIBLE}:" in cap.err and fragment in cap.err and "Traceback" not in cap.err
    if "--json" in argv:
        assert json.loads(cap.out)["status"] == INFEASIBLE


def test_horizon_below_the_minimum_is_infeasible_not_a_solver_failure(capsys):
    """Issue 11, item 13: at t_f = 1 s (N = 100) Clarabel fails numerically; the result says why there is no
    trajectory: t_f is below the minimum feasible final time (25.6 s for the nominal state, README)."""
    assert main(["lcvx", "--tf", "1", "--json"]) == 1
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["status"] == INFEASIBLE, out["reason"]
    assert "minimum feasible final time 25.6" in out["reason"] and "free final time" in out["reason"]
    assert cap.err.startswith(f"mss-casadi lcvx: {INFEASIBLE}: t_f = 1 s is shorter than")


def test_solver_error_above_the_minimum_stays_a_solver_error():
    """A failure at a feasible t_f is not turned into infeasibility: it stays a solver error and says t_f is feasible."""
    from mss_casadi.lcvx.result import LCVXResult
    from mss_casadi.lcvx.tfsearch import explain_failure
    from mss_casadi.status import SOLVER_ERROR

    prob = LCVXProblem(Vehicle(), Planet(), n_nodes=30)
    res = LCVXResult(status=SOLVER_ERROR, reason="solver_error: stand-in", tf_s=60.0)
    explain_failure(prob, res, NOMINAL_R0, NOMINAL_V0, 1905.0)
    assert res.status == SOLVER_ERROR and "above the minimum feasible final time" in res.reason


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["lcvx", "--tf", "-3"], "positive final time"),
        (["lcvx", "--tf", "soon"], "'free'"),
        (["lcvx", "--n", "0"], "--n 0 must be an integer in [2, 1000]"),
        (["lcvx", "--solver", "NOPE"], "installed cvxpy solver"),
        (["lcvx", "--case", "ap07", "--m0", "1000"], "dry mass"),
        (["lcvx", "--m0", "-5"], "m0"),
        (["lcvx", "--case", "ap07", "--config", "x.toml"], "--case paper"),
        (["lcvx", "--r0", "1500", "0", "400"], "inside the terrain"),
    ],
)
def test_bad_input_exits_2(argv, fragment, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # the parser's own errors (e.g. --n 0)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
