"""Sampled flights share their period function's library (mss_casadi.integrate.fastsim._period).

Under a held command (a controller law, or any law at a guidance rate) the period function integrates the plant
with the command as an input, so its code does not depend on the law: one library serves every such law of a
model, where there was one per law. The library's name hashes the code, so sharing needs the code to be the same;
these tests check that it is, and that laws whose code differs keep their own.
"""

from __future__ import annotations

from mss_casadi.integrate import fastsim
from mss_casadi.integrate.compiled import _library
from mss_casadi.model.config import Config


def _lib(law: str, cfg: Config, n: int = 20):
    return _library(fastsim._period(law, fastsim._model(law, cfg), n))[1]


def test_the_laws_at_a_guidance_rate_share_one_library():
    cfg = Config().with_(guidance={"rate_hz": 20.0})
    libs = {law: _lib(law, cfg) for law in ("mss-otalg", "aug-osg", "otalg", "ogl")}
    assert len(set(libs.values())) == 1
    assert libs["ogl"].name.startswith("period_held_20_")


def test_the_controller_laws_share_one_library():
    cfg = Config()
    libs = {law: _lib(law, cfg) for law in ("mss-otalg-otbu", "otalg-otbu", "mss-otalg-otbu-k3", "lcvx-mpc")}
    assert len(set(libs.values())) == 1


def test_continuous_laws_keep_their_own_libraries():
    cfg = Config()
    libs = {law: _lib(law, cfg) for law in ("mss-otalg", "ogl")}
    assert libs["mss-otalg"] != libs["ogl"]
    assert libs["mss-otalg"].name.startswith("period_mss_otalg_20_")
    # a held model differs from the continuous one and from another step count
    assert _lib("mss-otalg", cfg.with_(guidance={"rate_hz": 20.0})) != libs["mss-otalg"]
    assert _lib("lcvx-mpc", cfg, 10) != _lib("lcvx-mpc", cfg, 20)


def test_the_per_law_baseline_switch_names_each_law(monkeypatch):
    """``MSS_CASADI_PER_LAW_LIBRARIES=1`` (the cold-start benchmark's baseline) compiles one library per law again."""
    monkeypatch.setenv(fastsim.PER_LAW_ENV, "1")
    fastsim._period.cache_clear()
    try:
        cfg = Config().with_(guidance={"rate_hz": 20.0})
        assert _lib("mss-otalg", cfg) != _lib("ogl", cfg)
    finally:
        fastsim._period.cache_clear()
