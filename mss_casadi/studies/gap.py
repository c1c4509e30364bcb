"""The fuel-optimality gap study (not in the paper): every law against the lossless-convexification reference.

``run`` computes the references and the gaps over the nominal state and N
Monte Carlo states (:func:`mss_casadi.analyses.gap.run_gap_study`, law runs shared with
the Monte Carlo study through the campaign store); ``write`` writes
``gap_table.md/.csv``, ``gap_runs.csv`` and the figures ``gap_distribution``
and ``gap_nominal_trajectories``; ``report`` is the section of ``report.md``.

A reproduction (quick: ``n=10``; full: ``n=300``)::

    store = gap_config(cfg, n=10, seed=0).campaign.default_store(out)  # the Monte Carlo study's store
    result = run(cfg, n=10, seed=0, store=store, workers=workers, progress=progress)
    files = write(result, out)
    markdown = report(result)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from mss_casadi.analyses.gap import GapConfig, GapStudy, run_gap_study, table_markdown, write_tables
from mss_casadi.analyses.gap.autorows import auto_markdown, base_law, run_auto_rows, write_auto
from mss_casadi.campaign.spec import DEFAULT_DISPERSION, CampaignConfig
from mss_casadi.laws.registry import law_labels
from mss_casadi.model.config import Config
from mss_casadi.outputs import output_dir

__all__ = ["gap_config", "run", "write", "report", "table_labels"]


def gap_config(
    cfg: Config | None = None,
    *,
    n: int = 300,
    seed: int = 0,
    dispersion: str = DEFAULT_DISPERSION,
    terrain: str = "exact",
    n_nodes: int = 100,
    solver: str = "CLARABEL",
    laws: Sequence[str] | None = None,
) -> GapConfig:
    """The study of :func:`run`'s arguments: its campaign (both cases) and the reference's settings.

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model.
    n : int, optional
        Monte Carlo states, at least 1 (default 300).
    seed : int, optional
        Campaign seed: initial states and every run's thrust-error seed (default 0).
    dispersion : str, optional
        Reading of Table 1's "SD" row, ``"sd"`` or ``"variance"`` (docs/deviations.md, deviation 10; default ``"sd"``).
    terrain : str, optional
        ``"exact"`` (terrain-avoiding optimum, the default) or ``"none"`` (terrain-free lower bound).
    n_nodes : int, optional
        Intervals of the reference's discretisation, at least 2 (default 100).
    solver : str, optional
        cvxpy solver of the reference (default ``"CLARABEL"``).
    laws : sequence of str or None, optional
        Laws of the campaign; None for every built-in law.

    Returns
    -------
    GapConfig
        The campaign and the reference's settings.

    Raises
    ------
    ConfigError
        If an argument is out of range or unknown.
    """
    chosen = {"laws": tuple(laws)} if laws is not None else {}
    ccfg = CampaignConfig(n=n, seed=seed, dispersion=dispersion, base=cfg or Config(), **chosen)
    return GapConfig(campaign=ccfg, n_nodes=n_nodes, solver=solver, terrain=terrain)


def run(
    cfg: Config | None = None,
    *,
    n: int = 300,
    seed: int = 0,
    dispersion: str = DEFAULT_DISPERSION,
    store: str | Path | None = None,
    workers: int | None = None,
    progress: bool = False,
    terrain: str = "exact",
    n_nodes: int = 100,
    solver: str = "CLARABEL",
    laws: Sequence[str] | None = None,
    auto_tf: bool = False,
    scheduler: str | None = None,
) -> GapStudy:
    """Run (or resume) the gap study of ``cfg`` over ``n`` Monte Carlo states and the nominal state.

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model.
    n : int, optional
        Monte Carlo states, at least 1 (default 300).
    seed : int, optional
        Campaign seed: initial states and every run's thrust-error seed (default 0).
    dispersion : str, optional
        Reading of Table 1's "SD" row, ``"sd"`` or ``"variance"`` (docs/deviations.md, deviation 10; default ``"sd"``).
    store : str or pathlib.Path or None, optional
        The campaign's SQLite file (law runs and the table ``gap_references``), resumed if it exists;
        None keeps everything in memory; the campaign's :meth:`~mss_casadi.campaign.spec.CampaignConfig.default_store` is the command line's.
    workers : int or None, optional
        0 runs the law runs in this process, W >= 1 in a pool of W processes; None for all cores.
    progress : bool, optional
        Show progress bars on stderr (default False).
    terrain : str, optional
        ``"exact"`` (terrain-avoiding optimum, the default) or ``"none"`` (terrain-free lower bound).
    n_nodes : int, optional
        Intervals of the reference's discretisation, at least 2 (default 100).
    solver : str, optional
        cvxpy solver of the reference (default ``"CLARABEL"``).
    laws : sequence of str or None, optional
        Laws of the campaign; None for every built-in law.
    auto_tf : bool, optional
        Also run every law at ``t_f = "auto"`` (:func:`mss_casadi.analyses.gap.autorows.run_auto_rows`: rows
        ``<law>@auto``, the nominal fuel-against-t_f curves); default False.
    scheduler : str or None, optional
        A Dask scheduler address for the law runs and the references (then ``workers`` is ignored).

    Returns
    -------
    GapStudy
        The references, the law runs and the gap of every state and law.

    Raises
    ------
    ConfigError
        If an argument is out of range or unknown.
    """
    gcfg = gap_config(
        cfg, n=n, seed=seed, dispersion=dispersion, terrain=terrain, n_nodes=n_nodes, solver=solver, laws=laws
    )
    result = run_gap_study(gcfg, store, workers=workers, progress=progress, scheduler=scheduler)
    return run_auto_rows(result, store, workers=workers, progress=progress) if auto_tf else result


def write(result: GapStudy, out: str | Path, *, figures: bool = True) -> list[Path]:
    """Write ``gap_table.md``, ``gap_table.csv``, ``gap_runs.csv`` and the two figures (PNG and PDF).

    Parameters
    ----------
    result : GapStudy
        Result of :func:`run`.
    out : str or pathlib.Path
        Output folder (created if needed).
    figures : bool, optional
        Also draw ``gap_distribution`` and ``gap_nominal_trajectories`` (default True).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = output_dir(out)
    files = write_tables(result, out, table_labels(result))
    if figures:
        from mss_casadi.plotting.gap import write_figures

        files += write_figures(result, out)
    files += write_auto(result, out, law_labels())  # the rows at t_f = auto, if run
    if figures and result.auto_laws and result.tf_curves:
        from mss_casadi.plotting.tfcurves import plot_tf_curves

        files += plot_tf_curves(result.tf_curves, Path(out) / "gap_tf_curves.png")
    return files


def table_labels(result: GapStudy) -> dict:
    """Display label per law name of the gap table, with those of the rows at t_f = auto.

    Parameters
    ----------
    result : GapStudy
        Result of :func:`run`.

    Returns
    -------
    dict
        :func:`~mss_casadi.laws.registry.law_labels` and ``<law>@auto``: "<label> (t_f auto)".
    """
    labels = law_labels()
    return labels | {a: f"{labels.get(base_law(a)[0], a)} (t_f auto)" for a in result.auto_laws}


def report(result: GapStudy) -> str:
    """The gap study's section of ``report.md``: the gap table and the two figures.

    Parameters
    ----------
    result : GapStudy
        Result of :func:`run`.

    Returns
    -------
    str
        The Markdown section.
    """
    return (
        "## Fuel-optimality gap (not in the paper)\n\n"
        f"Reference: lossless convexification, open loop, nominal model; {result.config.campaign.n} Monte Carlo states "
        "and the nominal state. gap = law fuel / optimal fuel - 1.\n\n"
        f"{table_markdown(result, table_labels(result))}\n\n![gap](gap_distribution.png)\n\n"
        "![nominal optimum against the laws](gap_nominal_trajectories.png)\n"
        + (
            f"\n### Choosing t_f: every law at t_f = auto\n\n{auto_markdown(result, law_labels())}\n"
            "![fuel against t_f from the nominal state](gap_tf_curves.png)\n"
            if result.auto_laws
            else ""
        )
    )
