"""The gap study's references on the executors (issue 14 item 3): parallel = serial, resumption after an
interruption, the cache's layout checks, and the cheaper exact-terrain search against the earlier one."""

from __future__ import annotations

import json
import sqlite3

import pytest

from mss_casadi.analyses.gap import GapConfig, ReferenceCache, run_references
from mss_casadi.analyses.gap import references as refs_mod
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.errors import ConfigError
from mss_casadi.lcvx.formulation import LCVXProblem
from mss_casadi.model.config import Planet, Vehicle

#: Terrain-free references on a coarse grid: a state costs well under a second.
FAST = GapConfig(campaign=CampaignConfig(n=3, seed=0, laws=("mss-otalg",), cases=("zero",)), n_nodes=30, terrain="none")
#: Monte Carlo state 17 of CampaignConfig(n=300, seed=0) (tests/lcvx/test_lcvx.py CORNER_CUTS): its terrain-free
#: optimum cuts a corner, so the free-t_f reference searches the exact terrain.
STATE_17 = (
    (3672.906094135863, -1378.166732348369, 2643.2188090991376),
    (-137.03651671414636, 63.26668762254574, -79.49448352699545),
)


def _states(n=3):
    states, _ = sample_initial_states(FAST.campaign, n)
    return [(s.r0, s.v0) for s in states]


def _same(got, want) -> bool:
    """The same references up to the solver's tolerance (wall times aside).

    Not bit for bit: cvxpy updates one Clarabel solver in place per process, so a solve's last digits
    depend on the solves before it in that process (measured: 3e-9 kg between two serial passes of the
    same states in one process, the same between serial and pool); discrete fields must be equal.
    """
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.keys() == w.keys()
        for kind in w:
            for f, v in w[kind].items():
                if f == "solve_time_s":
                    continue
                if isinstance(v, float) and not isinstance(v, bool):
                    assert g[kind][f] == pytest.approx(v, rel=1e-9, abs=1e-6), (kind, f)
                else:
                    assert g[kind][f] == v, (kind, f)
    return True


@pytest.fixture(scope="module")
def serial():
    return run_references(FAST, _states(), None, workers=0, progress=False)[0]


def test_pool_references_equal_serial_ones(serial):
    pooled, computed = run_references(FAST, _states(), None, workers=2, progress=False)
    assert computed == 3
    assert _same(pooled, serial)


@pytest.mark.slow  # a Dask cluster of a worker process: ~20 s on a free machine
def test_dask_references_equal_serial_ones(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        got, computed = run_references(
            FAST, _states(), tmp_path / "d.sqlite", scheduler=cl.scheduler_address, progress=False
        )
    assert computed == 3
    assert _same(got, serial)
    cache = ReferenceCache(tmp_path / "d.sqlite")  # stored as they finished: a re-run solves nothing
    assert cache.count() == 3
    cache.close()
    assert run_references(FAST, _states(), tmp_path / "d.sqlite", workers=0, progress=False)[1] == 0


def test_interrupted_reference_pass_keeps_the_solved_states(serial, tmp_path, monkeypatch):
    """Ctrl-C during the second state: the first is stored, the next pass solves only the other two."""
    store = tmp_path / "refs.sqlite"
    real, calls = refs_mod.state_references, []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(refs_mod, "state_references", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_references(FAST, _states(), store, workers=0, progress=False)
    monkeypatch.setattr(refs_mod, "state_references", real)
    got, computed = run_references(FAST, _states(), store, workers=0, progress=False)
    assert computed == 2  # the code before issue 14 lost the whole 4-state task: 3
    assert _same(got, serial)


def test_cache_refuses_a_table_of_other_columns(tmp_path):
    path = tmp_path / "other.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE gap_references (key TEXT PRIMARY KEY, payload TEXT)")
    db.commit()
    db.close()
    with pytest.raises(ConfigError, match="columns"):
        ReferenceCache(path)


def test_cache_refuses_another_schema_version(tmp_path):
    path = tmp_path / "v99.sqlite"
    ReferenceCache(path).close()
    db = sqlite3.connect(path)
    db.execute("UPDATE gap_references_meta SET value = '99' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    with pytest.raises(ConfigError, match="schema version '99'"):
        ReferenceCache(path)


def test_cache_refuses_a_file_that_is_not_sqlite(tmp_path):
    path = tmp_path / "text.sqlite"
    path.write_text("not a database\n")
    with pytest.raises(ConfigError, match="not a SQLite database"):
        ReferenceCache(path)


def test_cache_reads_a_file_written_before_the_version(tmp_path):
    """A references table of this layout without a version record (written before it) is version 1."""
    path = tmp_path / "old.sqlite"
    db = sqlite3.connect(path)
    db.execute(
        "CREATE TABLE gap_references (key TEXT PRIMARY KEY, r0 TEXT NOT NULL, v0 TEXT NOT NULL, "
        "m0 REAL NOT NULL, payload TEXT NOT NULL)"
    )
    db.execute("INSERT INTO gap_references VALUES ('k', '[0,0,0]', '[0,0,0]', 1905.0, ?)", (json.dumps(_REFS),))
    db.commit()
    db.close()
    cache = ReferenceCache(path)
    assert cache.count() == 1 and cache.get_many(["k"]) == {"k": _REFS}
    cache.close()


_REFS = {kind: {"status": "infeasible", "reason": "", "fuel_used_kg": None} for kind in ("fixed", "free")}


@pytest.mark.parametrize(
    "payload, why",
    [
        ("{not json", r"is not JSON \(Expecting property name"),
        ("", r"is not JSON \(Expecting value"),
        ("[]", r"is '\[\]', not an object of the references \['fixed', 'free'\]"),
        ("{}", r"has no 'fixed' reference with a status \(found null\)"),
        ('{"fixed": 5}', r"has no 'fixed' reference with a status \(found 5\)"),
        (json.dumps({**_REFS, "free": {"status": "optimal", "fuel_used_kg": 300.0}}), r"without a number 'tf_s'"),
    ],
    ids=["not-json", "empty", "list", "empty-object", "fixed-5", "optimal-without-tf"],
)
def test_a_damaged_reference_payload_is_refused_in_one_line(tmp_path, payload, why):
    """Issue 26, item 8: each of these payloads ended in a traceback (get_many, gap tables); now the cache is
    refused when opened, naming the file, the row and the SQL that deletes it (its state is then solved again)."""
    path = tmp_path / "cache.sqlite"
    cache = ReferenceCache(path)
    cache.put_many([("good", [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], 1905.0, _REFS)])
    cache.table.put([("bad-key", "[0,0,0]", "[0,0,0]", 1905.0, payload)])
    cache.close()
    for open_it in (lambda: ReferenceCache(path), lambda: run_references(FAST, _states(), path, workers=0)):
        with pytest.raises(ConfigError, match=why) as err:
            open_it()
        text = str(err.value)
        assert "\n" not in text and str(path) in text and "in the row of key 'bad-key'" in text
        assert "DELETE FROM gap_references WHERE key IN ('bad-key')" in text and "--store" in text
    statement = text.split('"')[1]
    db = sqlite3.connect(path)
    with db:
        db.execute(statement)
    db.close()
    cache = ReferenceCache(path)  # the fix named works: the good row is kept
    assert cache.count() == 1 and cache.get_many(["good"]) == {"good": _REFS}
    cache.close()


def test_gap_config_checks_the_solver():
    with pytest.raises(ConfigError, match="not an installed cvxpy solver"):
        GapConfig(solver="NO-SUCH-SOLVER")
    with pytest.raises(ConfigError, match="search"):
        GapConfig(search="quick")


def test_warm_exact_search_gives_the_full_search_reference():
    """The compact terrain rows and the warm entry-node search end at the earlier search's optimum."""
    r0, v0 = STATE_17
    full = LCVXProblem(Vehicle(), Planet(), n_nodes=30, terrain_mode="exact", compact_terrain=False)
    warm = LCVXProblem(Vehicle(), Planet(), n_nodes=30, terrain_mode="exact")
    a = full.solve_free_tf(r0, v0, bracket=(28.0, 40.0), tol=1.0, verify=False)
    b = warm.solve_free_tf(r0, v0, bracket=(28.0, 40.0), tol=1.0, verify=False, switch_search="warm")
    assert a.ok and b.ok and a.switch_nodes  # the terrain is active
    assert b.tf_s == a.tf_s and b.switch_nodes == a.switch_nodes
    # same optimum to the re-linearisation's tolerance (fuel_tol 1e-3 kg); measured: ~1e-9 kg
    assert b.fuel_used_kg == pytest.approx(a.fuel_used_kg, abs=1e-6)
