"""Bad input over every command: exit status 2, one line on stderr, no traceback, the value and the fix named.

Each row is (command line, a fragment naming the bad value, a fragment of the fix). The rows run
in-process through :func:`mss_casadi.cli.main` from a scratch folder holding the damaged files; a
few run again as real processes (``python -m mss_casadi.cli``), where a traceback would show.
Options that a mistake could turn into a long run (a campaign) carry ``--n 1 --laws ogl --cases
zero --workers 0 --no-figures``, so that a case that wrongly passes fails fast instead of hanging.
"""

from __future__ import annotations

import sqlite3
import subprocess
import sys

import pytest

from mss_casadi.analyses.gap import ReferenceCache
from mss_casadi.campaign.rows import ROW_KEYS, RunRow
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.campaign.store import RunStore
from mss_casadi.cli import main

#: Small campaign options: a case that wrongly starts a campaign finishes quickly (and then fails its test).
SMALL = ["--n", "1", "--laws", "ogl", "--cases", "zero", "--workers", "0", "--no-figures", "--no-progress"]
#: The same for gap (no --cases) and sweep (its own laws: --quick --n 1).
GAP_SMALL = ["--n", "1", "--laws", "ogl", "--workers", "0", "--no-figures", "--no-progress"]
SWEEP_SMALL = ["--quick", "--n", "1", "--workers", "0", "--no-figures", "--no-progress"]

# (id, argv, the value named, the fix named)
CASES = [
    # --- simulate: values, files, options
    ("simulate-law", ["simulate", "--law", "pd"], "'pd'", "choose one of"),
    ("simulate-seed-negative", ["simulate", "--seed", "-1"], "--seed -1", "e.g. --seed 0"),
    ("simulate-seed-text", ["simulate", "--seed", "abc"], "'abc' is not an integer", "give a non-negative integer"),
    ("simulate-m0-negative", ["simulate", "--m0", "-5"], "vehicle.m0 = -5", "give a positive value"),
    ("simulate-m0-inf", ["simulate", "--m0", "inf"], "vehicle.m0 = inf", "give a finite"),
    ("simulate-below-ground", ["simulate", "--r0", "0", "0", "-1"], "[0.0, 0.0, -1.0]", "give r0[2] above it"),
    ("simulate-inside-terrain", ["simulate", "--r0", "1500", "0", "800"], "[1500.0, 0.0, 800.0]", "start above"),
    ("simulate-v0-nan", ["simulate", "--v0", "nan", "0", "0"], "v0[0] = nan", "give a finite"),
    ("simulate-r0-two-values", ["simulate", "--r0", "1", "2"], "--r0", "see 'mss-casadi simulate --help'"),
    ("simulate-unknown-option", ["simulate", "--bogus"], "--bogus", "see 'mss-casadi --help'"),
    ("simulate-config-missing", ["simulate", "--config", "no/such.toml"], "'no/such.toml'", "check the path"),
    ("simulate-config-binary", ["simulate", "--config", "binary.toml"], "'binary.toml'", "give a TOML text file"),
    ("simulate-config-folder", ["simulate", "--config", "folder"], "'folder'", "check the path"),
    ("simulate-config-unknown-key", ["simulate", "--config", "unknown_key.toml"], "['k3']", "allowed keys"),
    ("simulate-config-bad-toml", ["simulate", "--config", "broken.toml"], "'broken.toml'", "not valid TOML"),
    ("unknown-command", ["frobnicate"], "'frobnicate'", "choose from"),
    # --- nominal, compare
    ("nominal-out-is-a-file", ["nominal", "--out", "a_file"], "'a_file'", "choose another --out"),
    ("nominal-seed", ["nominal", "--seed", "-2"], "--seed -2", "e.g. --seed 0"),
    ("compare-osg-phi", ["compare", "--osg-phi", "-1"], "aug_osg.phi = -1", "give zero or a positive value"),
    ("compare-osg-eps", ["compare", "--osg-eps", "0"], "aug_osg.eps = 0", "give a positive value"),
    ("compare-out-is-a-file", ["compare", "--out", "a_file"], "'a_file'", "choose another --out"),
    # --- montecarlo: counts, names, files, stores
    ("montecarlo-n-zero", ["montecarlo", "--n", "0"], "--n 0 must be an integer in [1, 1000000]", "e.g. --n 300"),
    ("montecarlo-n-negative", ["montecarlo", "--n", "-3"], "--n -3", "e.g. --n 300"),
    ("montecarlo-workers-negative", ["montecarlo", "--workers", "-1"], "--workers -1", "0 runs in this process"),
    (
        "montecarlo-run-time-limit-zero",
        ["montecarlo", *SMALL, "--run-time-limit", "0"],
        "--run-time-limit 0.0 must be a number > 0",
        "e.g. --run-time-limit 300",
    ),
    ("montecarlo-seed-negative", ["montecarlo", "--seed", "-1"], "--seed -1", "e.g. --seed 0"),
    ("montecarlo-chunk-zero", ["montecarlo", "--chunk", "0"], "--chunk 0", "e.g. --chunk 32"),
    (
        "montecarlo-steps-per-period-zero",
        ["montecarlo", "--steps-per-period", "0"],
        "--steps-per-period 0",
        "e.g. --steps-per-period 20",
    ),
    ("montecarlo-law", ["montecarlo", "--laws", "pd"], "'pd'", "choose from"),
    ("montecarlo-case", ["montecarlo", "--cases", "windy"], "'windy'", "choose from"),
    ("montecarlo-dispersion", ["montecarlo", "--dispersion", "range"], "'range'", "choose from"),
    ("montecarlo-integrator", ["montecarlo", "--integrator", "rk45"], "'rk45'", "choose from"),
    ("montecarlo-config-binary", ["montecarlo", "--config", "binary.toml"], "'binary.toml'", "give a TOML text file"),
    ("montecarlo-out-is-a-file", ["montecarlo", *SMALL, "--out", "a_file"], "'a_file'", "choose another --out"),
    ("montecarlo-store-random-bytes", ["montecarlo", *SMALL, "--store", "random.bin"], "random.bin", "--store"),
    (
        "montecarlo-store-foreign-sqlite",
        ["montecarlo", *SMALL, "--store", "foreign.sqlite"],
        "foreign.sqlite",
        "--store",
    ),
    ("montecarlo-store-empty-file", ["montecarlo", *SMALL, "--store", "empty.sqlite"], "empty.sqlite", "--store"),
    ("montecarlo-store-folder", ["montecarlo", *SMALL, "--store", "folder"], "'folder'", "--store"),
    (
        "montecarlo-store-bogus-status",
        ["montecarlo", *SMALL, "--store", "bogus_status.sqlite"],
        "1 in column status (must be an outcome: landed",
        "DELETE FROM runs WHERE",
    ),
    (
        "montecarlo-store-controller-not-json",
        ["montecarlo", *SMALL, "--store", "controller_not_json.sqlite"],
        "1 in column controller_stats (must be a JSON object or NULL); the first in the row law 'ogl'",
        "DELETE FROM runs WHERE",
    ),
    (
        "montecarlo-store-edited-identity",
        ["montecarlo", *SMALL, "--store", "edited_identity.sqlite"],
        "no longer hashes to that id: it was edited",
        "undo the edit",
    ),
    # --- lcvx
    ("lcvx-tf-zero", ["lcvx", "--tf", "0"], "'0'", "--tf free"),
    ("lcvx-tf-text", ["lcvx", "--tf", "soon"], "'soon'", "--tf free"),
    ("lcvx-n-one", ["lcvx", "--n", "1"], "--n 1 must be an integer in [2, 1000]", "e.g. --n 100"),
    ("lcvx-solver", ["lcvx", "--solver", "NOPE"], "'NOPE'", "choose one of"),
    ("lcvx-glide-slope", ["lcvx", "--glide-slope", "95"], "glide_slope_deg = 95.0", "e.g. 4"),
    ("lcvx-terrain", ["lcvx", "--terrain", "rough"], "'rough'", "choose from"),
    ("lcvx-ap07-dry-mass", ["lcvx", "--case", "ap07", "--m0", "1000"], "1000", "must exceed the AP07 dry mass"),
    ("lcvx-config-binary", ["lcvx", "--config", "binary.toml"], "'binary.toml'", "give a TOML text file"),
    # the configuration of every campaign command is checked where it is built (cli.common.config_from_args)
    ("montecarlo-config-delta", ["montecarlo", *SMALL, "--config", "delta.toml"], "barrier.delta = 0.001", "omit it"),
    ("montecarlo-config-below-ground", ["montecarlo", *SMALL, "--config", "low.toml"], "[0.0, 0.0, 0.0]", "above it"),
    ("montecarlo-thrust-min", ["montecarlo", *SMALL, "--thrust-min", "-5"], "thrust_min_n = -5", "give zero"),
    # --- gap
    ("gap-config-delta", ["gap", *GAP_SMALL, "--config", "delta.toml"], "barrier.delta = 0.001", "omit it"),
    ("gap-pointing-max", ["gap", *GAP_SMALL, "--pointing-max", "200"], "pointing_max_deg = 200", "e.g. 90"),
    ("gap-n-zero", ["gap", "--n", "0"], "--n 0", "e.g. --n 300"),
    ("gap-nodes-one", ["gap", "--nodes", "1"], "--nodes 1", "e.g. --nodes 100"),
    ("gap-workers-negative", ["gap", "--workers", "-1"], "--workers -1", "0 runs in this process"),
    ("gap-solver", ["gap", "--solver", "NOPE"], "'NOPE'", "choose one of"),
    (
        "gap-store-random-bytes",
        ["gap", "--n", "1", "--workers", "0", "--no-figures", "--store", "random.bin"],
        "random.bin",
        "--store",
    ),
    (
        "gap-store-reference-not-json",
        ["gap", *GAP_SMALL, "--store", "refs_damaged.sqlite"],
        "in the row of key 'k1', is not JSON",
        "DELETE FROM gap_references WHERE key IN ('k1')",
    ),
    # --- checks
    ("checks-samples", ["checks", "--samples", "5"], "--samples 5", "e.g. --samples 2000"),
    ("checks-states", ["checks", "--states", "-1"], "--states -1", "e.g. --states 6"),
    ("checks-seed", ["checks", "--seed", "-1"], "--seed -1", "e.g. --seed 6"),
    ("checks-p1", ["checks", "--p1", "0.5"], "--p1 0.5", "e.g. --p1 2"),
    ("checks-theta", ["checks", "--theta", "2"], "--theta 2", "e.g. --theta 0.5"),
    ("checks-only", ["checks", "--only", "nosuch"], "'nosuch'", "choose from"),
    # --- realism, sweep
    ("realism-config-delta", ["realism", *SMALL, "--config", "delta.toml"], "barrier.delta = 0.001", "omit it"),
    ("sweep-config-below-ground", ["sweep", *SWEEP_SMALL, "--config", "low.toml"], "[0.0, 0.0, 0.0]", "above"),
    ("sweep-k1-text", ["sweep", "--k1", "abc"], "'abc'", "e.g. --k1"),
    ("sweep-k1-negative", ["sweep", "--k1", "-1"], "mss.k1 = -1", "e.g. mss.k1"),
    ("sweep-Lambda", ["sweep", "--Lambda", "1"], "mss.Lambda = 1", "e.g. mss.Lambda"),
    ("sweep-n-zero", ["sweep", "--n", "0"], "--n 0", "e.g. --n 30"),
    ("sweep-law", ["sweep", "--laws", "ogl"], "'ogl'", "choose from"),
    (
        "sweep-grid-and-quick",
        ["sweep", "--quick", "--grid", "unknown_key.toml"],
        "--grid and --quick",
        "give one of them",
    ),
    ("sweep-grid-binary", ["sweep", "--grid", "binary.toml"], "'binary.toml'", "give a TOML text file"),
    (
        "sweep-store-random-bytes",
        ["sweep", "--quick", "--n", "1", "--workers", "0", "--no-figures", "--store", "random.bin"],
        "random.bin",
        "--store",
    ),
    # --- reproduce
    ("reproduce-step", ["reproduce", "--steps", "everything"], "'everything'", "choose from"),
    ("reproduce-workers-negative", ["reproduce", "--workers", "-1"], "--workers -1", "0 runs in this process"),
    ("reproduce-seed-negative", ["reproduce", "--seed", "-1"], "--seed -1", "e.g. --seed 0"),
    ("reproduce-out-is-a-file", ["reproduce", "--out", "a_file"], "'a_file'", "choose another --out"),
    ("reproduce-config-binary", ["reproduce", "--config", "binary.toml"], "'binary.toml'", "give a TOML text file"),
    # --- issue 26, inputs that run away: guidance rates, sizes, a thrust floor above the weight
    ("simulate-guidance-rate-huge", ["simulate", "--guidance-rate", "1e9"], "1e+09 Hz", "give a rate in that range"),
    ("simulate-guidance-rate-fast", ["simulate", "--guidance-rate", "1000"], "1000 Hz", "[0.5, 100] Hz"),
    ("simulate-guidance-rate-slow", ["simulate", "--guidance-rate", "0.001"], "0.001 Hz", "[0.5, 100] Hz"),
    ("montecarlo-guidance-rate", ["montecarlo", *SMALL, "--guidance-rate", "1e7"], "1e+07 Hz", "e.g. 50"),
    ("realism-config-guidance-rate", ["realism", *SMALL, "--config", "rate.toml"], "1000 Hz", "e.g. 50"),
    ("montecarlo-config-guidance-rate", ["montecarlo", *SMALL, "--config", "rate.toml"], "1000 Hz", "e.g. 50"),
    ("montecarlo-n-huge", ["montecarlo", "--n", "1000000000000"], "--n 1000000000000", "[1, 1000000]"),
    ("gap-n-huge", ["gap", "--n", "1000000000000"], "--n 1000000000000", "[1, 1000000]"),
    ("realism-n-huge", ["realism", "--n", "1000000000000"], "--n 1000000000000", "[1, 1000000]"),
    ("sweep-n-huge", ["sweep", "--n", "1000000000000"], "--n 1000000000000", "[1, 1000000]"),
    ("sweep-n-exponent", ["sweep", "--n", "1e12"], "'1e12'", "give an integer in [1, 1000000]"),
    ("lcvx-n-huge", ["lcvx", "--n", "100000000"], "--n 100000000", "[2, 1000]"),
    ("gap-nodes-huge", ["gap", "--nodes", "100000000"], "--nodes 100000000", "[2, 1000]"),
    ("checks-samples-huge", ["checks", "--samples", "1000000000000"], "--samples 1000000000000", "[10, 1000000]"),
    ("checks-states-huge", ["checks", "--states", "1000000"], "--states 1000000", "[0, 1000]"),
    ("realism-chatter-states-huge", ["realism", "--chatter-states", "1000000"], "1000000", "[0, 1000]"),
    ("simulate-thrust-min-above-weight", ["simulate", "--thrust-min", "30999"], "thrust_min_n = 30999", "[0, 7070.2)"),
    ("simulate-thrust-min-20000", ["simulate", "--thrust-min", "20000"], "thrust_min_n = 20000", "--thrust-min"),
    ("simulate-thrust-min-9300", ["simulate", "--thrust-min", "9300"], "m0 g = 1905 kg x 3.7114", "[0, 7070.2)"),
    ("montecarlo-config-thrust-min", ["montecarlo", *SMALL, "--config", "floor.toml"], "29000", "[0, 7070.2)"),
    # --- the terrain study (issue 23, section 3)
    ("terrain-reliefs-text", ["terrain", "--reliefs", "abc"], "'abc' is not a number", "e.g. --reliefs 50 200"),
    ("terrain-reliefs-high", ["terrain", "--reliefs", "2000"], "reliefs_m = 2000.0", "[0, 1000] m"),
    ("terrain-maps-huge", ["terrain", "--maps", "1000"], "--maps 1000", "[0, 100]"),
    ("terrain-crater-density", ["terrain", "--crater-density", "20"], "crater_density = 20", "[0, 10]"),
    ("terrain-no-map", ["terrain", "--maps", "0", "--no-dem"], "has no map", "or the real DEM"),
    ("terrain-n-zero", ["terrain", "--n", "0"], "--n 0", "[1, 1000000]"),
    ("terrain-law", ["terrain", "--laws", "pd", "--no-dem", "--maps", "1", "--n", "1"], "'pd'", "FILE.py:NAME"),
    # --- the t_f rules and the site check (issue 23's commands)
    ("gap-tf-quartic", ["gap", "--tf", "quartic", *GAP_SMALL], "not quartic", "--tf auto"),
    ("site-no-map", ["site", "--no-figures"], "terrain.map is not set", "--terrain"),
    ("site-map-missing", ["site", "--terrain", "nonexist.tif"], "nonexist.tif", "give the path of an existing"),
    ("site-off-map", ["site", "--terrain", "synthetic:0", "--site", "1e6", "0"], "(1000000.0, 0.0)", "choose a site"),
    ("site-radius-negative", ["site", "--terrain", "synthetic:0", "--radius", "-5"], "--radius -5.0", "(0, 100000)"),
    ("site-slope-max-95", ["site", "--terrain", "synthetic:0", "--slope-max", "95"], "--slope-max 95.0", "(0, 90)"),
    ("site-lander-zero", ["site", "--terrain", "synthetic:0", "--lander-diameter", "0"], "0.0", "(0, 1000)"),
]

#: Cases run again as real processes: a parser error, a value, a file, a store and a TOML error.
SUBPROCESS_CASES = [
    "simulate-seed-text",
    "montecarlo-n-zero",
    "simulate-config-binary",
    "sweep-store-random-bytes",
    "simulate-config-unknown-key",
    "lcvx-tf-text",
    "montecarlo-config-delta",
    "simulate-thrust-min-above-weight",
]


def _case_id(case) -> str:
    return case.values[0] if hasattr(case, "values") else case[0]  # a pytest.param (e.g. an xfail) or a tuple


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """A scratch working folder holding the damaged inputs the cases name."""
    (tmp_path / "binary.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    (tmp_path / "unknown_key.toml").write_text("[mss]\nk3 = 1.0\n")
    (tmp_path / "broken.toml").write_text("[scenario\nseed = 1\n")
    (tmp_path / "delta.toml").write_text("[barrier]\ndelta = 0.001\n")  # not above d* (eq. d_crit)
    (tmp_path / "low.toml").write_text("[scenario]\nr0 = [0.0, 0.0, 0.0]\n")  # at the touchdown altitude
    (tmp_path / "rate.toml").write_text("[guidance]\nrate_hz = 1000\n")  # outside [0.5, 100] Hz
    (tmp_path / "floor.toml").write_text("[vehicle]\nthrust_min_n = 29000\n")  # above m0 g = 7070 N
    (tmp_path / "random.bin").write_bytes(bytes(range(256)) * 3)
    (tmp_path / "empty.sqlite").write_bytes(b"")
    (tmp_path / "a_file").write_text("not a folder\n")
    (tmp_path / "folder").mkdir()
    with sqlite3.connect(tmp_path / "foreign.sqlite") as db:
        db.execute("CREATE TABLE invoices (id INTEGER, amount REAL)")
        db.execute("INSERT INTO invoices VALUES (1, 9.5)")
    db.close()
    _damaged_stores(tmp_path)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _damaged_stores(folder) -> None:
    """Stores of the default campaign (the commands' with SMALL) and a reference cache, each with one damage."""
    for name, damage in (
        ("bogus_status.sqlite", "UPDATE runs SET status = 'bogus'"),
        ("controller_not_json.sqlite", "UPDATE runs SET controller_stats = '{oops'"),
        ("edited_identity.sqlite", "UPDATE meta SET value = json_set(value, '$.seed', 7) WHERE key = 'identity'"),
    ):
        ccfg = CampaignConfig()
        row = {k: (float("nan") if k.endswith(("_m", "_kg", "_s", "_n", "_deg")) else None) for k in ROW_KEYS}
        row |= {"campaign_id": ccfg.campaign_id, "law": "ogl", "case": "zero", "idx": 0, "seed": 1, "status": "landed"}
        row |= {"reason": "", "r0": [0.0, 0.0, 2400.0], "v0": [0.0, 0.0, -80.0], "terrain_violated": False}
        row |= {"final_position_m": [0.0, 0.0, 0.05], "final_velocity_mps": [0.0, 0.0, -1.0]}
        with RunStore(folder / name, ccfg) as st:
            st.add_rows([RunRow.from_dict(row)])
        with sqlite3.connect(folder / name) as db:
            db.execute(damage)
        db.close()
    cache = ReferenceCache(folder / "refs_damaged.sqlite")
    cache.table.put([("k1", "[0,0,0]", "[0,0,0]", 1905.0, "{not json")])
    cache.close()


def _check(code: int, err: str, value: str, fix: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    assert lines[0].startswith("mss-casadi") and ": error: " in lines[0], err
    assert value in lines[0] and fix in lines[0], lines[0]


def test_there_are_enough_distinct_cases():
    ids = [_case_id(c) for c in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 40
    commands = {(c.values[1] if hasattr(c, "values") else c[1])[0] for c in CASES}
    assert commands >= {"simulate", "nominal", "compare", "montecarlo", "lcvx", "gap", "checks", "sweep", "reproduce"}


@pytest.mark.parametrize("name, argv, value, fix", CASES, ids=[_case_id(c) for c in CASES])
def test_bad_input_in_process(scratch, capsys, name, argv, value, fix):
    try:
        code = main(argv)
    except SystemExit as exc:  # the parser's own errors exit as argparse does
        code = exc.code
    cap = capsys.readouterr()
    _check(code, cap.err, value, fix)


@pytest.mark.parametrize("name", SUBPROCESS_CASES)
def test_bad_input_in_a_real_process(scratch, name):
    (_, argv, value, fix) = next(c for c in CASES if not hasattr(c, "values") and c[0] == name)
    proc = subprocess.run(
        [sys.executable, "-m", "mss_casadi.cli", *argv], capture_output=True, text=True, timeout=120, cwd=scratch
    )
    _check(proc.returncode, proc.stderr, value, fix)
    assert proc.stdout == ""
