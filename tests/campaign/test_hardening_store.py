"""Hardening of stores, executors and the sampler (issue 11, items 5-10; issue 16, item 5; issue 26, items 8-9).

Damaged or foreign stores are refused in one line when opened; two processes share one store without
running a run twice; a mismatch names the configuration keys; pool workers die with their parent; the
pool is capped at the cores; a campaign of 10^9 states starts at once; a bad scheduler address is one
line; the sampler rejects states that cannot stop above the step under them.
"""

import json
import math
import os
import random
import signal
import socket
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from mss_casadi.campaign import campaigns as cmp
from mss_casadi.campaign import executor
from mss_casadi.campaign import states as sampling
from mss_casadi.campaign import store as store_mod
from mss_casadi.campaign.campaigns import run_campaign
from mss_casadi.campaign.rows import RunRow
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.states import sample_initial_states
from mss_casadi.campaign.store import RunStore
from mss_casadi.cli import main
from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config

CC = CampaignConfig(n=2, seed=1)
TINY = CampaignConfig(n=2, seed=5, laws=("ogl",), cases=("zero",))


def _row(idx, law="ogl", case="zero"):
    return RunRow.from_dict(
        {
            "campaign_id": CC.campaign_id,
            "law": law,
            "case": case,
            "idx": idx,
            "seed": 7 + idx,
            "r0": [1.0, 2.0, 2500.0],
            "v0": [0.1, -0.2, -80.0],
            "status": "landed",
            "reason": "",
            "fuel_used_kg": 366.5 + idx,
            "touchdown_time_s": 99.0,
            "final_position_m": [1e-3, 2e-3, 0.05],
            "final_velocity_mps": [0.01, 0.02, -0.7],
            "miss_distance_m": 0.05,
            "horizontal_miss_m": 2e-3,
            "min_terrain_clearance_m": 0.05,
            "min_step_clearance_m": math.inf,
            "terrain_violated": False,
            "peak_thrust_n": 31000.0,
            "min_thrust_n": 5200.0,
            "max_thrust_tilt_deg": 37.5,
            "wall_time_s": 0.01,
            "t_f_s": 100.0,
            "controller_stats": None,
        }
    )


@pytest.fixture
def full_store(tmp_path):
    """A store of 600 runs (many pages), closed (its WAL checkpointed into the file)."""
    path = tmp_path / "full.sqlite"
    with RunStore(path, CC) as st:
        st.add_rows([_row(i, law) for i in range(150) for law in ("ogl", "otalg", "aug-osg", "mss-otalg")])
    return path


def _sql(path, *statements):
    db = sqlite3.connect(path)
    with db:
        for s in statements:
            db.execute(s)
    db.close()


def _random_bytes_mid_file(path):
    data = bytearray(path.read_bytes())
    rnd = random.Random(11)
    mid = len(data) // 2
    data[mid : mid + 512] = bytes(rnd.randrange(256) for _ in range(512))
    path.write_bytes(bytes(data))


DAMAGE = {
    "random-bytes-mid-file": (_random_bytes_mid_file, r"is damaged \("),
    "truncated": (lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]), r"is damaged \("),
    "bad-meta-json": (
        lambda p: _sql(p, "UPDATE meta SET value = '{not json' WHERE key = 'identity'"),
        r"identity in its meta table is not valid JSON",
    ),
    "meta-key-missing": (
        lambda p: _sql(p, "DELETE FROM meta WHERE key = 'campaign_id'"),
        r"meta table has no 'campaign_id'",
    ),
    "dropped-runs-table": (lambda p: _sql(p, "DROP TABLE runs"), r"table runs is missing"),
    "non-numeric-cell": (
        lambda p: _sql(p, "UPDATE runs SET fuel_used_kg = 'abc' WHERE idx = 3 AND law = 'ogl'"),
        r"cells of the wrong type in table runs: 1 in column fuel_used_kg",
    ),
    "blob-controller-record": (
        lambda p: _sql(p, "UPDATE runs SET controller_stats = X'00ff' WHERE idx = 4"),
        r"cells of the wrong type in table runs: 4 in column controller_stats",
    ),
    # issue 26, items 8 and 9: values SQLite's types allow but a store never holds
    "bogus-status": (
        lambda p: _sql(p, "UPDATE runs SET status = 'bogus' WHERE idx = 2 AND law = 'otalg'"),
        r"1 in column status \(must be an outcome: landed, terrain, .*\); the first in the row law 'otalg', "
        r"case_name 'zero', idx 2\); delete those rows and run again",
    ),
    "non-json-controller-record": (
        lambda p: _sql(p, "UPDATE runs SET controller_stats = '{\"replans\": 3' WHERE idx = 5 AND law = 'ogl'"),
        r"1 in column controller_stats \(must be a JSON object or NULL\); the first in the row law 'ogl', "
        r"case_name 'zero', idx 5\)",
    ),
    "controller-record-not-an-object": (
        lambda p: _sql(p, "UPDATE runs SET controller_stats = '[1, 2]' WHERE idx < 3 AND law = 'ogl'"),
        r"3 in column controller_stats \(must be a JSON object or NULL\); the first in the row law 'ogl'",
    ),
    "edited-identity": (
        lambda p: _sql(p, "UPDATE meta SET value = json_set(value, '$.seed', 2) WHERE key = 'identity'"),
        rf"identity of campaign {CC.campaign_id} in its meta table no longer hashes to that id: it was edited\); "
        r"undo the edit, or move it away",
    ),
    "zero-bytes": (lambda p: p.write_bytes(b""), r"is empty \(0 bytes\).*delete it"),
    "not-sqlite": (lambda p: p.write_text("not sqlite at all, " * 100), r"is not a SQLite database"),
}


# ------------------------------------------------------------ item 5: damaged stores
@pytest.mark.parametrize("mode", list(DAMAGE))
def test_a_damaged_store_is_refused_when_opened_in_one_line(full_store, mode):
    damage, message = DAMAGE[mode]
    damage(full_store)
    with pytest.raises(ConfigError, match=message) as err:
        RunStore(full_store, CC)
    text = str(err.value)
    assert "\n" not in text and str(full_store) in text and "--store" in text


def test_the_damaged_rows_deleted_as_the_message_says_are_computed_again(full_store):
    """The fix of a bad cell (issue 26, items 8-9) is an SQL statement that deletes just the damaged rows."""
    DAMAGE["bogus-status"][0](full_store)
    DAMAGE["non-json-controller-record"][0](full_store)
    with pytest.raises(ConfigError) as err:
        RunStore(full_store, CC)
    text = str(err.value)
    assert "1 in column status" in text and "1 in column controller_stats" in text
    statement = text.split('"')[1]  # sqlite3 'FILE' "DELETE FROM runs WHERE ..."
    assert statement.startswith("DELETE FROM runs WHERE ")
    _sql(full_store, statement)
    with RunStore(full_store, CC) as st:
        assert st.count() == 600 - 2
        assert ("otalg", "zero", 2) not in st.done_keys() and ("ogl", "zero", 5) not in st.done_keys()


def test_an_edited_sweep_point_identity_is_refused(tmp_path):
    path = tmp_path / "sweep.sqlite"
    RunStore(path, CC, multi=True).close()
    _sql(path, "UPDATE sweep_points SET identity = json_set(identity, '$.seed', 2)")
    with pytest.raises(ConfigError, match=rf"identity of campaign {CC.campaign_id} in its table sweep_points no "):
        RunStore(path, CC, multi=True)


def test_an_unrelated_sqlite_database_is_refused_and_left_untouched(tmp_path):
    path = tmp_path / "people.sqlite"
    _sql(path, "CREATE TABLE people (name TEXT)", "INSERT INTO people VALUES ('ada')")
    before = path.read_bytes()
    with pytest.raises(ConfigError, match=r"is a SQLite database but not a mss-casadi store \(tables: people\)"):
        RunStore(path, CC)
    assert path.read_bytes() == before
    tables = sqlite3.connect(path).execute("SELECT name FROM sqlite_master").fetchall()
    assert tables == [("people",)]


def test_a_new_store_never_appears_half_made(tmp_path):
    path = tmp_path / "sub" / "new.sqlite"
    with RunStore(path, CC) as st:
        assert st.count() == 0
    assert sorted(p.name for p in path.parent.iterdir()) == ["new.sqlite"]  # the temporary file is gone
    meta = dict(sqlite3.connect(path).execute("SELECT key, value FROM meta").fetchall())
    assert meta["campaign_id"] == CC.campaign_id and json.loads(meta["identity"]) == CC.identity()


def test_the_command_line_refuses_a_damaged_store_before_running(full_store, tmp_path, capsys):
    DAMAGE["non-numeric-cell"][0](full_store)
    argv = [
        "montecarlo",
        "--n",
        "2",
        "--seed",
        "1",
        "--workers",
        "0",
        "--store",
        str(full_store),
        "--out",
        str(tmp_path / "out"),
        "--no-figures",
        "--no-progress",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is damaged" in err and "Traceback" not in err


def test_a_late_read_failure_keeps_the_finished_runs_and_says_so(tmp_path, monkeypatch):
    path = tmp_path / "late.sqlite"

    def broken(rec):
        raise ValueError("could not convert string to float: 'abc'")

    monkeypatch.setattr(store_mod, "_unflatten", broken)
    with pytest.raises(
        ConfigError, match=r"reading the runs back from store .* failed .*the runs stored so far are kept"
    ):
        run_campaign(TINY, path, workers=0, progress=False)
    monkeypatch.undo()
    with RunStore(path, TINY) as st:
        assert st.count() == 2 and len(st.rows()) == 2
    assert run_campaign(TINY, path, workers=0, progress=False).executed == 0


# ------------------------------------------------------------ item 7: what differs
def test_a_mismatch_names_the_configuration_keys_that_differ(tmp_path):
    path = tmp_path / "m.sqlite"
    RunStore(path, CC).close()
    other = CC.with_(base=Config().with_(scenario={"thrust_error": False}, vehicle={"tau": 0.25}))
    with pytest.raises(ConfigError) as err:
        RunStore(path, other)
    text = str(err.value)
    assert "scenario.thrust_error: true (store) vs false (this run)" in text
    assert f"vehicle.tau: {json.dumps(Config().vehicle.tau)} (store) vs 0.25 (this run)" in text
    assert "model/scenario configuration differs" not in text


def test_a_store_of_the_first_sampling_rule_is_named_as_such():
    old = {**TINY.identity(), "sampling": "sequential-redraw-v1"}
    assert store_mod.identity_differences(old, TINY.identity()) == [
        'sampling: "sequential-redraw-v1" (store) vs "sequential-redraw-v2" (this run)'
    ]


# ------------------------------------------------------------ item 6: two processes, one store
_DRIVER = textwrap.dedent(
    """
    import json, os, sys, time
    from mss_casadi.campaign.campaigns import CampaignConfig, run_campaign
    go = sys.argv[2]
    while not os.path.exists(go):
        time.sleep(0.01)
    res = run_campaign(CampaignConfig(n=6, seed=5), sys.argv[1], workers=0, chunk=1, progress=False)
    print(json.dumps({"executed": res.executed, "rows": len(res.rows),
                      "keys": sorted({(r.law, r.case, r.idx) for r in res.rows})}))
    """
)


def test_two_processes_on_one_store_share_the_work_and_run_nothing_twice(tmp_path):
    path, go = tmp_path / "shared.sqlite", tmp_path / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _DRIVER, str(path), str(go)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    time.sleep(1.0)
    go.touch()
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err[-2000:]
        outs.append(json.loads(out.strip().splitlines()[-1]))
    want = 6 * 4 * 2
    assert [o["rows"] for o in outs] == [want, want]  # both end with every row
    assert sum(o["executed"] for o in outs) == want  # and no run was computed twice
    assert min(o["executed"] for o in outs) > 0  # both did some
    with RunStore(path, CampaignConfig(n=6, seed=5)) as st:
        assert st.count() == want
        assert st.db.execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0


def test_claims_of_a_live_process_are_waited_for_and_of_a_dead_one_taken_over(tmp_path, monkeypatch):
    path = tmp_path / "claimed.sqlite"
    RunStore(path, TINY).close()
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1.5)"])
    owner = f"{socket.gethostname()}:{sleeper.pid}:{store_mod._process_start(sleeper.pid)}:feed"
    _sql(path, f"INSERT INTO claims VALUES ('{TINY.campaign_id}', 'ogl', 'zero', 1, '{owner}', {time.time()})")
    with RunStore(path, TINY) as st:
        assert st.claim([("ogl", "zero", 0), ("ogl", "zero", 1)]) == {("ogl", "zero", 0)}  # 1 is the sleeper's
        assert st.selection_status(("ogl",), ("zero",), 2) == (0, {str(sleeper.pid): 1})
    monkeypatch.setattr(cmp, "WAIT_POLL_S", 0.1)
    res = run_campaign(TINY, path, workers=0, progress=False)  # runs idx 0, waits, then takes idx 1 over
    assert sleeper.poll() is not None  # it had ended (a zombie until reaped: its claim was void anyway)
    assert res.executed == 2 and len(res.rows) == 2
    assert sqlite3.connect(path).execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0


# ------------------------------------------------------------ item 8: workers die with their parent
def test_pool_workers_and_the_resource_tracker_exit_when_the_parent_is_killed(tmp_path):
    psutil = pytest.importorskip("psutil")
    argv = [
        "montecarlo",
        "--n",
        "40",
        "--seed",
        "3",
        "--workers",
        "2",
        "--chunk",
        "1",
        "--store",
        str(tmp_path / "k.sqlite"),
        "--out",
        str(tmp_path),
        "--no-figures",
        "--no-progress",
    ]
    code = f"import sys; from mss_casadi.cli import main; sys.exit(main({argv!r}))"
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    kids = []
    while time.monotonic() < deadline and parent.poll() is None:
        kids = psutil.Process(parent.pid).children(recursive=True)
        workers = [k for k in kids if "spawn_main" in " ".join(k.cmdline())]
        if len(workers) >= 2:
            break
        time.sleep(0.1)
    assert parent.poll() is None and len(kids) >= 3, "the pool did not start"  # two workers and the tracker
    time.sleep(0.5)
    parent.send_signal(signal.SIGKILL)
    parent.wait()

    def alive(p):
        try:
            return p.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(alive(k) for k in kids):
        time.sleep(0.1)
    survivors = [(k.pid, k.cmdline()[-3:]) for k in kids if alive(k)]
    for k in kids:  # never leave them behind, even when the test fails
        if alive(k):
            k.kill()
    assert survivors == []


# ------------------------------------------------------------ item 9: cores and streaming
def _worker_pid(_):
    time.sleep(0.3)
    return os.getpid()


def test_workers_beyond_the_cores_are_capped_with_a_warning(caplog):
    cores = executor.default_workers()
    with caplog.at_level("WARNING", logger="mss_casadi.campaign.executor"):
        pids = set(executor.execute(range(4 * cores + 2), workers=1000, run=_worker_pid))
    assert 1 <= len(pids) <= cores and os.getpid() not in pids
    assert caplog.text.count(f"workers = 1000 is more than the {cores} cores") == 1
    assert executor.pool_size(1000) == cores and executor.pool_size(cores) == cores


def _exit_once(x):
    marker = os.environ["MSS_TEST_EXIT_MARKER"] + f".{x}"
    if x == 3 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)  # a worker dies mid-task: the pool breaks, the tasks in flight rerun in a new one
    return x * x


def test_a_pool_whose_worker_dies_reruns_the_lost_tasks(tmp_path, monkeypatch):
    monkeypatch.setenv("MSS_TEST_EXIT_MARKER", str(tmp_path / "died"))  # the spawned workers inherit it
    got = sorted(executor.execute(iter(range(8)), workers=2, run=_exit_once))
    assert got == [x * x for x in range(8)] and (tmp_path / "died.3").exists()


def test_tasks_are_taken_from_a_generator_as_the_pool_has_room():
    taken = []

    def tasks():
        for i in range(40):
            taken.append(i)
            yield i

    stream = executor.execute(tasks(), workers=2, run=abs)
    first = next(stream)
    assert first in range(40) and len(taken) <= 2 * 2 + 2  # not the whole generator
    assert sorted([first, *stream]) == list(range(40))


def test_a_campaign_of_a_million_states_starts_at_once(tmp_path):
    """The largest campaign the command takes (MAX_STATES = 10^6 states) starts storing runs at once (lazy sample)."""
    store = tmp_path / "huge.sqlite"
    argv = [
        "montecarlo",
        "--n",
        "1000000",
        "--laws",
        "ogl",
        "--cases",
        "zero",
        "--workers",
        "0",
        "--chunk",
        "4",
        "--store",
        str(store),
        "--out",
        str(tmp_path),
        "--no-figures",
    ]
    code = f"import sys; from mss_casadi.cli import main; sys.exit(main({argv!r}))"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    stored, deadline = 0, time.monotonic() + 90
    try:
        while time.monotonic() < deadline and proc.poll() is None and stored < 8:
            time.sleep(0.2)
            try:  # read only: a plain connect would create an empty file before the campaign does
                with sqlite3.connect(f"{store.as_uri()}?mode=ro", uri=True, timeout=1) as db:
                    stored = db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            except sqlite3.Error:
                stored = 0
    finally:
        proc.kill()
        err = proc.communicate(timeout=60)[1].decode()
    assert stored >= 8, f"no runs stored in 90 s: {err[-500:]}"
    assert "/1000000" in err  # the progress bar, with the campaign's total


def test_rejected_draws_are_handed_over_in_chunks_as_they_are_drawn(monkeypatch):
    monkeypatch.setattr(sampling, "REJECTION_CHUNK", 2)
    handed = []
    sample = sampling.LazySample(CampaignConfig(n=2000, seed=0), handed.append)
    it = iter(sample)
    for _ in range(1100):  # draws 610 and 1085 are rejected before state 1100
        next(it)
    assert [len(h) for h in handed] == [2]  # 263 and 610 handed over; 1085 waits for a second
    assert [r.draw for r in handed[0]] == [263, 610]
    list(it)
    assert [r.draw for h in handed for r in h] == [r.draw for r in sample.rejected] and len(sample.states) == 2000


# ------------------------------------------------------------ item 10: a bad scheduler address
@pytest.mark.parametrize("address", ["notaurl", "tcp://127.0.0.1:9"])
def test_a_bad_scheduler_address_is_one_clean_line(tmp_path, address):
    pytest.importorskip("distributed")
    argv = [
        "montecarlo",
        "--n",
        "2",
        "--laws",
        "ogl",
        "--cases",
        "zero",
        "--scheduler",
        address,
        "--store",
        str(tmp_path / "s.sqlite"),
        "--out",
        str(tmp_path),
        "--no-figures",
        "--no-progress",
    ]
    code = f"import sys; from mss_casadi.cli import main; sys.exit(main({argv!r}))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "cannot reach the Dask scheduler" in proc.stderr, proc.stderr


# ------------------------------------------------------------ issue 16, item 5: the step under the lander
def test_state_263_of_seed_0_cannot_stop_above_its_plateau_and_is_redrawn():
    states, rejected = sample_initial_states(CampaignConfig(n=300, seed=0))
    (rej,) = [r for r in rejected if r.draw == 263]
    assert rej.reason == "cannot_brake"
    # independently: over the 1000 m plateau (|x| >= 1000 m), full thrust cannot stop the fall above it
    cfg = Config()
    b = cfg.vehicle.t_max / cfg.vehicle.m0 - cfg.planet.g
    (x, y, z), vz = rej.r0, rej.v0[2]
    assert max(abs(x), abs(y)) >= cfg.terrain.widths[-1] and z > cfg.terrain.heights[-1]
    assert vz * vz - 2 * b * (z - cfg.terrain.heights[-1]) >= 0 and vz * vz - 2 * b * z < 0  # v1 kept it
    assert states[262].draw == 262 and states[263].draw == 264 and len(states) == 300


def test_the_braking_rule_uses_the_step_under_the_lander():
    fall = (0.0, 0.0, -109.4)
    assert sampling.rejection_reasons(
        Config(), np.array([[1394.4, -699.2, 1452.1, *fall], [0.0, 0.0, 1452.1, *fall], [800.0, 0.0, 1452.1, *fall]])
    ) == ["cannot_brake", "", ""]
