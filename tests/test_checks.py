"""Tests of the symbolic checks: each check gives the expected verdict, and wrong variants are caught."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from mss_casadi import guidance
from mss_casadi.checks import (
    CHECKS,
    REL_TOL,
    Model,
    evaluate_pfts,
    evaluate_trajectory,
    markdown_report,
    pfts_L,
    run_checks,
    sample_points,
    scan_pfts_parameters,
    table1_initial_states,
)
from mss_casadi.cli import main
from mss_casadi.config import Config
from mss_casadi.errors import ConfigError
from mss_casadi.simulate import simulate

SAMPLES = 300


@pytest.fixture(scope="module")
def cfg():
    return Config()


@pytest.fixture(scope="module")
def pts(cfg):
    return sample_points(cfg, SAMPLES, seed=11)


@pytest.mark.parametrize("name", list(CHECKS))
def test_check_gives_expected_verdict(name, cfg, pts):
    r = CHECKS[name](cfg, pts, Model())
    assert r.name == name
    assert r.passed == r.expected, f"{name}: residual {r.max_residual:.3g}, details {r.details}"
    if r.expected:
        assert r.max_residual <= REL_TOL
    else:  # a failing identity fails clearly, not by rounding
        assert r.max_residual > 1e-3


def test_residual_of_literal_forms_is_the_predicted_one(cfg, pts):
    """README deviations 1-3: the literal law leaves exactly -s2^T g, Lambda != 2, 3 exactly c s2^T r / t_go^2."""
    lit = CHECKS["v2_dot_subbed_literal"](cfg, pts, Model())
    assert lit.details["residual_is_minus_s2Tg"]
    acc = CHECKS["v2_dot_acc_consistent"](cfg, pts, Model())
    assert acc.details["residual_is_plus_s2Tg"]
    for L in (1.5, 2.5, 4.0):
        r = CHECKS[f"v2_dot_fin[Lambda={L:g}]"](cfg, pts, Model())
        assert r.details["residual_is_coeff_s2Tr_over_tgo2"]
        assert r.details["residual_coefficient"] == pytest.approx((L - 6) - (L - 4) * L)


def _flipped_s2(r, v, t_go, Lambda):
    s1, _ = guidance.sliding_surfaces(r, v, t_go, Lambda)
    return s1, v - Lambda / t_go * r


@pytest.mark.parametrize("name", ["s2_dot", "v2_dot_acc_literal", "v2_dot_subbed", "v2_dot_fin[Lambda=2]", "v2_dot_fin[Lambda=3]"])
def test_flipped_sign_in_s2_is_reported_as_failing(name, cfg, pts):
    bad = dataclasses.replace(Model(), sliding_surfaces=_flipped_s2)
    r = CHECKS[name](cfg, pts, bad)
    assert not r.passed and r.max_residual > 1e-3


def test_wrong_divert_constants_are_reported(cfg, pts):
    wrong_dstar = dataclasses.replace(Model(), critical_distance=lambda l1, l2: ca.sqrt(ca.sqrt(l2 * l2 - 2 * l1 * l2 + 4 * l1 * l1) + l2 - l1))
    assert not CHECKS["d_crit_stationary"](cfg, pts, wrong_dstar).passed
    # a cubed denominator changes p_i and its Jacobian
    wrong_p = dataclasses.replace(
        Model(), divert_term=lambda d, l1, l2, l3: l2 * l3 * d * ca.exp(-l2 / (d * d + l1)) / (d * d + l1) ** 3
    )
    assert not CHECKS["remark1_divert_derivative"](cfg, pts, wrong_p).passed


def test_wrong_gravity_sign_in_the_law_is_reported(cfg, pts):
    def law(name, c, t, r, v, m, *, literal_gravity=False):
        out = dict(guidance.guidance_expressions(name, c, t, r, v, m, literal_gravity=literal_gravity))
        out["a_cmd"] = out["a_cmd"] + 2 * ca.DM(c.planet.gravity)
        return out

    r = CHECKS["v2_dot_subbed"](cfg, pts, dataclasses.replace(Model(), guidance_expressions=law))
    assert not r.passed


def test_wrong_sliding_gain_is_reported(cfg, pts):
    half = dataclasses.replace(Model(), sliding_gain=lambda p, t_go, k1, k2, a: 0.5 * guidance.sliding_gain(p, t_go, k1, k2, a))
    assert not CHECKS["phi_in_L"](cfg, pts, half).passed


def test_run_checks_all_and_unknown(cfg):
    res = run_checks(cfg, samples=50, names=["s2_dot", "pfts_L"])
    assert [r.name for r in res] == ["s2_dot", "pfts_L"]
    with pytest.raises(ConfigError, match="unknown check"):
        run_checks(cfg, samples=50, names=["nope"])
    with pytest.raises(ConfigError, match=">= 10"):
        sample_points(cfg, 3)


def test_sample_ranges(cfg, pts):
    t_go = cfg.scenario.t_f - pts.t
    assert np.all(t_go > cfg.simulation.t_go_min) and np.all(t_go <= cfg.scenario.t_f)
    assert np.all(np.abs(pts.r[:2]) <= 3000) and np.all(pts.r[2] > 0) and np.all(pts.r[2] <= 3000)
    assert np.all(np.abs(pts.v) <= 200)
    again = sample_points(cfg, SAMPLES, seed=11)
    assert np.array_equal(again.r, pts.r)


@pytest.fixture(scope="module")
def nominal():
    return simulate("mss-otalg", Config())


def test_pfts_conditions_along_nominal(nominal):
    run = evaluate_trajectory(nominal, 2.0, 0.5, "nominal")
    s = run.summary()
    # L -> 0 as t_go -> 0 while Phi >= k2 a_pmax > 0: eq. (L) fails at touchdown for p1 = 2
    cfg = nominal.config
    t_go_end = cfg.scenario.t_f - nominal.trajectory.t[-1]
    assert float(pfts_L(2.0, t_go_end)) < cfg.mss.k2 * cfg.a_pmax
    assert not np.any(run.holds("L")[-1])
    assert s["conditions"]["L"]["x"]["fraction_holds"] < 1.0
    # margins are the CasADi conditions of the trajectory's own Phi, divert term and a_p
    tr = nominal.trajectory
    np.testing.assert_allclose(run.margins["phi_initial"], tr.Phi - np.abs(tr.divert + tr.a_p), rtol=0, atol=1e-12)
    for a in "xyz":
        assert 0 < s["conditions"]["M"][a]["fraction_holds"] <= 1


def test_unit_gains_satisfy_phi_initial_without_perturbation():
    res = simulate("mss-otalg", Config().with_(mss={"k1": 1.0, "k2": 1.0}))
    run = evaluate_trajectory(res, 2.0, 0.5)
    assert np.all(run.holds("phi_initial"))


def test_scan_picks_the_largest_fraction(nominal):
    (p1, theta), table = scan_pfts_parameters(nominal, p1_grid=(1.5, 3.0), theta_grid=(0.25, 0.75))
    best = max(r["fraction_L_and_M"] for r in table)
    row = next(r for r in table if r["p1"] == p1 and r["theta"] == theta)
    assert row["fraction_L_and_M"] == best and len(table) == 4


def test_pfts_constants_validated(nominal):
    with pytest.raises(ConfigError, match="p1"):
        evaluate_trajectory(nominal, 1.0, 0.5)
    with pytest.raises(ConfigError, match="theta"):
        evaluate_trajectory(nominal, 2.0, 1.0)


def test_table1_states_and_reading():
    a = table1_initial_states(5, 3)
    assert a == table1_initial_states(5, 3) and len(a) == 5
    with pytest.raises(ConfigError, match="reading"):
        table1_initial_states(2, 0, reading="sigma")


def test_evaluate_pfts_small_and_report(cfg):
    ev = evaluate_pfts(cfg, gains=((0.8, 0.2),), n_states=1, p1=2.0, theta=0.5, perturbed_nominal=False, progress=False)
    assert ev.p1 == 2.0 and ev.scan == []
    assert {r.label for r in ev.runs} <= {"nominal", "Table 1 #0"}
    text = markdown_report(run_checks(cfg, samples=20, names=["s2_dot"]), ev)
    assert "`s2_dot`" in text and "PFTS" in text


def test_cli_json(capsys):
    rc = main(["checks", "--json", "--samples", "50", "--no-pfts", "--only", "s2_dot", "s2_dot_as_printed"])
    rows = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert [r["name"] for r in rows] == ["s2_dot", "s2_dot_as_printed"]
    for r in rows:
        assert {"name", "equation", "passed", "max_residual"} <= set(r)
    assert rows[0]["passed"] and not rows[1]["passed"]


def test_cli_bad_input(capsys):
    assert main(["checks", "--samples", "3", "--no-pfts"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["checks", "--samples", "20", "--p1", "0.5", "--states", "0", "--only", "s2_dot"]) == 2
    assert "p1" in capsys.readouterr().err


def test_cli_out_writes_report_and_figures(tmp_path, capsys):
    rc = main(["checks", "--samples", "30", "--states", "0", "--p1", "2", "--theta", "0.5", "--out", str(tmp_path)])
    assert rc == 0
    text = (tmp_path / "checks.md").read_text()
    assert "v2_dot_fin[Lambda=2.5]" in text
    for stem in ("checks_residuals", "checks_pfts_margins", "checks_residual_set"):
        assert (tmp_path / f"{stem}.png").stat().st_size > 0 and (tmp_path / f"{stem}.pdf").stat().st_size > 0
