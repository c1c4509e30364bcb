"""The symbolic checks of Theorems 1-3, Proposition 1 and Remark 1 as a study, with the PFTS findings along flights.

``run`` evaluates the check table (:func:`mss_casadi.analyses.checks.run_checks`) and,
with ``pfts``, the PFTS conditions along simulated flights
(:func:`mss_casadi.analyses.checks.evaluate_pfts`); ``write`` draws the figures and
writes ``checks.md``; ``report`` is the section of ``report.md``.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

from mss_casadi import validate
from mss_casadi.analyses.checks import CheckResult, PFTSEvaluation, evaluate_pfts, markdown_report, run_checks
from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config
from mss_casadi.outputs import output_dir

__all__ = ["ChecksStudy", "MAX_SAMPLES", "run", "write", "report"]

#: Largest number of random points per check. Measured (``mss-casadi checks --no-pfts``, one core): 2,000 points
#: in 2.3 s and 0.17 GB peak, 10^5 in 13 s and 0.20 GB, 10^6 in 120 s and 0.77 GB; 10^12 asked for 7.28 TiB.
MAX_SAMPLES = 10**6


@dataclass
class ChecksStudy:
    """The check table and, when asked for, the PFTS conditions along simulated flights."""

    results: list[CheckResult]
    """The checks, in the table's order (or the order of the names asked for)."""
    evaluation: PFTSEvaluation | None = None
    """The PFTS conditions along simulated flights (None when not asked for)."""

    @property
    def unexpected(self) -> list[str]:
        """Names of the checks whose result differs from the expected one."""
        return [r.name for r in self.results if not r.as_expected]

    @property
    def all_as_expected(self) -> bool:
        """True when every check's result is the expected one."""
        return all(r.as_expected for r in self.results)

    def to_dict(self) -> dict:
        """The checks' results and the unexpected ones (the ``--json`` layout)."""
        return {"checks": [r.to_dict() for r in self.results], "unexpected": self.unexpected}


def run(
    cfg: Config | None = None,
    *,
    samples: int = 2000,
    seed: int = 6,
    names: list[str] | None = None,
    pfts: bool = True,
    n_states: int = 6,
    p1: float | None = None,
    theta: float | None = None,
    progress: bool = False,
) -> ChecksStudy:
    """Run the symbolic checks and, with ``pfts``, evaluate the PFTS conditions along simulated flights.

    The checks (all, or ``names``) are evaluated on ``samples`` points drawn with ``seed``
    (:func:`mss_casadi.analyses.checks.run_checks`); the PFTS conditions along the nominal flights and
    ``n_states`` Table 1 states (:func:`mss_casadi.analyses.checks.evaluate_pfts`).

    Parameters
    ----------
    cfg : Config or None, optional
        Base configuration; None for ``Config()``, the paper's model.
    samples : int, optional
        Random points each check is evaluated on, in [10, :data:`MAX_SAMPLES`] (default 2000).
    seed : int, optional
        Seed of the random points (default 6).
    names : list of str or None, optional
        Checks to run, in this order; None for every check of the table.
    pfts : bool, optional
        Also evaluate the PFTS conditions along simulated flights (default True).
    n_states : int, optional
        Table 1 states flown for the PFTS evaluation besides the nominal flights, at least 0 (default 6).
    p1 : float or None, optional
        PFTS constant p1 > 1 (free in the paper); None for the best of a scan.
    theta : float or None, optional
        PFTS constant theta in (0, 1) (free in the paper); None for the best of a scan.
    progress : bool, optional
        Show a progress bar on stderr (default False).

    Returns
    -------
    ChecksStudy
        The check results and the PFTS evaluation (None without ``pfts``).

    Raises
    ------
    ConfigError
        If ``samples`` or ``n_states`` is out of range, a flag is not a bool, a name is not a check,
        or ``p1`` or ``theta`` is out of range.
    """
    cfg = cfg or Config()
    fix = f"must be an integer in [10, {MAX_SAMPLES}]; e.g. 2000"
    samples = validate.integer("samples", samples, 10, fix)
    if samples > MAX_SAMPLES:
        raise ConfigError(f"samples = {samples} {fix}")
    n_states = validate.integer("n_states", n_states, 0, "must be a non-negative integer; e.g. 6")
    pfts = validate.flag("pfts", pfts)
    progress = validate.flag("progress", progress)
    t0 = time.perf_counter()
    results = run_checks(cfg, samples=samples, seed=seed, names=names)
    if progress:  # the symbolic checks (about 1 s) have no bar: a line, then the PFTS flights' bar
        print(
            f"checks: {len(results)} symbolic checks at {samples} random points in {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
            flush=True,
        )
    ev = evaluate_pfts(cfg, n_states=n_states, p1=p1, theta=theta, progress=progress) if pfts else None
    return ChecksStudy(results, ev)


def write(result: ChecksStudy, out: str | Path) -> list[Path]:
    """Write the figures (PNG and PDF) and ``checks.md`` (the full report, PFTS findings included).

    Parameters
    ----------
    result : ChecksStudy
        Result of :func:`run`.
    out : str or pathlib.Path
        Output folder (created if needed).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    from mss_casadi.plotting.checks import write_check_figures

    out = output_dir(out)
    figs = write_check_figures(result.results, result.evaluation, out)
    text = markdown_report(result.results, result.evaluation, [p.name for p in figs if p.suffix == ".png"])
    (out / "checks.md").write_text(text, encoding="utf-8")
    return figs + [out / "checks.md"]


def report(result: ChecksStudy) -> str:
    """The checks' section of ``report.md``: one row per check, and a link to ``checks.md``.

    Parameters
    ----------
    result : ChecksStudy
        Result of :func:`run`.

    Returns
    -------
    str
        The Markdown section.
    """
    rows = ["| check | equation | holds | expected | max rel. residual |", "|---|---|---|---|---|"]
    rows += [
        f"| {r.name} | ({r.equation}) | {'yes' if r.passed else 'no'} | {'yes' if r.expected else 'no'} | {r.max_residual:.1e} |"
        for r in result.results
    ]
    return (
        "## Symbolic checks of Theorems 1-3, Proposition 1 and Remark 1\n\n"
        f"Full report with the PFTS findings along simulated flights: [checks.md](checks.md). "
        f"Checks whose result differs from the expected one: {result.unexpected or 'none'}.\n\n"
        + "\n".join(rows)
        + "\n"
    )
