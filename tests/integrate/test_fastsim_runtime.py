"""t_f and the gains as run-time parameters of the compiled campaign integrator (issue 14, item 1).

The reference is the same integrator with them compiled in (``fastsim.COMPILED_GAINS_ENV``, the model as it was
before this change): the run-time path must give the same summaries to 1e-9 relative, from one compiled model.
"""

import numpy as np
import pytest

from mss_casadi.campaign.rows import run_config
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.integrate import fastsim

STATE = sample_initial_states(CampaignConfig(n=1, seed=3))[0][0]
BASE = run_config(CampaignConfig(n=1, seed=3), STATE, "perturbed")
GAINS = {
    "mss-otalg": {"mss": {"k1": 1.0, "k2": 0.5, "Lambda": 3.0, "eps": 0.5, "a_pmax": 2.0}},
    "aug-osg": {"aug_osg": {"phi": 3.5, "eps": 0.5, "c": 300.0, "d": 20.0}},
}
FIELDS = ("fuel_used_kg", "touchdown_time_s", "miss_distance_m", "min_terrain_clearance_m")


def _close(a, b, rtol=1e-9):
    assert a.status == b.status
    for f in FIELDS:
        assert getattr(a, f) == pytest.approx(getattr(b, f), rel=rtol, abs=1e-12), f
    assert np.allclose(a.final_velocity_mps, b.final_velocity_mps, rtol=rtol, atol=1e-12)


# aug. OSG's case compiles a second model (16 s warm): slow; MSS-OTALG's runs by default
@pytest.mark.parametrize("law", ["mss-otalg", pytest.param("aug-osg", marks=pytest.mark.slow)])
def test_gains_at_run_time_equal_gains_compiled_in(law, monkeypatch):
    """Two gain sets from one compiled model, each equal to its own compiled-in model's run."""
    cfgs = [BASE, BASE.with_(**GAINS[law])]
    fastsim._model_functions.cache_clear()
    runtime = fastsim.simulate_many(law, cfgs)
    assert fastsim._model_functions.cache_info().currsize == 1  # one model for both gain sets
    monkeypatch.setenv(fastsim.COMPILED_GAINS_ENV, "1")
    fastsim._model_functions.cache_clear()
    compiled_in = fastsim.simulate_many(law, cfgs)
    assert fastsim._model_functions.cache_info().currsize == 2  # the old path: a model per gain set
    for a, b in zip(runtime, compiled_in):
        _close(a, b)
    assert runtime[0].fuel_used_kg != runtime[1].fuel_used_kg  # the gains reach the guidance


@pytest.mark.slow  # 20 s warm (a batch of lanes with their own gains and t_f)
def test_each_lane_flies_its_own_gains_and_t_f(monkeypatch):
    """Two gain sets and two final times in one batch (one mapped call): each lane as if it flew alone."""
    law = "mss-otalg"
    cfgs = [BASE, BASE.with_(**GAINS[law]), BASE.with_(scenario={"t_f": 80.0}), BASE.with_(scenario={"t_f": 40.0})]
    batches = []
    run_batch = fastsim._run_batch
    monkeypatch.setattr(fastsim, "_run_batch", lambda *a: batches.append(len(a[1])) or run_batch(*a))
    together = fastsim.simulate_many(law, cfgs)
    assert batches == [4]
    alone = [fastsim.simulate_many(law, [c])[0] for c in cfgs]
    for a, b in zip(together, alone):
        _close(a, b, rtol=0.0)  # a lane's arithmetic does not depend on its batch
    assert len({s.fuel_used_kg for s in together}) == 4
    assert together[3].touchdown_time_s <= 40.0 < together[2].touchdown_time_s <= 80.0 < together[0].touchdown_time_s
    monkeypatch.setenv(fastsim.COMPILED_GAINS_ENV, "1")  # the t_f compiled in: the same runs
    for a, c in zip(together[2:], cfgs[2:]):
        _close(a, fastsim.simulate_fast(law, c).summary)


def test_compiled_model_key_does_not_change_with_gains_or_t_f(monkeypatch):
    changed = BASE.with_(
        scenario={"t_f": 70.0},
        mss={"k1": 0.3, "k2": 0.9, "Lambda": 3.0, "eps": 0.2, "a_pmax": 1.0},
        aug_osg={"phi": 2.5, "eps": 0.3, "c": 100.0, "d": 10.0},
    )
    for law in (None, "ogl", "otalg", "mss-otalg", "aug-osg"):
        assert fastsim.model_config(changed, law) == fastsim.model_config(BASE, law)
    runs = [("mss-otalg", BASE), ("mss-otalg", changed), ("aug-osg", BASE), ("aug-osg", changed)]
    assert fastsim.compile_models(runs) == 2  # the sweep's models: one per law
    monkeypatch.setenv(fastsim.COMPILED_GAINS_ENV, "1")
    assert fastsim.model_config(changed) != fastsim.model_config(BASE)
