"""Law code that misbehaves (issue 26, items 4-6): the harness reports it honestly.

A law that prints (at import, when built, in flight) leaves stdout to the program's output; a ``[laws]``
entry is loaded only when a command uses it; ``sys.exit``, ``SystemExit`` and ``KeyboardInterrupt`` raised
by a law are errors of the law (a Ctrl-C stays the user's); a law that returns NaN mid-flight gives its
reason without CVODES's own messages on stderr. The law files are written to ``tmp_path`` by each test.
"""

from __future__ import annotations

import json
import signal

import pytest

from mss_casadi.campaign.campaigns import run_campaign
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.cli import main
from mss_casadi.laws import userlaws
from mss_casadi.laws.registry import law_names, scoped_registry
from mss_casadi.laws.usercode import LawExit, law_code
from mss_casadi.model.config import load_config
from mss_casadi.status import FAILED

#: eq. (classical_acc) as a law, with a controller around it that may print or raise in flight.
LAW = """
import sys
import casadi as ca

if "quiet" not in __name__:
    print("LAWPRINT at import")


def _zz(cfg):
    t, m, r, v = ca.SX.sym("t"), ca.SX.sym("m"), ca.SX.sym("r", 3), ca.SX.sym("v", 3)
    g = ca.DM(cfg.planet.gravity)
    t_go = ca.fmax(cfg.scenario.t_f - t, cfg.simulation.t_go_min)
    a = 6 / t_go**2 * (-(r + v * t_go + 0.5 * g * t_go**2)) - 2 / t_go * (-(v + g * t_go))
    return ca.Function("zz", [t, r, v, m], [a])


def zz(cfg):
    print("LAWPRINT at build")
    return _zz(cfg)


def nan_at_20(cfg):  # prints nothing
    t, m, r, v = ca.SX.sym("t"), ca.SX.sym("m"), ca.SX.sym("r", 3), ca.SX.sym("v", 3)
    return ca.Function("f", [t, r, v, m], [ca.if_else(t > 20, ca.DM.nan(3), _zz(cfg).call([t, r, v, m])[0])])


class Ctrl:
    rate_hz = 10.0
    action = None

    def __init__(self, cfg):
        self.f = zz(cfg)

    def __call__(self, t, r, v, m):
        print("LAWPRINT in flight")
        if t >= 20 and self.action is not None:
            raise self.action
        return [float(x) for x in self.f(t, r, v, m).full().ravel()]


def printing(cfg):
    return Ctrl(cfg)


def exits(cfg):
    c = Ctrl(cfg)
    c.action = SystemExit(0)
    return c


def interrupts(cfg):
    c = Ctrl(cfg)
    c.action = KeyboardInterrupt()
    return c
"""


@pytest.fixture(autouse=True)
def registry():
    """Each test starts from and leaves the registry (and the [laws] entries noted) as it found them."""
    loaded, table = dict(userlaws._LOADED), dict(userlaws._TABLE)
    with scoped_registry():
        yield
    for saved, now in ((loaded, userlaws._LOADED), (table, userlaws._TABLE)):
        now.clear()
        now.update(saved)


@pytest.fixture
def law_file(tmp_path):
    path = tmp_path / "misbehaving.py"
    path.write_text(LAW)
    return path


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip() and "LAWPRINT" not in ln]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# ------------------------------------------------------------ item 4: prints
def test_a_law_that_prints_at_import_build_and_in_flight_leaves_stdout_to_the_json(law_file, capfd):
    assert main(["simulate", "--law", f"{law_file}:printing", "--json"]) == 0
    out, err = capfd.readouterr()
    assert json.loads(out)["law"] == "printing"  # stdout is the JSON alone
    for when in ("at import", "at build", "in flight"):
        assert f"LAWPRINT {when}" in err


def test_pool_workers_print_to_stderr(law_file, tmp_path, capfd):
    argv = ["montecarlo", "--n", "2", "--cases", "zero", "--laws", f"{law_file}:printing", "--integrator", "cvodes"]
    argv += ["--workers", "2", "--chunk", "1", "--store", str(tmp_path / "s.sqlite"), "--out", str(tmp_path)]
    assert main([*argv, "--no-figures", "--no-progress", "--json"]) == 0
    out, err = capfd.readouterr()
    assert json.loads(out)["runs"]  # the workers' prints are not in it
    assert "LAWPRINT in flight" in err


def test_a_laws_table_entry_is_loaded_only_when_a_command_uses_it(law_file, tmp_path, capfd):
    (tmp_path / "cfg.toml").write_text(
        f'[laws]\nloud = "{law_file.name}:printing"\nmissing = "no_such_file.py:law"\n\n[scenario]\nseed = 0\n'
    )
    load_config(tmp_path / "cfg.toml")  # no code of the table runs, a missing file of an unused law is no error
    assert "loud" not in law_names() and "missing" not in law_names()
    assert "LAWPRINT" not in capfd.readouterr().err
    assert userlaws.resolve_law("loud") == "loud"  # a command names it: loaded now, relative to the TOML file
    assert "LAWPRINT at build" in capfd.readouterr().err


# ------------------------------------------------------------ item 5: SystemExit, KeyboardInterrupt
def test_sys_exit_at_import_is_a_one_line_error(tmp_path, capfd):
    (tmp_path / "bye.py").write_text("import sys\nsys.exit(3)\n\n\ndef law(cfg):\n    pass\n")
    assert main(["simulate", "--law", f"{tmp_path / 'bye.py'}:law", "--json"]) == 2
    line = _one_error_line(capfd.readouterr().err)
    assert "loading it raised SystemExit: 3" in line and "bye.py" in line, line


@pytest.mark.parametrize("attr, kind", [("exits", "SystemExit"), ("interrupts", "KeyboardInterrupt")])
def test_a_controller_raising_systemexit_or_keyboardinterrupt_is_a_one_line_error(law_file, capfd, attr, kind):
    assert main(["simulate", "--law", f"{law_file}:{attr}", "--json"]) == 2  # not 0 (SystemExit(0)), not 130
    out, err = capfd.readouterr()
    assert out == ""
    line = _one_error_line(err)
    assert f"the controller raised {kind} at t = 20.000 s" in line, line


def test_in_a_campaign_a_controller_raising_systemexit_is_a_failed_run(law_file):
    name = userlaws.load_law(f"{law_file}:exits")
    ccfg = CampaignConfig(n=1, laws=(name,), cases=("zero",), integrator="cvodes")
    (row,) = run_campaign(ccfg, None, workers=0, progress=False).rows
    assert row.status == FAILED and "raised SystemExit at t = 20.000 s" in row.reason


def test_a_ctrl_c_while_law_code_runs_stays_an_interrupt():
    with pytest.raises(LawExit, match="KeyboardInterrupt"), law_code():
        raise KeyboardInterrupt  # the law's own
    with pytest.raises(KeyboardInterrupt), law_code():
        signal.raise_signal(signal.SIGINT)  # the user's (Python's default handler)
    with pytest.raises(LawExit, match="SystemExit: 4"), law_code():
        raise SystemExit(4)


# ------------------------------------------------------------ item 6: CVODES's messages
def test_a_law_returning_nan_mid_flight_gives_the_reason_without_cvodes_messages(tmp_path, capfd):
    (tmp_path / "quiet.py").write_text(LAW)  # imported as a module of the file's name: prints nothing
    assert main(["simulate", "--law", f"{tmp_path / 'quiet.py'}:nan_at_20", "--json"]) == 1
    out, err = capfd.readouterr()
    summary = json.loads(out)
    assert (
        summary["status"] == FAILED and "NaN or inf" in summary["reason"] and "[20.000, 20.100] s" in summary["reason"]
    )
    assert "right-hand side" not in err and "At t =" not in err, err
