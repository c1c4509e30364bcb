"""The Monte Carlo campaigns of Sec. 5.3 as a study: Tables 2 and 3, Figs. landingDispersion_0aP and _aP.

``run`` runs (or resumes) one campaign (:func:`mss_casadi.campaign.campaigns.run_campaign`)
and takes its statistics and paired t-tests (:mod:`mss_casadi.campaign.stats`: over the
runs that landed safely, every outcome counted beside them; the t-test also
over all pairs that did not fail);
``write`` writes Tables 2 and 3 (Markdown, LaTeX, CSV) and the box plots, and for controller laws
(``lcvx-mpc``) ``controller_table.md`` (their re-plans, failures and solve times,
:mod:`mss_casadi.campaign.controllerstats`); ``report`` is the section of ``report.md``.

A reproduction (quick: ``n=30``; full: ``n=300``)::

    ccfg = campaign_config(cfg, n=30, seed=0)
    result = run(cfg, n=30, seed=0, store=ccfg.default_store(out), workers=workers, progress=progress)
    files = write(result, out)
    markdown = report(result)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from mss_casadi.campaign.campaigns import CampaignResult, run_campaign
from mss_casadi.campaign.controllerstats import (
    controller_statistics,
    controller_table_markdown,
    stored_controller_statistics,
)
from mss_casadi.campaign.spec import DEFAULT_DISPERSION, CampaignConfig
from mss_casadi.campaign.stats import (
    CASE_TEXT,
    FIGURE_NAMES,
    TABLE_NUMBERS,
    XY_FIGURE,
    PairedTest,
    campaign_statistics,
    paired_fuel_ttest,
    paired_test_line,
    small_sample_note,
    table_csv,
    table_latex,
    table_markdown,
    table_note,
)
from mss_casadi.campaign.storestats import stored_paired_test, stored_statistics
from mss_casadi.integrate.fastsim import DEFAULT_STEPS_PER_PERIOD
from mss_casadi.laws.registry import law_labels
from mss_casadi.model.config import Config
from mss_casadi.model.published import PAPER_T_STAT
from mss_casadi.outputs import output_dir

__all__ = ["MonteCarloStudy", "campaign_config", "run", "write", "write_tables", "report"]


@dataclass
class MonteCarloStudy:
    """One campaign with its statistics and paired fuel t-tests (Tables 2 and 3)."""

    config: CampaignConfig
    """The campaign."""
    campaign: CampaignResult
    """Its sample, stored rows and what this call computed."""
    statistics: dict
    """:func:`mss_casadi.campaign.stats.campaign_statistics` of the rows (the ``--json`` layout)."""
    tests: dict[str, PairedTest | None]
    """Paired fuel t-test (aug. OSG > MSS-OTALG) of each case over the pairs where both landed safely
    (None where it cannot be formed)."""
    tests_all: dict[str, PairedTest | None] = field(default_factory=dict)
    """The same t-test over every pair where neither run failed (the variant that averages in terrain
    contacts, crashes and misses; docs/deviations.md, deviations)."""
    controller: dict = field(default_factory=dict)
    """:func:`mss_casadi.campaign.controllerstats.controller_statistics`: the re-plan records of the controller laws
    (``lcvx-mpc``) by case and law; empty without such a law."""

    def to_dict(self) -> dict:
        """The campaign id, the statistics, both t-tests of each case, and the controller laws' re-plan statistics
        (key ``controller_statistics``, only with such a law)."""
        out = {
            "campaign_id": self.config.campaign_id,
            "statistics": self.statistics,
            "t_tests": {case: (asdict(t) if t else None) for case, t in self.tests.items()},
            "t_tests_all_pairs": {case: (asdict(t) if t else None) for case, t in self.tests_all.items()},
        }
        return out | ({"controller_statistics": self.controller} if self.controller else {})


def campaign_config(cfg: Config | None = None, **options) -> CampaignConfig:
    """The campaign of :func:`run`'s campaign arguments on the base configuration ``cfg``.

    Its :meth:`~mss_casadi.campaign.spec.CampaignConfig.default_store` is the command line's store.

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model.
    **options
        Fields of :class:`~mss_casadi.campaign.spec.CampaignConfig`: ``n``, ``seed``, ``laws``, ``cases``,
        ``dispersion``, ``integrator``, ``steps_per_period``; ``laws`` or ``cases`` None means all.

    Returns
    -------
    CampaignConfig
        The campaign.

    Raises
    ------
    ConfigError
        If an option is out of range or unknown.
    """
    chosen = {k: v for k, v in options.items() if not (k in ("laws", "cases") and v is None)}
    return CampaignConfig(base=cfg or Config(), **chosen)


def run(
    cfg: Config | None = None,
    *,
    n: int = 300,
    seed: int = 0,
    laws: Sequence[str] | None = None,
    cases: Sequence[str] | None = None,
    dispersion: str = DEFAULT_DISPERSION,
    integrator: str = "fast",
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
    store: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: bool = False,
    keep_rows: bool = True,
) -> MonteCarloStudy:
    """Run (or resume from ``store``) the campaign of ``cfg``, its statistics and t-tests.

    ``workers``, ``scheduler`` and ``chunk`` as in :func:`mss_casadi.campaign.campaigns.run_campaign`.

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model.
    n : int, optional
        Monte Carlo states, at least 1 (default 300).
    seed : int, optional
        Campaign seed: initial states and every run's thrust-error seed (default 0).
    laws : sequence of str or None, optional
        Laws to run; None for every built-in law.
    cases : sequence of str or None, optional
        ``"zero"`` (a_p = 0, Table 2) and/or ``"perturbed"`` (a_p != 0, Table 3); None for both.
    dispersion : str, optional
        Reading of Table 1's "SD" row, ``"sd"`` or ``"variance"`` (docs/deviations.md, deviation 10; default ``"sd"``).
    integrator : str, optional
        ``"fast"`` (compiled RK4, the default) or ``"cvodes"``.
    steps_per_period : int, optional
        RK4 steps per output period of the fast integrator.
    store : str or pathlib.Path or None, optional
        The campaign's SQLite store, resumed if it exists; None keeps the rows in memory.
    workers : int or None, optional
        0 runs in this process, W >= 1 a pool of W processes; None for all cores.
    scheduler : str or None, optional
        Address of a Dask scheduler (then ``workers`` is ignored); None for none.
    chunk : int or None, optional
        Runs per task; None for the default (32 with the fast integrator, 4 with CVODES).
    progress : bool, optional
        Show a progress bar on stderr (default False).
    keep_rows : bool, optional
        True (default): read every row back (``campaign.rows``, the figures' data) and take the statistics
        from them; False: take the same statistics and t-tests from the store by SQL
        (:mod:`mss_casadi.campaign.storestats`) and read no row (``campaign.rows`` is None; :func:`write` then writes
        the tables only): a campaign of any size in flat memory.

    Returns
    -------
    MonteCarloStudy
        The campaign, its statistics and the t-tests of each case.

    Raises
    ------
    ConfigError
        If an argument is out of range or unknown.
    """
    ccfg = campaign_config(
        cfg,
        n=n,
        seed=seed,
        laws=laws,
        cases=cases,
        dispersion=dispersion,
        integrator=integrator,
        steps_per_period=steps_per_period,
    )
    collect = None if keep_rows else _stored_summary
    res = run_campaign(
        ccfg, store, workers=workers, scheduler=scheduler, chunk=chunk, progress=progress, collect=collect
    )
    return _study(ccfg, res, keep_rows)


def _study(ccfg: CampaignConfig, res: CampaignResult, keep_rows: bool) -> MonteCarloStudy:
    """The study of the run campaign: its statistics and t-tests from its rows, or as taken from its store."""
    if keep_rows:
        stats = campaign_statistics(res.rows, ccfg.laws, ccfg.cases)
        tests = {case: paired_fuel_ttest(res.rows, case) for case in ccfg.cases}
        tests_all = {case: paired_fuel_ttest(res.rows, case, pairs="all") for case in ccfg.cases}
        controller = controller_statistics(res.rows, ccfg.laws, ccfg.cases)
    else:
        stats, tests, tests_all, controller = res.collected
    return MonteCarloStudy(
        config=ccfg, campaign=res, statistics=stats, tests=tests, tests_all=tests_all, controller=controller
    )


def _stored_summary(store, ccfg: CampaignConfig) -> tuple[dict, dict, dict, dict]:
    """The statistics, both t-tests of each case and the controller statistics of ``ccfg``'s selection, from its
    open store by SQL."""

    def test(case: str, pairs: str) -> PairedTest | None:  # as from the rows: None unless both laws are run
        both = {"aug-osg", "mss-otalg"} <= set(ccfg.laws)
        return stored_paired_test(store, case, pairs=pairs, n=ccfg.n) if both else None

    stats = stored_statistics(store, ccfg.laws, ccfg.cases, n=ccfg.n)
    controller = stored_controller_statistics(store, ccfg.laws, ccfg.cases, n=ccfg.n)
    return stats, {c: test(c, "safe") for c in ccfg.cases}, {c: test(c, "all") for c in ccfg.cases}, controller


def _test_lines(case: str, tests: dict, tests_all: dict, states: int | None = None) -> list[str]:
    """The t-test line of ``case`` over safe pairs, and over all pairs when given."""
    lines = [paired_test_line(tests.get(case), case, states)]
    if case in tests_all:
        lines.append(paired_test_line(tests_all[case], case, states))
    return lines


def write_tables(
    stats: dict, out: str | Path, labels: dict | None = None, tests: dict | None = None, tests_all: dict | None = None
) -> list[Path]:
    """Write Tables 2 and/or 3 as Markdown, LaTeX and CSV, with the table's note and the t-test lines of each case.

    Parameters
    ----------
    stats : dict
        :func:`mss_casadi.campaign.stats.campaign_statistics` of the rows.
    out : str or pathlib.Path
        Output folder (must exist).
    labels : dict or None, optional
        Display label of each law; None for the law names.
    tests : dict or None, optional
        Paired t-test of each case over the safe pairs; None for none.
    tests_all : dict or None, optional
        The t-test of each case over all pairs that did not fail, written when given.

    Returns
    -------
    list of pathlib.Path
        The files written: ``montecarlo_table2``/``3`` with ``.md``, ``.tex`` and ``.csv``.
    """
    out = Path(out)
    files = []
    tests, tests_all = tests or {}, tests_all or {}
    for case in stats["cases"]:
        stem = out / f"montecarlo_table{TABLE_NUMBERS[case]}"
        states = max((st["runs"] for st in stats["cases"][case].values()), default=0)
        lines = [table_note(stats), *_test_lines(case, tests, tests_all, states)]
        for ext, text in (
            (".md", table_markdown(stats, case, labels) + "\n" + "\n\n".join(lines) + "\n"),
            (".tex", table_latex(stats, case, labels) + "".join(f"% {ln}\n" for ln in lines[1:])),
            (".csv", table_csv(stats, case)),
        ):
            path = stem.with_suffix(ext)
            path.write_text(text, encoding="utf-8")
            files.append(path)
    return files


def write(result: MonteCarloStudy, out: str | Path, *, figures: bool = True) -> list[Path]:
    """Write Tables 2 and 3 (Markdown, LaTeX, CSV) and the figures (PNG and PDF).

    Parameters
    ----------
    result : MonteCarloStudy
        Result of :func:`run`.
    out : str or pathlib.Path
        Output folder (created if needed).
    figures : bool, optional
        Also draw the box plots and the xy dispersion (default True; they need the rows: none after
        ``run(..., keep_rows=False)``).

    Returns
    -------
    list of pathlib.Path
        The files written; ``controller_table.md`` too when a controller law ran.
    """
    out = output_dir(out)
    files = write_tables(result.statistics, out, law_labels(), result.tests, result.tests_all)
    if result.controller:
        files.append(out / "controller_table.md")
        files[-1].write_text(controller_table_markdown(result.controller, law_labels()), encoding="utf-8")
    if figures and result.campaign.rows is not None:  # keep_rows=False: the tables only
        from mss_casadi.plotting.montecarlo import write_figures

        ccfg = result.config
        files += write_figures(result.campaign.rows, ccfg.cases, ccfg.laws, out)
    return files


def _t_sentence(test: PairedTest | None, case: str, test_all: PairedTest | None = None, states: int = 0) -> str:
    line = (
        f"Paired t-test, H1: aug. OSG fuel > MSS-OTALG fuel: t = {test.t:.2f}, p = {test.p:.3g}, "
        f"n = {test.n} pairs where both landed safely"
        if test
        else ""
    )
    if test_all:
        line += f"; over all {test_all.n} pairs that did not fail: t = {test_all.t:.2f}"
    note = small_sample_note(states) if test and states else ""
    return line + (f" (paper: t = {PAPER_T_STAT}){note}" if case == "zero" else "")


def report(result: MonteCarloStudy) -> str:
    """The campaign's sections of ``report.md``: Tables 2 and 3 with the t-tests, the box plots, the xy figure.

    Parameters
    ----------
    result : MonteCarloStudy
        Result of :func:`run`.

    Returns
    -------
    str
        The Markdown sections.
    """
    ccfg, res = result.config, result.campaign
    # the store's name, not a link: it is a local file (git ignores *.sqlite; figures/report.md would link nothing)
    where = (
        f"in the SQLite store `{res.store_path.name}` (a local file, not committed)"
        if res.store_path
        else "(not stored)"
    )
    runs = sum(st["runs"] for laws in result.statistics["cases"].values() for st in laws.values())
    md = [
        f"Campaign {ccfg.campaign_id}: n = {ccfg.n}, seed = {ccfg.seed}, Table 1 read as {ccfg.dispersion}; "
        f"{runs} runs {where}.\n"
    ]
    for case in (c for c in FIGURE_NAMES if c in result.tests):
        fig = FIGURE_NAMES[case]
        md.append(
            f"## Table {TABLE_NUMBERS[case]} and Fig. {fig} ({CASE_TEXT[case]})\n\n"
            f"{table_markdown(result.statistics, case, law_labels())}\n{table_note(result.statistics)}\n\n"
            f"{_t_sentence(result.tests[case], case, result.tests_all.get(case), ccfg.n)}\n\n"
            f"![{fig}]({fig}.png)\n"
        )
    md.append(f"Touchdown dispersion in the xy plane (not in the paper):\n\n![xy]({XY_FIGURE}.png)\n")
    if result.controller:
        md.append(f"## Re-plans of the controller laws\n\n{controller_table_markdown(result.controller, law_labels())}")
    return "\n".join(md)
