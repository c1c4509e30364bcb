"""What a new user meets (issue 26, items 11-13 and 15): readable help, the law forms in the unknown-law error, each
command's own output folder, one campaign store found by its id, a fast ``--help``, exit statuses for scripts."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mss_casadi.cli import COMMANDS, build_parser, main

_REST = re.compile(r"``|:[a-z]+:`")


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_no_rest_markup(command, capsys):
    """Item 13: ``--help`` is plain text: no double backticks, no ``:func:`` roles (the descriptions are reST)."""
    text = _help([command], capsys)
    assert not _REST.findall(text), [ln for ln in text.splitlines() if _REST.search(ln)]
    assert f"mss-casadi {command}" in text


def test_plain_text_of_rest():
    from mss_casadi.cli.common import plain_text

    assert plain_text("``a``, :func:`~mss_casadi.x.y`, :mod:`mss_casadi.z` and :class:`Law <b.Law>`") == (
        "a, y, mss_casadi.z and Law"
    )
    assert plain_text("Example::\n\n    x") == "Example:\n\n    x"


@pytest.mark.parametrize("argv", [["simulate", "--law", "pd"], ["montecarlo", "--laws", "ogl,pd", "--n", "1"]])
def test_unknown_law_names_the_user_law_forms(argv, capsys):
    """Item 13: the unknown-law error names the built-in laws and the two forms of a user law."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'pd'" in err[0]
    assert "FILE.py:NAME" in err[0] and "module:NAME" in err[0] and "mss-otalg" in err[0]


def test_help_builds_without_scipy_or_cvxpy():
    """Item 13: building the parser (``mss-casadi --help``) imports neither scipy (stats, special) nor cvxpy."""
    code = (
        "import sys; from mss_casadi.cli import build_parser; build_parser(); "
        "print(sorted(m for m in ('scipy', 'scipy.stats', 'scipy.special', 'cvxpy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# ------------------------------------------------------------------------------------- item 15: exit statuses
def test_simulate_help_documents_the_exit_statuses(capsys):
    text = " ".join(_help(["simulate"], capsys).split())
    assert "exit status" in text.lower() and "--fail-unless-landed" in text
    for status in ("landed", "terrain", "crashed", "failed"):
        assert status in text


def test_fail_unless_landed(capsys):
    """Item 15: OGL hits the terrain from the nominal state: exit 0, but 1 with --fail-unless-landed; a landing 0."""
    argv = ["simulate", "--law", "ogl", "--no-thrust-error", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "terrain"
    assert main([*argv, "--fail-unless-landed"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "terrain"  # the output is the same
    assert main(["simulate", "--law", "otalg", "--json", "--fail-unless-landed"]) == 0


# ------------------------------------------------------------------------ items 11, 12: folders and the store
class _Written(Exception):
    """Raised by the stand-in ``write`` of a study: carries the folder the command asked it to write into."""


@pytest.mark.parametrize(
    "command, study",
    [
        (["nominal"], "nominal"),
        (["compare"], "compare"),
        (["montecarlo", "--n", "2", "--no-progress"], "montecarlo"),
        (["gap", "--n", "2", "--no-progress"], "gap"),
        (["sweep", "--quick", "--no-progress"], "sweep"),
        (["realism", "--quick", "--no-progress"], "realism"),
    ],
)
def test_each_command_writes_into_its_own_folder(tmp_path, monkeypatch, command, study):
    """Item 11: a follow-up command does not overwrite the quick start's results: results/<command>/ by default."""
    import importlib

    mod = importlib.import_module(f"mss_casadi.studies.{study}")

    def write(result, out, **kw):
        raise _Written(out)

    monkeypatch.setattr(mod, "run", lambda *a, **kw: None)
    monkeypatch.setattr(mod, "write", write)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(_Written) as exc:
        main(command)
    assert Path(exc.value.args[0]) == Path("results") / command[0]
    assert (tmp_path / "results" / command[0]).is_dir()


def test_out_help_names_the_command_folder(capsys):
    assert "results/montecarlo/" in " ".join(_help(["montecarlo"], capsys).split())


def test_reproduce_writes_into_results_reproduce(tmp_path, monkeypatch):
    """Item 11: ``reproduce`` into results/reproduce/, its campaign store where ``montecarlo`` looks (item 12)."""
    import mss_casadi.studies.reproduce as rep

    seen = {}

    def fake(cfg, out, **kw):
        seen.update(out=Path(out), **kw)
        return {"steps": {s.name: {"wall_time_s": 0.0, "files": []} for s in rep.STEPS}}

    monkeypatch.setattr(rep, "reproduce", fake)
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--quick"]) == 0
    assert seen["out"] == Path("results") / "reproduce" and Path(seen["store_dir"]) == Path("results")
    seen.clear()
    assert main(["reproduce", "--quick", "--out", "mine"]) == 0
    assert seen["out"] == Path("mine") and seen.get("store_dir") is None  # --out as given: its stores in it


def test_reproduce_and_montecarlo_share_the_campaign_store(tmp_path):
    """Item 12: the store of ``reproduce --quick``'s campaign is the one ``montecarlo`` opens for the same campaign."""
    from mss_casadi.cli.montecarlo import campaign_from_args
    from mss_casadi.studies.reproduce import QUICK_N, STEPS, RunOptions, campaign_store

    run = RunOptions(tmp_path / "results" / "reproduce", quick=True, store_dir=tmp_path / "results")
    store = campaign_store(run)
    opts = {s.name: s.options for s in STEPS}
    assert opts["montecarlo"](run)["store"] == store == opts["gap"](run)["store"]
    ccfg = campaign_from_args(build_parser().parse_args(["montecarlo", "--n", "5"]))
    assert ccfg.n != QUICK_N and ccfg.default_store(tmp_path / "results") == store
    assert store.name == f"montecarlo-{ccfg.campaign_id}.sqlite"


def test_a_folder_with_the_old_store_name_keeps_it(tmp_path):
    """Item 12: a reproduction folder written before the stores were named by the campaign id resumes from its store."""
    from mss_casadi.studies.reproduce import LEGACY_STORE, RunOptions, campaign_store

    run = RunOptions(tmp_path, quick=True)
    assert campaign_store(run).parent == tmp_path and campaign_store(run).name.startswith("montecarlo-")
    (tmp_path / LEGACY_STORE).touch()
    assert campaign_store(run) == tmp_path / LEGACY_STORE
