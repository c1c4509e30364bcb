"""benchmarks/bench_scaling.py (issue 25, item 5): the campaign_scaling entry and its figure from measured points."""

import json
import math


def _point(executor, workers, runs, wall):
    """A measured point as bench_scaling.point gives it (the keys entry and figure read)."""
    p = dict(zip(("executor", "workers", "runs", "wall_s"), (executor, workers, runs, wall)))
    p.update(runs_per_s=runs / wall, client_peak_rss_mib=60.0 + runs / 1000, load_avg_1_5_15=[1.0, 1.0, 1.0])
    return p


TABLE = [
    _point("pool", 1, 100, 10.0),
    _point("pool", 2, 100, 8.0),
    _point("dask", 1, 100, 5.0),
    _point("dask", 2, 100, 4.0),
    _point("pool", 1, 1000, 50.0),
    _point("pool", 2, 1000, 31.25),
    _point("dask", 1, 1000, 48.0),
    _point("dask", 2, 1000, 40.0),
]


def test_entry_takes_the_pool_at_the_largest_size_and_each_efficiency(load_benchmark):
    bench = load_benchmark("bench_scaling")
    e = bench.entry(TABLE, (100, 1000))
    assert e["name"] == "campaign_scaling" and e["target_ratio"] == bench.TARGET_RATIO
    assert (e["baseline_s"], e["new_s"]) == (50.0, 31.25)
    assert e["ratio"] == 50.0 / 31.25 and e["dask_ratio"] == 48.0 / 40.0
    eff = {(p["executor"], p["workers"], p["runs"]): p["efficiency"] for p in e["table"]}
    assert eff[("pool", 1, 1000)] == 1.0
    assert eff[("pool", 2, 1000)] == (1000 / 31.25) / (2 * 1000 / 50.0)  # 0.8
    assert eff[("dask", 2, 100)] == (100 / 4.0) / (2 * 100 / 5.0)
    json.dumps(e, allow_nan=False)


def test_entry_without_two_workers_has_no_ratio(load_benchmark):
    e = load_benchmark("bench_scaling").entry([p for p in TABLE if p["workers"] == 1], (100, 1000))
    assert e["new_s"] is None and math.isnan(e["ratio"]) and math.isnan(e["dask_ratio"])


def test_figure_is_drawn_from_a_saved_run_all_list(tmp_path, load_benchmark):
    bench = load_benchmark("bench_scaling")
    saved = tmp_path / "results.json"
    saved.write_text(json.dumps([{"name": "other"}, bench.entry(TABLE, (100, 1000))]))
    out = bench.figure(bench.load_entry(saved), tmp_path / "fig" / "scaling.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
