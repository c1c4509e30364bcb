"""Table 1's states over a terrain map: truncated to the map (rule 5, off_map), over the map's envelope."""

import numpy as np

from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.model.config import Config
from mss_casadi.model.mapsite import map_site, resolve_terrain


def _flat_map_config(tmp_path, half: float):
    x = np.arange(-half, half + 1.0, 50.0)
    path = tmp_path / "flat.npz"
    np.savez(path, z=np.zeros((x.size, x.size)), x=x, y=x)
    return resolve_terrain(Config().with_(terrain={"map": str(path), "site": (100.0, -200.0)}))


def test_states_off_the_map_are_redrawn(tmp_path):
    # a 3 km map with the site 100 m east, 200 m south of its centre: the largest square around the site on the
    # map has half-width 1500 - 200 = 1300 m; Table 1 spreads r_x, r_y by 2200 m, so many draws fall off it
    base = _flat_map_config(tmp_path, 1500.0)
    assert map_site(base.terrain).room_m == 1300.0
    states, rejected = sample_initial_states(CampaignConfig(n=40, seed=0, base=base))
    r0 = np.array([s.r0 for s in states])
    assert len(states) == 40 and np.max(np.abs(r0[:, :2])) <= 1300.0
    off = [r for r in rejected if r.reason == "off_map"]
    assert off and all(max(abs(r.r0[0]), abs(r.r0[1])) > 1300.0 for r in off)
    # without the map the same stream keeps its states (and has no off_map reason)
    plain, plain_rejected = sample_initial_states(CampaignConfig(n=40, seed=0))
    assert all(r.reason != "off_map" for r in plain_rejected)
    assert states[0].r0 in {s.r0 for s in plain} or np.max(np.abs(plain[0].r0[:2])) > 1300.0


def test_a_map_campaign_has_its_own_id(tmp_path):
    base = _flat_map_config(tmp_path, 1500.0)
    a, b = CampaignConfig(n=5, base=base), CampaignConfig(n=5)
    assert a.campaign_id != b.campaign_id
    assert a.identity()["sampling"].endswith("+off-map") and "ground" in a.identity() and "ground" not in b.identity()
