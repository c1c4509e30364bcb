"""Statistics of a Monte Carlo campaign: Tables 2 and 3 of the paper and the paired t-test.

Rows are the dicts of :mod:`mss_casadi.campaign.store`; a row's ``status`` is its
flight outcome (:data:`~mss_casadi.status.FLIGHT_OUTCOMES`). Per case and law,
the mean and the sample standard deviation (ddof = 1, as MATLAB's ``std``) of
the fuel used Delta m, Delta x, Delta y (final position), Delta v_z (final
vertical velocity) and the 3-D miss distance are taken over a selection of
the runs (:data:`SELECTIONS`): ``"safe"`` (the default), the runs that landed
safely (status ``landed``); ``"all"``, every run that did not fail (terrain
contacts, crashes, misses and timeouts averaged in, as before). Every outcome
is counted beside them (``outcomes``), and ``terrain_hits`` counts the runs
that did not fail with a terrain contact (clearance below zero) whatever
their outcome (a timeout may have touched the terrain).

The paired t-test is the paper's: H0 Delta m(aug. OSG) = Delta m(MSS-OTALG)
against H1 Delta m(aug. OSG) > Delta m(MSS-OTALG) (:func:`scipy.stats.ttest_rel`,
``alternative="greater"``), over the initial states where both laws landed
safely (``pairs="safe"``, the default) or where neither run failed
(``pairs="all"``). The paper reports t = :data:`~mss_casadi.model.published.PAPER_T_STAT`
for a_p = 0. docs/deviations.md, deviations, "Statistics over safe landings", gives both
variants' t on the 300-state campaign.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from mss_casadi.campaign.rows import RunRow
from mss_casadi.errors import ConfigError
from mss_casadi.model.published import PAPER_MC_STATES, PAPER_T_STAT, PAPER_TABLES
from mss_casadi.status import FAILED, FLIGHT_OUTCOMES, LANDED, TOUCHDOWN_OUTCOMES, classify_flight

__all__ = [
    "mean_sd",
    "SELECTIONS",
    "SELECTION_TEXT",
    "select_runs",
    "outcome_counts",
    "reclassify",
    "QUANTITIES",
    "QUANTITY_LABELS",
    "TABLE_NUMBERS",
    "row_value",
    "law_statistics",
    "statistics_from",
    "campaign_statistics",
    "FIGURE_NAMES",
    "XY_FIGURE",
    "CASE_TEXT",
    "PairedTest",
    "paired_fuel_ttest",
    "paired_test_from",
    "paired_test_line",
    "small_sample_note",
    "table_markdown",
    "table_latex",
    "table_csv",
    "outcome_text",
    "table_note",
]

#: Quantities of the JSON summary, in order.
QUANTITIES = ("fuel_used_kg", "dx_m", "dy_m", "dvz_mps", "miss_distance_m")
QUANTITY_LABELS = {
    "fuel_used_kg": "Δm [kg]",
    "dx_m": "Δx [m]",
    "dy_m": "Δy [m]",
    "dvz_mps": "Δv_z [m/s]",
    "miss_distance_m": "miss [m]",
}
_LATEX_LABELS = {
    "fuel_used_kg": r"$\Delta m$ [kg]",
    "dx_m": r"$\Delta x$ [m]",
    "dy_m": r"$\Delta y$ [m]",
    "dvz_mps": r"$\Delta v_z$ [m/s]",
    "miss_distance_m": r"miss [m]",
}
#: The quantities of the paper's Tables 2 and 3.
TABLE_QUANTITIES = ("fuel_used_kg", "dx_m", "dy_m", "dvz_mps")
#: Paper table number of each case.
TABLE_NUMBERS = {"zero": 2, "perturbed": 3}
#: Paper figure label (and file stem) of each case's box plots.
FIGURE_NAMES = {"zero": "landingDispersion_0aP", "perturbed": "landingDispersion_aP"}
#: File stem of the touchdown dispersion in the xy plane (not in the paper).
XY_FIGURE = "landingDispersion_xy"
#: Each case in words.
CASE_TEXT = {"zero": "a_p = 0", "perturbed": "a_p != 0"}


#: Which runs the statistics are over: "safe" (status landed) or "all" (every run that did not fail).
SELECTIONS = ("safe", "all")
#: Each selection in words, for the tables' notes.
SELECTION_TEXT = {"safe": "the runs that landed safely", "all": "every run that did not fail"}


def _check_selection(name: str, value: str) -> str:
    if value not in SELECTIONS:
        raise ConfigError(f"{name} = {value!r} is unknown; choose one of {list(SELECTIONS)} (safe: status landed)")
    return value


def select_runs(rows: Sequence[RunRow], runs: str = "safe") -> list[RunRow]:
    """The rows the statistics are over: ``"safe"``, status landed; ``"all"``, every status but failed.

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (:mod:`mss_casadi.campaign.store`).
    runs : {"safe", "all"}, optional
        The selection (:func:`select_runs`), default "safe".

    Returns
    -------
    list of RunRow

    Raises
    ------
    ConfigError
        ``runs`` is not one of :data:`SELECTIONS`.
    """
    if _check_selection("runs", runs) == "safe":
        return [r for r in rows if r.status == LANDED]
    return [r for r in rows if r.status != FAILED]


def outcome_counts(rows: Sequence[RunRow]) -> dict[str, int]:
    """Number of rows of each outcome, in :data:`~mss_casadi.status.FLIGHT_OUTCOMES` order (unknown ones after).

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (:mod:`mss_casadi.campaign.store`).

    Returns
    -------
    dict of str to int
    """
    counts = {o: 0 for o in FLIGHT_OUTCOMES}
    for r in rows:
        counts[r.status] = counts.get(r.status, 0) + 1
    return counts


def reclassify(rows: Sequence[RunRow], limits) -> list[RunRow]:
    """The rows with status and reason under other touchdown ``limits``, from their stored numbers.

    Nothing is run again: the limits only classify. Failed runs and timeouts keep theirs.

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (:mod:`mss_casadi.campaign.store`).
    limits : TouchdownLimits
        The touchdown limits (a :class:`~mss_casadi.model.config.TouchdownLimits`).

    Returns
    -------
    list of RunRow
        Copies of the rows with the new ``status`` and ``reason``.
    """
    out = []
    for r in rows:
        end = LANDED if r.status in TOUCHDOWN_OUTCOMES else r.status
        status, reason = classify_flight(
            end,
            r.reason,
            terrain_violated=bool(r.terrain_violated),
            limits=limits,
            min_terrain_clearance_m=r.min_terrain_clearance_m,
            final_velocity_mps=r.final_velocity_mps,
            horizontal_miss_m=r.horizontal_miss_m,
        )
        out.append(replace(r, status=status, reason=reason))
    return out


def row_value(row: RunRow, quantity: str) -> float:
    """One quantity of a stored row.

    Parameters
    ----------
    row : RunRow
        A stored row.
    quantity : str
        One of :data:`QUANTITIES` (or any field of the row).

    Returns
    -------
    float
    """
    if quantity == "dx_m":
        return row.final_position_m[0]
    if quantity == "dy_m":
        return row.final_position_m[1]
    if quantity == "dvz_mps":
        return row.final_velocity_mps[2]
    return getattr(row, quantity)


def mean_sd(x: np.ndarray) -> dict:
    """``{"mean", "sd"}`` of a sample (sd with ddof = 1; NaN where undefined: no values, or one for sd).

    Parameters
    ----------
    x : numpy.ndarray
        The sample.

    Returns
    -------
    dict
    """
    if x.size == 0:
        return {"mean": math.nan, "sd": math.nan}
    return {"mean": float(np.mean(x)), "sd": float(np.std(x, ddof=1)) if x.size > 1 else math.nan}


def law_statistics(rows: Sequence[RunRow], runs: str = "safe") -> dict:
    """Statistics of the rows of one law and case (the inner dict of the ``--json`` layout).

    Mean and sd of each quantity over :func:`select_runs` (``runs``: "safe" or "all"), ``used`` of
    them; ``outcomes`` counts every row by outcome; ``terrain_hits`` the rows that did not fail with a
    terrain contact; ``failures`` the failed rows; ``runs`` all rows.

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows of one law and case.
    runs : {"safe", "all"}, optional
        The selection (:func:`select_runs`), default "safe".

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        ``runs`` is not one of :data:`SELECTIONS`.
    """
    used = select_runs(rows, runs)
    values = {q: np.array([row_value(r, q) for r in used], dtype=float) for q in QUANTITIES}
    hits = int(sum(bool(r.terrain_violated) for r in rows if r.status != FAILED))
    return statistics_from(values, outcome_counts(rows), hits)


def statistics_from(values: dict, outcomes: dict[str, int], terrain_hits: int) -> dict:
    """:func:`law_statistics` from its parts (also built by the store's SQL pass, :mod:`mss_casadi.campaign.storestats`).

    Parameters
    ----------
    values, outcomes, terrain_hits
        Each of :data:`QUANTITIES` over the selected runs in index order (arrays); the count of each outcome
        over all the runs (:func:`outcome_counts`); the runs that did not fail with a terrain contact.
    """
    out: dict = {q: mean_sd(values[q]) for q in QUANTITIES}
    out.update(
        terrain_hits=int(terrain_hits),
        failures=outcomes.get(FAILED, 0),
        runs=sum(outcomes.values()),
        used=len(values[QUANTITIES[0]]),
        outcomes=outcomes,
    )
    return out


@dataclass(frozen=True)
class PairedTest:
    """Paired one-sided t-test of fuel used, law ``a`` > law ``b``.

    Attributes
    ----------
    t : float
        The t statistic.
    p : float
        Its one-sided p-value.
    n : int
        Number of pairs.
    mean_difference_kg : float
        Mean of fuel(a) - fuel(b) over the pairs [kg].
    """

    t: float
    p: float
    n: int
    mean_difference_kg: float
    pairs: str = "safe"
    """The pairs it is over: "safe" (both runs landed safely) or "all" (neither run failed)."""


#: Each choice of pairs in words.
_PAIRS_TEXT = {"safe": "pairs where both landed safely", "all": "pairs where neither run failed"}


def _fuel_by_index(rows: Sequence[RunRow], law: str, case: str, pairs: str) -> dict[int, float]:
    sel = select_runs([r for r in rows if r.law == law and r.case == case], pairs)
    return {r.idx: r.fuel_used_kg for r in sel}


def paired_fuel_ttest(
    rows: Sequence[RunRow], case: str = "zero", a: str = "aug-osg", b: str = "mss-otalg", pairs: str = "safe"
) -> PairedTest | None:
    """Paired t-test, H1: fuel(a) > fuel(b), over the initial states where both runs are in the selection ``pairs``.

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (:mod:`mss_casadi.campaign.store`).
    case : str, optional
        The case: "zero" (a_p = 0, the default) or "perturbed".
    a : str, optional
        Law of H1's larger fuel, default "aug-osg".
    b : str, optional
        The other law, default "mss-otalg".
    pairs : {"safe", "all"}, optional
        "safe" (default): both landed safely; "all": neither failed.

    Returns
    -------
    PairedTest or None
        None with fewer than two pairs.

    Raises
    ------
    ConfigError
        ``pairs`` is not one of :data:`SELECTIONS`.
    """
    _check_selection("pairs", pairs)
    return paired_test_from(_fuel_by_index(rows, a, case, pairs), _fuel_by_index(rows, b, case, pairs), pairs)


def paired_test_from(fa: dict[int, float], fb: dict[int, float], pairs: str = "safe") -> PairedTest | None:
    """:func:`paired_fuel_ttest` from each law's fuel by index, ``fa`` H1's larger (None under two common indices).

    Parameters
    ----------
    fa, fb, pairs
        Fuel of law ``a`` and of law ``b`` by initial-state index; the selection they are over ("safe", "all").
    """
    idx = sorted(set(fa) & set(fb))
    if len(idx) < 2:
        return None
    from scipy import stats as sps  # here: scipy.stats takes 0.3 s to import (mss-casadi --help imports this module)

    xa = np.array([fa[i] for i in idx])
    xb = np.array([fb[i] for i in idx])
    res = sps.ttest_rel(xa, xb, alternative="greater")
    return PairedTest(
        t=float(res.statistic), p=float(res.pvalue), n=len(idx), mean_difference_kg=float(np.mean(xa - xb)), pairs=pairs
    )


def small_sample_note(states: int) -> str:
    """What to put beside the paper's t when the t-test comes from ``states`` initial states.

    "" from :data:`~mss_casadi.model.published.PAPER_MC_STATES` (300) on, else that so few states cannot be compared
    with the paper's t (at a fixed mean/sd of the paired differences t grows like sqrt(n); the paper's
    effect scaled to ``states`` is given).

    Parameters
    ----------
    states : int
        Initial states of the campaign.

    Returns
    -------
    str
    """
    if states >= PAPER_MC_STATES:
        return ""
    at_n = PAPER_T_STAT * math.sqrt(states / PAPER_MC_STATES)
    return (
        f" — a run of {states} states is too few to compare with the paper's t from {PAPER_MC_STATES} "
        f"(at a fixed effect t grows like √n: the paper's effect would give t ≈ {at_n:.1f} with {states} states)"
    )


def paired_test_line(test: PairedTest | None, case: str, states: int | None = None) -> str:
    """The t-test of one case in one line, as printed and under each table.

    With the paper's t for a_p = 0 and :func:`small_sample_note` of ``states``.

    Parameters
    ----------
    test : PairedTest or None
        The test (:func:`paired_fuel_ttest`); None: not available.
    case : str
        The case: "zero" (Table 2) or "perturbed" (Table 3).
    states : int or None, optional
        The campaign's initial states; None: the test's pairs.

    Returns
    -------
    str
    """
    if test is None:
        return "paired t-test (H1: fuel of aug. OSG > MSS-OTALG): not available (needs two pairs of both laws)"
    paper = f" (paper: t = {PAPER_T_STAT}){small_sample_note(states or test.n)}" if case == "zero" else ""
    return (
        f"paired t-test (H1: fuel of aug. OSG > MSS-OTALG): t = {test.t:.2f}, p = {test.p:.3g}, n = {test.n} "
        f"{_PAIRS_TEXT[test.pairs]}, mean difference {test.mean_difference_kg:.2f} kg{paper}"
    )


def campaign_statistics(
    rows: Sequence[RunRow], laws: Sequence[str] | None = None, cases: Sequence[str] | None = None, runs: str = "safe"
) -> dict:
    """The ``--json`` layout: ``{"runs": runs, "cases": {case: {law: stats}}, "t_stat_fuel_aug_osg_vs_mss": T,
    "t_stat_fuel_aug_osg_vs_mss_all_pairs": T_all}``.

    Statistics over :func:`select_runs` (``runs``); T is the paired t statistic of the a_p = 0 case over
    the same selection of pairs, T_all over the pairs where neither run failed (None when it cannot be
    formed).

    Parameters
    ----------
    rows : sequence of RunRow
        Stored rows (:mod:`mss_casadi.campaign.store`).
    laws : sequence of str or None, optional
        Laws to include; None: those of the rows, in order of appearance.
    cases : sequence of str or None, optional
        Cases to include; None: those of the rows.
    runs : {"safe", "all"}, optional
        The selection (:func:`select_runs`), default "safe".

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        ``runs`` is not one of :data:`SELECTIONS`.
    """
    _check_selection("runs", runs)
    laws = list(laws) if laws is not None else list(dict.fromkeys(r.law for r in rows))
    cases = list(cases) if cases is not None else list(dict.fromkeys(r.case for r in rows))
    out: dict = {"runs": runs, "cases": {}}
    for case in cases:
        out["cases"][case] = {
            law: law_statistics([r for r in rows if r.case == case and r.law == law], runs) for law in laws
        }
    for key, pairs in (("t_stat_fuel_aug_osg_vs_mss", runs), ("t_stat_fuel_aug_osg_vs_mss_all_pairs", "all")):
        test = paired_fuel_ttest(rows, "zero", pairs=pairs)
        out[key] = test.t if test else None
    return out


# ------------------------------------------------------------------ tables
def _fmt(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    ax = abs(x)
    if ax != 0 and (ax < 1e-2 or ax >= 1e5):
        return f"{x:.2e}"
    return f"{x:.2f}"


def _cell(ms) -> str:
    return f"{_fmt(ms[0])} ({_fmt(ms[1])})" if ms else "–"


def _table_rows(stats: dict, case: str):
    for law, st in stats["cases"][case].items():
        paper = PAPER_TABLES.get(case, {}).get(law, {})
        yield law, st, paper


def outcome_text(counts: dict[str, int]) -> str:
    """The non-zero outcome counts in words, e.g. "57 landed, 3 terrain" (the tables' outcome column).

    Parameters
    ----------
    counts : dict of str to int
        Count of each outcome (:func:`outcome_counts`).

    Returns
    -------
    str
        "-" when every count is zero.
    """
    return ", ".join(f"{n} {o}" for o, n in counts.items() if n) or "-"


def table_note(stats: dict) -> str:
    """What the tables' means are over, in one sentence (under each table).

    Parameters
    ----------
    stats : dict
        The statistics of :func:`campaign_statistics`.

    Returns
    -------
    str
    """
    runs = stats.get("runs", "safe")
    return (
        f"Mean (sd) over {SELECTION_TEXT[runs]} (used); the outcome column counts every run "
        f'(docs/getting-started.md, "Outcomes of a flight").'
    )


def table_markdown(stats: dict, case: str, labels: dict | None = None) -> str:
    """Table 2 (case "zero") or 3 ("perturbed"): measured mean (sd) next to the paper's, in Markdown.

    Parameters
    ----------
    stats : dict
        The statistics of :func:`campaign_statistics`.
    case : str
        The case: "zero" (Table 2) or "perturbed" (Table 3).
    labels : dict or None, optional
        Label of each law by name (e.g. :func:`~mss_casadi.laws.registry.law_labels`); None: the names.

    Returns
    -------
    str
    """
    labels = labels or {}
    head = ["law"]
    for q in TABLE_QUANTITIES:
        head += [QUANTITY_LABELS[q], "paper"]
    head += ["runs", "used", "outcomes"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for law, st, paper in _table_rows(stats, case):
        cells = [labels.get(law, law)]
        for q in TABLE_QUANTITIES:
            cells += [_cell((st[q]["mean"], st[q]["sd"])), _cell(paper.get(q))]
        cells += [str(st["runs"]), str(st["used"]), outcome_text(st["outcomes"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table_latex(stats: dict, case: str, labels: dict | None = None) -> str:
    """The same table as a LaTeX tabular (measured and paper, mean (sd)).

    Parameters
    ----------
    stats : dict
        The statistics of :func:`campaign_statistics`.
    case : str
        The case: "zero" (Table 2) or "perturbed" (Table 3).
    labels : dict or None, optional
        Label of each law by name (e.g. :func:`~mss_casadi.laws.registry.law_labels`); None: the names.

    Returns
    -------
    str
    """
    labels = labels or {}
    n = TABLE_NUMBERS.get(case, "")
    cols = "l" + "rr" * len(TABLE_QUANTITIES) + "rrl"
    head = ["Guidance law"]
    for q in TABLE_QUANTITIES:
        head += [_LATEX_LABELS[q], "paper"]
    head += ["runs", "used", "outcomes"]
    out = [
        f"% Table {n} of the paper ({CASE_TEXT.get(case, case)}): mean (sd), measured and published",
        f"% {table_note(stats)}",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\hline",
        " & ".join(head) + r" \\",
        r"\hline",
    ]
    for law, st, paper in _table_rows(stats, case):
        cells = [labels.get(law, law)]
        for q in TABLE_QUANTITIES:
            cells += [_cell((st[q]["mean"], st[q]["sd"])), _cell(paper.get(q))]
        cells += [str(st["runs"]), str(st["used"]), outcome_text(st["outcomes"])]
        out.append(" & ".join(c.replace("–", "--") for c in cells) + r" \\")
    out += [r"\hline", r"\end{tabular}"]
    return "\n".join(out) + "\n"


def table_csv(stats: dict, case: str) -> str:
    """Long-format CSV: one line per law and quantity, measured and paper values at full precision.

    Mean and sd over ``used`` runs (``selection``: "safe" or "all"); ``n_<outcome>`` counts each outcome.

    Parameters
    ----------
    stats : dict
        The statistics of :func:`campaign_statistics`.
    case : str
        The case: "zero" (Table 2) or "perturbed" (Table 3).

    Returns
    -------
    str
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    outcomes = [f"n_{o}" for o in FLIGHT_OUTCOMES]
    w.writerow(
        [
            "case",
            "law",
            "quantity",
            "mean",
            "sd",
            "paper_mean",
            "paper_sd",
            "runs",
            "terrain_hits",
            "failures",
            "selection",
            "used",
            *outcomes,
        ]
    )
    for law, st, paper in _table_rows(stats, case):
        counts = [st["outcomes"].get(o, 0) for o in FLIGHT_OUTCOMES]
        for q in QUANTITIES:
            pm, ps = paper.get(q, ("", ""))
            w.writerow(
                [
                    case,
                    law,
                    q,
                    repr(st[q]["mean"]),
                    repr(st[q]["sd"]),
                    pm,
                    ps,
                    st["runs"],
                    st["terrain_hits"],
                    st["failures"],
                    stats.get("runs", "safe"),
                    st["used"],
                    *counts,
                ]
            )
    return buf.getvalue()
