"""benchmarks/bench_sweep.py: the rows its two cold sweeps are compared by (issue 25, item 3)."""

import dataclasses
import json
import math

from mss_casadi.campaign.rows import failed_row
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states


def _row(wall: float, fuel: float | None = None):
    ccfg = CampaignConfig(n=1, laws=("mss-otalg",))
    states, _ = sample_initial_states(ccfg)
    row = failed_row(ccfg, "mss-otalg", "zero", states[0], "stand-in", wall)
    return row if fuel is None else dataclasses.replace(row, fuel_used_kg=fuel, status="landed")


def test_a_stored_row_becomes_json_without_its_wall_time(load_benchmark):
    """The sweeps' rows are RunRow objects (the child read them as dicts before and failed on the default grid)."""
    bench = load_benchmark("bench_sweep")
    d = bench.row_numbers(_row(1.5))
    assert not any(k.startswith("wall") for k in d) and d["law"] == "mss-otalg"
    json.dumps(d)  # what the child prints


def test_rows_differing_only_in_wall_time_agree_and_a_fuel_change_is_measured(load_benchmark):
    bench = load_benchmark("bench_sweep")
    a, b = bench.row_numbers(_row(1.0, 350.0)), bench.row_numbers(_row(9.0, 350.0))
    assert bench._max_rel_diff([a], [b]) == 0.0
    c = bench.row_numbers(_row(1.0, 350.0 * (1 + 1e-6)))
    assert math.isclose(bench._max_rel_diff([a], [c]), 1e-6, rel_tol=1e-3)
