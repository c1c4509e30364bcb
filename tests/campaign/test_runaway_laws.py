"""A law that never returns, in a campaign (issue 26, item 7): a per-run time limit, a word on the first Ctrl-C,
a word when a Dask cluster has no workers left.

The campaigns run as real processes (``python -c 'main(...)'``), so that a missing limit is a test that times
out instead of a suite that hangs. The law files are written to ``tmp_path`` by each test.
"""

from __future__ import annotations

import os
import select
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from mss_casadi.campaign.executor import FIRST_CTRL_C

#: A controller that hovers, then from t = 20 s never returns (writes ``STARTED`` beside itself first).
LOOP = """
import pathlib
import time


class Stuck:
    rate_hz = 10.0

    def __init__(self, cfg):
        self.g = cfg.planet.g

    def __call__(self, t, r, v, m):
        if t >= 20:
            (pathlib.Path(__file__).parent / "STARTED").touch()
            while True:
                time.sleep(0.05)
        return [0.0, 0.0, self.g]


def stuck(cfg):
    return Stuck(cfg)
"""


def _argv(tmp_path, *extra: str, n: int = 1) -> list[str]:
    law = tmp_path / "stuck.py"
    law.write_text(LOOP)
    return [
        "montecarlo",
        "--n",
        str(n),
        "--cases",
        "zero",
        "--laws",
        f"{law}:stuck",
        "--integrator",
        "cvodes",
        "--store",
        str(tmp_path / "s.sqlite"),
        "--out",
        str(tmp_path),
        "--no-figures",
        "--no-progress",
        *extra,
    ]


def _start(argv: list[str]) -> subprocess.Popen:
    code = f"import sys; from mss_casadi.cli import main; sys.exit(main({argv!r}))"
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _rows(tmp_path) -> list[tuple]:
    with sqlite3.connect(tmp_path / "s.sqlite") as db:
        return db.execute("SELECT status, reason FROM runs").fetchall()


@pytest.mark.parametrize("workers, n", [("0", 1), ("2", 2)], ids=["in-process", "pool"])
def test_a_run_that_never_returns_fails_at_its_time_limit(tmp_path, workers, n):
    proc = _start(_argv(tmp_path, "--workers", workers, "--chunk", "1", "--run-time-limit", "3", n=n))
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    rows = _rows(tmp_path)
    assert len(rows) == n
    for status, reason in rows:
        assert status == "failed" and "did not finish within its time limit of 3 s" in reason, reason
        assert "--run-time-limit" in reason


def test_the_first_ctrl_c_says_it_finishes_the_runs_in_flight(tmp_path):
    proc = _start(_argv(tmp_path, "--workers", "0", "--run-time-limit", "6"))
    try:
        deadline = time.monotonic() + 90
        while not (tmp_path / "STARTED").exists():  # the run is in its endless loop
            assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)  # the run in flight ends at its time limit
    finally:
        proc.kill()
    assert FIRST_CTRL_C in err, err
    assert proc.returncode == 130
    ((status, reason),) = _rows(tmp_path)  # the run in flight was finished and stored
    assert status == "failed" and "time limit" in reason


def test_a_dask_cluster_with_no_workers_left_is_said(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=None) as cl:
        proc = _start(_argv(tmp_path, "--scheduler", cl.scheduler_address))
        try:
            err, deadline = "", time.monotonic() + 90
            while "no workers left" not in err and time.monotonic() < deadline and proc.poll() is None:
                ready, _, _ = select.select([proc.stderr], [], [], 1.0)
                if ready:
                    err += os.read(proc.stderr.fileno(), 65536).decode()
        finally:
            proc.kill()
            proc.communicate()
    assert f"the Dask cluster at {cl.scheduler_address} has no workers left" in err, err
    assert "start one (dask worker" in err


@pytest.mark.slow
def test_on_dask_a_run_that_never_returns_fails_at_its_time_limit(tmp_path):
    """Dask runs tasks in worker threads: the limit is an asynchronous exception there, not SIGALRM."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        proc = _start(_argv(tmp_path, "--scheduler", cl.scheduler_address, "--run-time-limit", "3"))
        try:
            out, err = proc.communicate(timeout=180)
        finally:
            proc.kill()
    assert proc.returncode == 0, err
    ((status, reason),) = _rows(tmp_path)
    assert status == "failed" and "did not finish within its time limit of 3 s" in reason, reason
