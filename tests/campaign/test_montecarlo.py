"""Monte Carlo campaigns: sampling rule, executors, resume after a kill, statistics, t-test, command line."""

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy import stats as sps

from mss_casadi.campaign import campaigns as cmp
from mss_casadi.campaign import states as sampling
from mss_casadi.campaign.campaigns import run_campaign
from mss_casadi.campaign.rows import RunRow, run_seed
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.campaign.stats import QUANTITIES, campaign_statistics, paired_fuel_ttest, table_csv, table_markdown
from mss_casadi.campaign.store import RunStore
from mss_casadi.cli import main
from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config
from mss_casadi.outputs import jsonable
from mss_casadi.status import FLIGHT_OUTCOMES

N = 6
SMALL = CampaignConfig(n=N, seed=5)


def _strip(rows):
    """Rows without the wall time (the only field that may differ from run to run)."""
    return [{k: v for k, v in r.to_dict().items() if k != "wall_time_s"} for r in rows]


def _same(a, b):
    # repr compares floats bit for bit and treats nan == nan
    return repr(_strip(a)) == repr(_strip(b))


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("mc") / "serial.sqlite"
    res = run_campaign(SMALL, path, workers=0, progress=False)
    return res


# ------------------------------------------------------------------ sampling
def test_sampling_is_a_reproducible_prefix_and_seeds_are_per_index():
    s6, _ = sample_initial_states(SMALL)
    s3, _ = sample_initial_states(SMALL.with_(n=3))
    assert s6[:3] == s3
    assert sample_initial_states(SMALL)[0] == s6
    other, _ = sample_initial_states(SMALL.with_(seed=6))
    assert other[0].r0 != s6[0].r0
    seeds = [run_seed(SMALL.seed, i) for i in range(N)]
    assert len(set(seeds)) == N and seeds == [run_seed(SMALL.seed, i) for i in range(N)]
    assert all(0 <= s < 2**63 for s in seeds)


def test_dispersion_readings_scale_the_spread():
    sd, _ = sample_initial_states(CampaignConfig(n=200, seed=1, dispersion="sd"))
    var, _ = sample_initial_states(CampaignConfig(n=200, seed=1, dispersion="variance"))
    x_sd = np.std([s.r0[0] for s in sd])
    x_var = np.std([s.r0[0] for s in var])
    assert 1500 < x_sd < 3000  # sd 2200 m
    assert 30 < x_var < 65  # sd sqrt(2200) = 46.9 m


@pytest.mark.parametrize(
    "r0, v0, reason",
    [
        ((0.0, 0.0, 0.01), (0.0, 0.0, -10.0), "below_ground"),
        ((800.0, 0.0, 300.0), (0.0, 0.0, -10.0), "inside_terrain"),
        ((0.0, 0.0, 300.0), (0.0, 0.0, -150.0), "cannot_brake"),
        ((0.0, 0.0, 2500.0), (0.0, 0.0, -80.0), ""),
    ],
)
def test_exclusion_reasons(r0, v0, reason):
    assert sampling.rejection_reasons(Config(), np.array([*r0, *v0])) == [reason]


def test_t_f_min_rule_rejects_and_reports_draws():
    # t_f = 5 s is below t_f,min = 80 / (T_max/m0 - g) = 6.4 s for the mean state: most draws are redrawn
    cc = CampaignConfig(n=3, seed=2, base=Config().with_(scenario={"t_f": 5.0}))
    states, rejected = sample_initial_states(cc)
    assert len(states) == 3 and len(rejected) > 3
    assert {r.reason for r in rejected} <= {"t_f_min", "cannot_brake", "inside_terrain", "below_ground"}
    assert "t_f_min" in {r.reason for r in rejected}
    assert states[-1].draw == len(states) + len(rejected) - 1  # every draw is either kept or reported
    a_max = Config().vehicle.t_max / Config().vehicle.m0
    for s in states:
        t_min, _ = (float(x) for x in sampling._tf_min_function()(s.r0[2], s.v0[2], a_max, Config().planet.g))
        assert t_min < 5.0


def test_minimum_final_time_formula():
    # upward start: the first candidate is negative; falling start: -v_z0 / (a_max - g)
    t, d = (float(x) for x in sampling._tf_min_function()(2500.0, -80.0, 16.0, 4.0))
    assert d < 0 and t == pytest.approx(80.0 / 12.0)
    t, d = (float(x) for x in sampling._tf_min_function()(100.0, -100.0, 16.0, 4.0))
    assert d >= 0 and t == pytest.approx((100.0 + math.sqrt(100.0**2 - 2 * 12.0 * 100.0)) / 12.0)


def test_campaign_id_covers_what_changes_results_only():
    base = SMALL.campaign_id
    assert SMALL.with_(n=300, laws=("ogl",), cases=("zero",)).campaign_id == base
    assert SMALL.with_(seed=6).campaign_id != base
    assert SMALL.with_(dispersion="variance").campaign_id != base
    assert SMALL.with_(integrator="cvodes").campaign_id != base
    assert SMALL.with_(base=Config().with_(vehicle={"tau": 0.1})).campaign_id != base
    # per-run scenario fields of the base do not matter: they are set per run
    assert SMALL.with_(base=Config().with_(scenario={"seed": 7})).campaign_id == base


# ----------------------------------------------------------------- executors
def test_serial_campaign_has_every_run(serial):
    rows = serial.rows
    assert len(rows) == N * 4 * 2
    assert {(r.law, r.case, r.idx) for r in rows} == {
        (law, case, i) for law in SMALL.laws for case in SMALL.cases for i in range(N)
    }
    assert all(r.status in FLIGHT_OUTCOMES for r in rows)
    # same seed for every law and case of one state (paired comparisons)
    assert len({(r.idx, r.seed) for r in rows}) == N


def test_process_pool_gives_identical_rows(serial, tmp_path):
    res = run_campaign(SMALL, tmp_path / "pool.sqlite", workers=2, chunk=4, progress=False)
    assert res.executed == len(serial.rows)
    assert _same(res.rows, serial.rows)


def test_dask_local_cluster_gives_identical_rows(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    # two worker processes, one thread each
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        res = run_campaign(SMALL, tmp_path / "dask.sqlite", scheduler=cl.scheduler_address, progress=False)
    assert _same(res.rows, serial.rows)


@pytest.mark.parametrize(
    "sig, status, workers",
    [(signal.SIGKILL, -signal.SIGKILL, 0), (signal.SIGINT, 130, 0), (signal.SIGINT, 130, 2)],
    ids=["kill-serial", "ctrl-c-serial", "ctrl-c-pool"],
)
def test_kill_and_resume_gives_the_rows_of_an_uninterrupted_run(serial, tmp_path, sig, status, workers):
    """SIGKILL (a killed process) or SIGINT to the process group (Ctrl-C) part-way, then resume."""
    store = tmp_path / "killed.sqlite"
    argv = [
        "montecarlo",
        "--n",
        str(N),
        "--seed",
        str(SMALL.seed),
        "--workers",
        str(workers),
        "--chunk",
        "1",
        "--store",
        str(store),
        "--out",
        str(tmp_path),
        "--no-figures",
        "--no-progress",
    ]
    code = f"import sys; from mss_casadi.cli import main; sys.exit(main({argv!r}))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    stored = 0
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if store.exists():
                try:
                    with sqlite3.connect(store, timeout=1) as db:
                        stored = db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
                except sqlite3.OperationalError:
                    stored = 0
                if stored >= 8:
                    break
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, sig)
        err = proc.communicate(timeout=60)[1].decode()
    assert proc.returncode == status, f"the campaign was not interrupted as expected: {err[-300:]}"
    if sig == signal.SIGINT:
        assert "interrupted; finished results are kept" in err and "Traceback" not in err
    with RunStore(store, SMALL) as st:  # an interrupt is never recorded as a failed run
        assert all(r.status != "failed" for r in st.rows())
    with RunStore(store, SMALL) as st:
        kept = st.count()
    assert 8 <= kept < len(serial.rows)
    res = run_campaign(SMALL, store, workers=0, progress=False)
    assert res.executed == len(serial.rows) - kept
    assert _same(res.rows, serial.rows)


def test_resume_runs_only_what_is_missing_and_extends(serial, tmp_path):
    path = tmp_path / "grow.sqlite"
    first = run_campaign(SMALL.with_(n=3, laws=("ogl", "otalg")), path, workers=0, progress=False)
    assert first.executed == 3 * 2 * 2
    again = run_campaign(SMALL.with_(n=3, laws=("ogl", "otalg")), path, workers=0, progress=False)
    assert again.executed == 0
    full = run_campaign(SMALL, path, workers=0, progress=False)
    assert full.executed == len(serial.rows) - 12
    assert _same(full.rows, serial.rows)


def test_a_failing_run_is_recorded_with_its_reason_and_the_campaign_goes_on(monkeypatch):
    real = cmp.simulate_many

    def flaky(law, cfgs, **kw):
        if law == "otalg" and any(c.scenario.r0 == first.r0 for c in cfgs):
            raise RuntimeError("injected failure")
        return real(law, cfgs, **kw)

    first = sample_initial_states(SMALL)[0][0]
    monkeypatch.setattr(cmp, "simulate_many", flaky)
    res = run_campaign(SMALL.with_(laws=("otalg", "ogl"), cases=("zero",)), None, workers=0, progress=False)
    failed = [r for r in res.rows if r.status == "failed"]
    assert [(r.law, r.idx) for r in failed] == [("otalg", 0)]
    assert "injected failure" in failed[0].reason
    assert math.isnan(failed[0].fuel_used_kg)
    assert sum(r.status != "failed" for r in res.rows) == 2 * N - 1
    st = campaign_statistics(res.rows, ("otalg", "ogl"), ("zero",))
    assert st["cases"]["zero"]["otalg"]["failures"] == 1 and st["cases"]["zero"]["otalg"]["runs"] == N


def test_cvodes_integrator_agrees_with_the_fast_one(serial):
    cc = SMALL.with_(n=2, laws=("mss-otalg",), cases=("perturbed",), integrator="cvodes")
    ref = run_campaign(cc, None, workers=0, progress=False).rows
    fast = [r for r in serial.rows if r.law == "mss-otalg" and r.case == "perturbed" and r.idx < 2]
    for a, b in zip(ref, fast):
        assert a.status == b.status
        assert abs(a.fuel_used_kg - b.fuel_used_kg) < 0.01
        assert np.allclose(a.final_velocity_mps, b.final_velocity_mps, atol=1e-3)


# ---------------------------------------------------------------- statistics
def test_statistics_match_a_direct_computation_from_the_store(serial):
    stats = campaign_statistics(serial.rows, SMALL.laws, SMALL.cases)
    db = sqlite3.connect(serial.store_path)
    cols = {
        "fuel_used_kg": "fuel_used_kg",
        "dx_m": "xf",
        "dy_m": "yf",
        "dvz_mps": "vzf",
        "miss_distance_m": "miss_distance_m",
    }
    for case in SMALL.cases:
        for law in SMALL.laws:
            st = stats["cases"][case][law]
            for q in QUANTITIES:
                # Tables 2-3 are over the safe landings only (README, "Outcomes of a flight")
                vals = np.array(
                    db.execute(
                        f"SELECT {cols[q]} FROM runs WHERE law=? AND case_name=? AND status = 'landed'", (law, case)
                    ).fetchall(),
                    float,
                ).ravel()
                assert st["used"] == vals.size
                if vals.size < 2:
                    continue
                assert st[q]["mean"] == pytest.approx(vals.mean(), rel=1e-12, abs=1e-15)
                assert st[q]["sd"] == pytest.approx(
                    np.sqrt(np.sum((vals - vals.mean()) ** 2) / (vals.size - 1)), rel=1e-9
                )
            counts = dict(
                db.execute(
                    "SELECT status, COUNT(*) FROM runs WHERE law=? AND case_name=? GROUP BY status", (law, case)
                ).fetchall()
            )
            assert {k: v for k, v in st["outcomes"].items() if v} == counts
            hits = db.execute(
                "SELECT COUNT(*) FROM runs WHERE law=? AND case_name=? AND terrain_violated=1 AND status!='failed'",
                (law, case),
            ).fetchone()[0]
            assert st["terrain_hits"] == hits
            assert st["runs"] == N
    db.close()


def test_t_test_matches_scipy_and_the_textbook_formula(serial):
    rows = serial.rows
    aug = {r.idx: r.fuel_used_kg for r in rows if r.law == "aug-osg" and r.case == "zero"}
    mss = {r.idx: r.fuel_used_kg for r in rows if r.law == "mss-otalg" and r.case == "zero"}
    a = np.array([aug[i] for i in range(N)])
    b = np.array([mss[i] for i in range(N)])
    ref = sps.ttest_rel(a, b, alternative="greater")
    test = paired_fuel_ttest(rows, "zero", pairs="all")  # no run of the sample failed: all N pairs
    assert test.t == ref.statistic and test.p == ref.pvalue and test.n == N
    d = a - b
    assert test.t == pytest.approx(d.mean() / (d.std(ddof=1) / math.sqrt(N)), rel=1e-12)
    safe = [r.idx for r in rows if r.case == "zero" and r.law == "aug-osg" and r.status == "landed"]
    safe = [
        i
        for i in safe
        if any(r.idx == i and r.case == "zero" and r.law == "mss-otalg" and r.status == "landed" for r in rows)
    ]
    default = paired_fuel_ttest(rows, "zero")
    assert default.pairs == "safe" and default.n == len(safe)
    assert default.t == sps.ttest_rel(a[safe], b[safe], alternative="greater").statistic
    stats = campaign_statistics(rows, SMALL.laws, SMALL.cases)
    assert stats["t_stat_fuel_aug_osg_vs_mss"] == default.t and stats["t_stat_fuel_aug_osg_vs_mss_all_pairs"] == test.t


def test_tables_carry_measured_and_paper_values(serial):
    stats = campaign_statistics(serial.rows, SMALL.laws, SMALL.cases)
    md = table_markdown(stats, "zero")
    assert "366.67 (12.72)" in md and "mss-otalg" in md
    csv_text = table_csv(stats, "perturbed")
    line = [x for x in csv_text.splitlines() if x.startswith("perturbed,aug-osg,fuel_used_kg")][0]
    assert line.split(",")[5:7] == ["381.33", "12.46"]
    mean = float(line.split(",")[3])
    assert mean == stats["cases"]["perturbed"]["aug-osg"]["fuel_used_kg"]["mean"]


# ------------------------------------------------------------- command line
def test_cli_json_layout_and_outputs(serial, tmp_path, capsys):
    code = main(
        [
            "montecarlo",
            "--n",
            str(N),
            "--seed",
            str(SMALL.seed),
            "--store",
            str(serial.store_path),
            "--out",
            str(tmp_path),
            "--json",
            "--no-progress",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"runs", "cases", "t_stat_fuel_aug_osg_vs_mss", "t_stat_fuel_aug_osg_vs_mss_all_pairs"}
    assert list(out["cases"]) == ["zero", "perturbed"]
    for case in out["cases"].values():
        assert list(case) == list(SMALL.laws)
        for st in case.values():
            assert set(st) == {*QUANTITIES, "terrain_hits", "failures", "runs", "used", "outcomes"}
            assert list(st["outcomes"]) == list(FLIGHT_OUTCOMES) and sum(st["outcomes"].values()) == st["runs"]
            assert set(st["fuel_used_kg"]) == {"mean", "sd"}
    direct = campaign_statistics(serial.rows, SMALL.laws, SMALL.cases)
    assert out["cases"]["zero"]["otalg"]["dvz_mps"]["mean"] == direct["cases"]["zero"]["otalg"]["dvz_mps"]["mean"]
    for stem in ("landingDispersion_0aP", "landingDispersion_aP", "landingDispersion_xy"):
        assert (tmp_path / f"{stem}.png").stat().st_size > 0 and (tmp_path / f"{stem}.pdf").stat().st_size > 0
    for n in (2, 3):
        for ext in ("md", "tex", "csv"):
            assert (tmp_path / f"montecarlo_table{n}.{ext}").exists()


def test_cli_text_report(serial, tmp_path, capsys):
    code = main(
        [
            "montecarlo",
            "--n",
            "3",
            "--seed",
            str(SMALL.seed),
            "--store",
            str(serial.store_path),
            "--out",
            str(tmp_path),
            "--no-figures",
            "--no-progress",
            "--laws",
            "mss-otalg,aug-osg",
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "Table 2" in text and "Table 3" in text and "paired t-test" in text and "0 run now" in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--n", "0"], "--n 0"),
        (["--workers", "-1"], "--workers -1"),
        (["--laws", "mss-otalg,osg"], "unknown law 'osg'"),
        (["--cases", "windy"], "unknown case 'windy'"),
        (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
    ],
)
def test_cli_bad_input_is_a_clear_error(extra, message, tmp_path, capsys):
    argv = ["montecarlo", "--n", "2", "--store", str(tmp_path / "s.sqlite"), "--out", str(tmp_path), "--no-progress"]
    t0 = time.monotonic()
    assert main(argv + extra) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert time.monotonic() - t0 < 15  # the scheduler timeout is a few seconds


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n": 0}, "n = 0 must be an integer >= 1"),
        ({"seed": -1}, "seed = -1"),
        ({"laws": ()}, "no laws given"),
        ({"laws": ("ogl", "ogl")}, "repeat a name"),
        ({"dispersion": "sigma"}, "dispersion = 'sigma'"),
        ({"integrator": "euler"}, "integrator = 'euler'"),
        ({"steps_per_period": 0}, "steps_per_period = 0"),
    ],
)
def test_campaign_config_validates(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CampaignConfig(**kwargs)


def test_run_campaign_rejects_bad_workers_and_chunk():
    with pytest.raises(ConfigError, match="workers = -2"):
        run_campaign(SMALL, None, workers=-2, progress=False)
    with pytest.raises(ConfigError, match="chunk = 0"):
        run_campaign(SMALL, None, chunk=0, progress=False)


def test_cli_store_of_another_campaign_is_a_clear_error(serial, tmp_path, capsys):
    argv = [
        "montecarlo",
        "--n",
        "2",
        "--seed",
        str(SMALL.seed + 1),
        "--store",
        str(serial.store_path),
        "--out",
        str(tmp_path),
        "--no-progress",
        "--no-figures",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "belongs to campaign" in err and "seed: 5 (store) vs 6 (this run)" in err


# ----------------------------------------------------------------- library
def test_the_campaign_layer_names_its_public_api_in_its_package():
    import mss_casadi.campaign as layer
    from mss_casadi.campaign import executor, rows, states

    for name in (
        "CampaignConfig",
        "InitialState",
        "Rejection",
        "check_workers",
        "run_campaign",
        "run_tasks",
        "run_config",
        "run_seed",
        "sample_initial_states",
        "execute",
        "default_workers",
        "connect_scheduler",
        "DEFAULT_DISPERSION",
        "DISPERSIONS",
        "INTEGRATORS",
    ):
        assert name in layer.__all__ and hasattr(layer, name), name
    assert layer.run_tasks is executor.run_tasks and layer.run_seed is rows.run_seed
    assert layer.InitialState is states.InitialState
    assert "run_tasks" not in cmp.__all__  # the leaf module re-exports nothing: each name has one home


def test_executor_runs_plain_functions_and_tasks_that_run_themselves(serial):
    from mss_casadi.campaign import executor

    assert sorted(executor.execute([1, 2, 3], workers=0, run=abs)) == [1, 2, 3]
    got = []
    assert (
        executor.run_tasks([[1, 2], [3]], got.append, workers=0, run=list, total=3, failures=len, progress=False) == 3
    )
    assert got == [[1, 2], [3]]
    states, _ = sample_initial_states(SMALL)
    task = cmp.Task(SMALL, "ogl", "zero", tuple(states[:2]))
    rows = list(executor.execute([task], workers=0))[0]
    assert _same(rows, [r for r in serial.rows if r.law == "ogl" and r.case == "zero" and r.idx < 2])
    lost = task.failed_rows("dask: KilledWorker", math.nan)
    assert [(r.status, r.reason, r.idx) for r in lost] == [
        ("failed", "dask: KilledWorker", 0),
        ("failed", "dask: KilledWorker", 1),
    ]
    with executor.scheduler_client(None) as client:
        assert client is None
    with pytest.raises(ConfigError, match="workers = 1.5"):
        executor.check_workers(1.5)


def test_default_store_is_named_by_the_campaign_id():
    from pathlib import Path

    import mss_casadi.cli.montecarlo as cli_montecarlo
    import mss_casadi.studies.gap as gap_study

    path = Path("results") / f"montecarlo-{SMALL.campaign_id}.sqlite"
    assert SMALL.default_store() == path
    # one definition: the campaign's method; no module-level copies in the runner, the gap study or the CLI
    assert not any(hasattr(m, "default_store") for m in (cmp, gap_study, cli_montecarlo))
    assert SMALL.with_(seed=6).default_store() != path


def test_study_run_and_write_give_the_command_line_tables(serial, tmp_path, capsys):
    from mss_casadi.studies import montecarlo as study

    result = study.run(n=2, seed=SMALL.seed, store=serial.store_path, workers=0)
    assert result.config.campaign_id == SMALL.campaign_id and result.campaign.executed == 0
    assert _same(result.campaign.rows, [r for r in serial.rows if r.idx < 2])
    files = study.write(result, tmp_path / "lib", figures=False)
    assert sorted(f.name for f in files) == sorted(
        f"montecarlo_table{t}.{e}" for t in (2, 3) for e in ("md", "tex", "csv")
    )
    argv = [
        "montecarlo",
        "--n",
        "2",
        "--seed",
        str(SMALL.seed),
        "--store",
        str(serial.store_path),
        "--out",
        str(tmp_path / "cli"),
        "--no-figures",
        "--no-progress",
    ]
    assert main(argv) == 0
    capsys.readouterr()
    for f in files:
        assert f.read_bytes() == (tmp_path / "cli" / f.name).read_bytes(), f.name
    assert main([*argv, "--json"]) == 0
    # NaN (no safe landing of OGL in 2 states) is printed as null
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(jsonable(result.statistics)))


def test_study_numbers_and_report(serial):
    from mss_casadi.laws.registry import law_labels
    from mss_casadi.model.published import PAPER_T_STAT
    from mss_casadi.studies import montecarlo as study

    result = study.run(n=N, seed=SMALL.seed, store=serial.store_path, workers=0)
    numbers = result.to_dict()
    assert set(numbers) == {"campaign_id", "statistics", "t_tests", "t_tests_all_pairs"}
    assert numbers["statistics"] == campaign_statistics(serial.rows, SMALL.laws, SMALL.cases)
    test = paired_fuel_ttest(serial.rows, "zero")
    assert numbers["t_tests"]["zero"] == {
        "t": test.t,
        "p": test.p,
        "n": test.n,
        "mean_difference_kg": test.mean_difference_kg,
        "pairs": "safe",
    }
    every = paired_fuel_ttest(serial.rows, "zero", pairs="all")
    assert numbers["t_tests_all_pairs"]["zero"]["t"] == every.t and numbers["t_tests_all_pairs"]["zero"]["n"] == N
    md = study.report(result)
    assert md.startswith(
        f"Campaign {SMALL.campaign_id}: n = {N}, seed = {SMALL.seed}, Table 1 read as sd; "
        f"{len(serial.rows)} runs in the SQLite store `serial.sqlite` (a local file, not committed)."
    )
    assert "](serial.sqlite)" not in md  # issue 26, item 13: no link to a file git ignores (figures/report.md)
    assert "## Table 2 and Fig. landingDispersion_0aP (a_p = 0)" in md
    assert "## Table 3 and Fig. landingDispersion_aP (a_p != 0)" in md
    assert table_markdown(result.statistics, "perturbed", law_labels()) in md
    assert f"t = {test.t:.2f}, p = {test.p:.3g}, n = {test.n} pairs where both landed safely" in md
    assert f"over all {N} pairs that did not fail: t = {every.t:.2f} (paper: t = {PAPER_T_STAT})" in md
    assert "![xy](landingDispersion_xy.png)" in md


def test_study_script_writes_both_readings(tmp_path, monkeypatch, capsys):
    import runpy
    from pathlib import Path

    script = runpy.run_path(str(Path(__file__).parents[2] / "studies" / "montecarlo.py"), run_name="mc_script")
    monkeypatch.chdir(tmp_path)  # the default stores results/montecarlo-<id>.sqlite go here
    assert script["main"](["--n", "1", "--workers", "0", "--out", "fig"]) == 0
    text = capsys.readouterr().out
    assert "read as standard deviations" in text and "read as variances" in text
    assert len(list((tmp_path / "results").glob("montecarlo-*.sqlite"))) == 2
    for folder in (tmp_path / "fig", tmp_path / "fig" / "dispersion-variance"):
        assert (folder / "montecarlo_table2.md").exists() and (folder / "landingDispersion_aP.png").exists()


def _record(**times):
    from mss_casadi.campaign.rows import controller_record

    return controller_record(
        {
            "replans": 10,
            "replan_failures": 0,
            "gfold_fallbacks": 0,
            "kept_plan": 0,
            "margin_releases": 1,
            "terrain_replans": 0,
            **times,
        }
    )


def test_controller_statistics_sum_the_counts_and_summarise_the_times():
    """Hand-computed: medians of the runs' medians, numpy's linear 99th percentile of the runs' p99
    (10, 20, 30: 20 + 0.98 * 10 = 29.8); a run without re-plans (NaN times: null) counts but has no time."""
    from mss_casadi.campaign.controllerstats import controller_statistics, controller_table_markdown

    def row(law, stats):
        return RunRow("c", law, "zero", 0, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "landed", "", controller_stats=stats)

    rows = [
        row("lcvx-mpc", _record(solve_ms_median=m, solve_ms_p99=p, cpu_ms_median=m / 2, cpu_ms_p99=p / 2))
        for m, p in ((1.0, 10.0), (2.0, 20.0), (4.0, 30.0))
    ]
    rows[1] = row("lcvx-mpc", rows[1].controller_stats.replace('"replan_failures": 0', '"replan_failures": 2'))
    rows.append(row("lcvx-mpc", _record(solve_ms_median=math.nan)))
    rows.append(row("ogl", None))
    c = controller_statistics(rows)
    assert list(c) == ["zero"] and list(c["zero"]) == ["lcvx-mpc"]
    s = c["zero"]["lcvx-mpc"]
    assert (s["runs"], s["replans"], s["replan_failures"], s["runs_with_failures"], s["margin_releases"]) == (
        4,
        40,
        2,
        1,
        4,
    )
    assert s["solve_ms_median"] == 2.0 and s["cpu_ms_median"] == 1.0
    assert s["solve_ms_p99"] == pytest.approx(29.8) and s["cpu_ms_p99"] == pytest.approx(14.9)
    assert "| LCVX-MPC | zero | 4 | 40 | 2 (1) | 0 | 0 | 2 | 29.8 | 1 | 14.9 |" in controller_table_markdown(
        c, {"lcvx-mpc": "LCVX-MPC"}
    )
    assert controller_statistics(rows[-1:]) == {} and controller_table_markdown({}) == ""


def test_a_controller_law_campaign_stores_its_records_and_reports_them(tmp_path):
    """One lcvx-mpc run beside OGL (fast integrator, in process): the row carries the flight's record; the study
    writes controller_table.md and a report section, the same from the rows and streamed from the store."""
    from mss_casadi.laws.registry import law_labels
    from mss_casadi.studies import montecarlo as study

    store = tmp_path / "mpc.sqlite"
    res = study.run(n=1, seed=0, laws=("ogl", "lcvx-mpc"), cases=("zero",), store=store, workers=0)
    (row,) = [r for r in res.campaign.rows if r.law == "lcvx-mpc"]
    rec = json.loads(row.controller_stats)
    assert rec["replans"] >= 50 and [r.controller_stats for r in res.campaign.rows if r.law == "ogl"] == [None]
    s = res.controller["zero"]["lcvx-mpc"]
    assert list(res.controller["zero"]) == ["lcvx-mpc"] and s["runs"] == 1
    assert s["replans"] == rec["replans"] and s["solve_ms_median"] == rec["solve_ms_median"]
    streamed = study.run(
        n=1, seed=0, laws=("ogl", "lcvx-mpc"), cases=("zero",), store=store, workers=0, keep_rows=False
    )
    assert streamed.campaign.executed == 0 and streamed.controller == res.controller
    files = study.write(res, tmp_path / "out", figures=False)
    table = (tmp_path / "out" / "controller_table.md").read_text()
    assert tmp_path / "out" / "controller_table.md" in files
    assert f"| {law_labels()['lcvx-mpc']} | zero | 1 | {rec['replans']} |" in table
    assert "## Re-plans of the controller laws" in study.report(res)
    assert res.to_dict()["controller_statistics"] == res.controller
