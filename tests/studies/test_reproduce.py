"""`mss-casadi reproduce --quick` end to end: every listed file, and the report's numbers are the stored ones."""

import json

import pytest

from mss_casadi import Config
from mss_casadi.campaign.stats import campaign_statistics, table_markdown
from mss_casadi.campaign.store import RunStore
from mss_casadi.cli import main
from mss_casadi.laws.registry import law_labels
from mss_casadi.studies.reproduce import QUICK_N, STEPS, _campaign

FIGURES = [
    "bigPlot",
    "barrierPlot",
    "abs_pi",
    "traj_vel",
    "traj_vel_aP",
    "landingDispersion_0aP",
    "landingDispersion_aP",
    "landingDispersion_xy",
    "gap_distribution",
    "gap_nominal_trajectories",
    "realism_conditions",
    "realism_chatter",
    "tfrules",
]
TABLES = [
    "montecarlo_table2.md",
    "montecarlo_table2.tex",
    "montecarlo_table2.csv",
    "montecarlo_table3.md",
    "montecarlo_table3.tex",
    "montecarlo_table3.csv",
    "traj_vel_table.md",
    "traj_vel_table.csv",
    "traj_vel_aP_table.md",
    "traj_vel_aP_table.csv",
    "gap_table.md",
    "gap_table.csv",
    "checks.md",
    "realism_table.md",
    "realism_table.csv",
    "realism_chatter.md",
    "beyond_table.md",
    "tfrules_table.md",
    "tfrules_table.csv",
    "tfrules_tables23.md",
    "tfrules_tables23.csv",
]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    # every step but the terrain study's (2.7 minutes; its outputs: tests/analyses/test_terrain.py)
    steps = [s.name for s in STEPS if s.name != "terrain"]
    assert main(["reproduce", "--quick", "--out", str(out), "--workers", "2", "--steps", *steps]) == 0
    return out


def test_every_output_is_written(quick):
    for stem in FIGURES:
        for ext in (".png", ".pdf"):
            assert (quick / (stem + ext)).stat().st_size > 1000, stem + ext
    for name in TABLES + ["report.md", "manifest.json", "config.toml"]:
        assert (quick / name).stat().st_size > 0, name
    manifest = json.loads((quick / "manifest.json").read_text())
    assert set(manifest["steps"]) == {
        "nominal",
        "compare",
        "montecarlo",
        "gap",
        "checks",
        "realism",
        "beyond",
        "tfrules",
    }
    assert all(s["wall_time_s"] > 0 for s in manifest["steps"].values())
    assert "casadi" in manifest["versions"] and manifest["quick"] is True


def test_report_numbers_are_the_stored_results(quick, nominal_flights):
    report = (quick / "report.md").read_text()
    ccfg = _campaign(Config(), QUICK_N)
    rows = RunStore(ccfg.default_store(quick), ccfg).rows(n=QUICK_N)  # named by the campaign id (issue 26, item 12)
    assert len(rows) == QUICK_N * len(ccfg.laws) * len(ccfg.cases)
    stats = campaign_statistics(rows, ccfg.laws, ccfg.cases)
    for case in ccfg.cases:
        assert table_markdown(stats, case, law_labels()) in report
    nominal = nominal_flights["mss-otalg", "zero"].summary
    assert f"fuel {nominal.fuel_used_kg:.2f} kg" in report
    manifest = json.loads((quick / "manifest.json").read_text())
    assert manifest["steps"]["nominal"]["numbers"]["summary"]["fuel_used_kg"] == nominal.fuel_used_kg


def test_rerun_resumes_from_the_store(quick):
    ccfg = _campaign(Config(), QUICK_N)
    before = RunStore(ccfg.default_store(quick), ccfg).rows()
    assert main(["reproduce", "--quick", "--out", str(quick), "--steps", "montecarlo"]) == 0
    report = (quick / "report.md").read_text()
    assert "## Fig. bigPlot" in report  # the other steps' sections are kept
    # nothing was run again: the rows, their wall times included, are the stored ones
    assert RunStore(ccfg.default_store(quick), ccfg).rows() == before


def test_bad_input(capsys):
    assert main(["reproduce", "--steps", "everything"]) == 2
    assert "unknown step" in capsys.readouterr().err
    assert main(["reproduce", "--workers", "-1"]) == 2


# ---------------------------------------------------------------- options reach the steps (stand-in studies)
class _FakeResult:
    def to_dict(self) -> dict:
        return {}


class _FakeStudy:
    """Stands in for a study module: records each ``run`` call, writes one file, reports one section."""

    def __init__(self, name: str, calls: list):
        self.name, self.calls = name, calls

    def run(self, cfg, **options):
        self.calls.append((self.name, cfg, options))
        return _FakeResult()

    def write(self, result, out):
        path = out / f"{self.name}.txt"
        path.write_text(self.name)
        return [path]

    def report(self, result) -> str:
        return f"## section of {self.name}"


@pytest.fixture
def fake_steps(monkeypatch):
    """Replace every study by a stand-in; returns the list of (step, cfg, options) of the calls."""
    import mss_casadi.studies.reproduce as rep

    calls: list = []
    studies = {s.name: _FakeStudy(s.name, calls) for s in rep.STEPS}
    monkeypatch.setattr(rep, "get_study", lambda name: studies[name])
    return calls


def _options(calls) -> dict:
    return {name: (cfg, opts) for name, cfg, opts in calls}


def test_seed_reaches_every_step_that_draws(tmp_path, fake_steps):
    """Issue 11, item 3: --seed 5 changes the campaign (Monte Carlo and gap), the checks and the runs' thrust errors."""
    assert main(["reproduce", "--quick", "--seed", "5", "--out", str(tmp_path)]) == 0
    got = _options(fake_steps)
    assert got["montecarlo"][1]["seed"] == 5 and got["gap"][1]["seed"] == 5 and got["checks"][1]["seed"] == 5
    assert got["realism"][1]["grid"].seed == 5 and got["terrain"][1]["grid"].seed == 5
    assert got["tfrules"][1]["seed"] == 5 and got["tfrules"][1]["quick"] is True
    assert all(cfg.scenario.seed == 5 for cfg, _ in got.values())
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["seeds"] == {
        "nominal": 5,
        "compare": 5,
        "montecarlo": 5,
        "gap": 5,
        "checks": 5,
        "realism": 5,
        "terrain": 5,
        "beyond": 5,
        "tfrules": 5,
    }
    assert "montecarlo 5" in (tmp_path / "report.md").read_text()


def test_default_seeds_are_the_published_runs(tmp_path, fake_steps):
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 0
    got = _options(fake_steps)
    assert got["montecarlo"][1]["seed"] == 0 and got["gap"][1]["seed"] == 0 and got["checks"][1]["seed"] == 6
    assert got["nominal"][0].scenario.seed == 0


def test_workers_zero_runs_in_process(tmp_path, fake_steps):
    """Issue 11, item 4: --workers 0 is accepted, as by montecarlo, gap and sweep, and reaches the campaign steps."""
    assert main(["reproduce", "--quick", "--workers", "0", "--out", str(tmp_path), "--steps", "montecarlo", "gap"]) == 0
    got = _options(fake_steps)
    assert set(got) == {"montecarlo", "gap"} and got["montecarlo"][1]["workers"] == 0 == got["gap"][1]["workers"]


def test_quick_help_states_the_measured_time(capsys):
    from mss_casadi.cli.reproduce import QUICK_TIME

    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert QUICK_TIME in text and "a few minutes" not in text


@pytest.mark.parametrize(
    "first, second, named",
    [
        (["--quick"], [], "quick run"),  # the committed-quick folder, a full partial run
        ([], ["--quick"], "full run"),
        (["--quick"], ["--quick", "--seed", "5"], "seeds"),
        (["--quick"], ["--quick", "--no-thrust-error"], "scenario.thrust_error true -> false"),
    ],
)
def test_steps_into_another_run_is_refused(tmp_path, fake_steps, capsys, first, second, named):
    """Issue 11, item 2: --steps into a folder of another run stops with one line saying why; nothing is changed."""
    out = str(tmp_path)
    assert main(["reproduce", "--out", out, *first]) == 0
    report = (tmp_path / "report.md").read_text()
    manifest = (tmp_path / "manifest.json").read_text()
    capsys.readouterr()
    assert main(["reproduce", "--out", out, "--steps", "checks", *second]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0] and "another --out" in err[0], err
    assert (tmp_path / "report.md").read_text() == report and (tmp_path / "manifest.json").read_text() == manifest


def test_steps_of_the_same_run_keep_the_other_sections(tmp_path, fake_steps):
    out = str(tmp_path)
    assert main(["reproduce", "--quick", "--out", out]) == 0
    del fake_steps[:]
    assert main(["reproduce", "--quick", "--out", out, "--steps", "checks"]) == 0
    assert [c[0] for c in fake_steps] == ["checks"]
    report = (tmp_path / "report.md").read_text()
    assert all(f"## section of {s}" in report for s in ("nominal", "compare", "montecarlo", "gap", "checks"))


def test_no_progress_bar_when_nothing_is_left_to_run(capsys):
    """Issue 11, item 4: the gap step's law runs are all stored (by the Monte Carlo step): no empty bar."""
    from mss_casadi.campaign.executor import run_tasks

    run_tasks([], lambda rows: None, workers=0, progress=True)
    assert capsys.readouterr().err == ""


def test_each_step_is_announced_as_it_starts_and_ends(tmp_path, fake_steps, capsys):
    """Issue 26, item 10: reproduce prints each step on stderr as it starts and ends, not only the table at the end."""
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err.splitlines()
    names = ["nominal", "compare", "montecarlo", "gap", "checks", "realism", "terrain", "beyond", "tfrules"]
    starts = [f"step {k}/9 {name} ..." for k, name in enumerate(names, 1)]
    assert [ln for ln in err if ln.endswith(" ...")] == starts
    ends = [ln for ln in err if " done in " in ln]
    assert [ln.split(" done in ")[0] for ln in ends] == [s[: -len(" ...")] for s in starts]
    assert all(ln.endswith("s (1 files)") for ln in ends)
    assert err.index(starts[2]) < err.index(ends[2]) < err.index(starts[3])  # in turn
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--steps", "gap", "checks"]) == 0
    assert [ln for ln in capsys.readouterr().err.splitlines() if ln.endswith(" ...")] == [
        "step 1/2 gap ...",
        "step 2/2 checks ...",
    ]


@pytest.mark.parametrize("argv, shown", [([], True), (["--no-progress"], False)])
def test_every_step_gets_the_progress_option(tmp_path, fake_steps, argv, shown):
    """Issue 26, item 10: nominal, compare, checks and beyond show their bars or lines too (--no-progress: none)."""
    assert main(["reproduce", "--quick", "--out", str(tmp_path), *argv]) == 0
    got = _options(fake_steps)
    assert {name: opts.get("progress") for name, (_, opts) in got.items()} == dict.fromkeys(got, shown)


def test_steps_paper_runs_the_papers_steps_only(tmp_path, fake_steps, capsys):
    """Issue 25 item 2: ``--steps paper`` is the paper's figures and tables (nominal, compare, montecarlo, checks)."""
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--steps", "paper"]) == 0
    assert [name for name, _, _ in fake_steps] == ["nominal", "compare", "montecarlo", "checks"]
    printed = capsys.readouterr().out
    assert "montecarlo" in printed and "terrain" not in printed and "realism" not in printed
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert list(manifest["steps"]) == ["nominal", "compare", "montecarlo", "checks"]


def test_an_unknown_step_names_the_steps_and_the_group(capsys):
    assert main(["reproduce", "--steps", "paper", "everything"]) == 2
    err = capsys.readouterr().err
    assert "unknown step 'everything'" in err and "'paper'" in err and "tfrules" in err
