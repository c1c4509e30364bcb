"""lcvx-mpc over a Monte Carlo campaign: does it land every state whose reference is feasible with the margin?

    python studies/mpc_safety.py [--seed S] [--n N] [--references figures/gap_runs.csv] [--out results/]

Runs (or resumes, from results/montecarlo-<campaign id>.sqlite) the ``--n``-state campaign of ``lcvx-mpc`` in
both cases, classifies every state by its reference with the case's disturbance margin
(:mod:`mss_casadi.analyses.mpcsafety`: 0.95 T_max for a_p = 0, 0.665 T_max for a_p != 0; the classes are kept
in ``<out>/mpc_safety_classes_seed<S>.json`` so a second call only reads them) and writes
``<out>/mpc_safety_seed<S>.md``: per case the runs, the states feasible with the margin, the runs not landed
safely among them (named) and among the others (named), how the runs from the states infeasible with the margin
were planned to land (the record's ``landing_plan``, and a count of every run's) and the mean gap to the fixed-t_f optimum. The optima are the
gap study's fixed-t_f references (:func:`mss_casadi.analyses.gap.references.state_references`, t_f = 100 s,
N = 100, the exact terrain): read from a ``--references`` CSV of the gap study (``ref_fixed_kg``;
``figures/gap_runs.csv`` is seed 0's), else solved here and kept in ``<out>/mpc_safety_refs_seed<S>.json``.
Also ``<out>/mpc_controller_seed<S>.md``: the re-plan counts and solve times (the Monte Carlo study's
controller table).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mss_casadi.analyses.gap.references import GapConfig, state_references
from mss_casadi.analyses.mpcsafety import disturbance_margin, margin_classes
from mss_casadi.campaign.controllerstats import controller_statistics, controller_table_markdown
from mss_casadi.campaign.spec import CampaignConfig
from mss_casadi.model.config import Config
from mss_casadi.status import LANDED, OPTIMAL
from mss_casadi.studies import montecarlo

LAW = "lcvx-mpc"


def _classes(cfg, states, path: Path) -> dict:
    """{case: {index: record}}, computed once and kept in ``path``."""
    if path.exists():
        return {c: {int(k): v for k, v in d.items()} for c, d in json.loads(path.read_text()).items()}
    out = {}
    for case in ("zero", "perturbed"):
        recs = margin_classes(cfg, states, case == "perturbed", progress=True)
        out[case] = {r["index"]: r for r in recs}
    path.write_text(json.dumps(out, indent=1))
    return out


def _references(path: str | None, cc: CampaignConfig, states, keep: Path) -> dict:
    """{(case, index): fixed-t_f optimum [kg]}: of a gap study's runs CSV at ``path``, else solved (kept in ``keep``)."""
    if path:
        with open(path, newline="") as f:
            rows = csv.DictReader(f)
            return {(r["case"], int(r["idx"])): float(r["ref_fixed_kg"]) for r in rows if int(r["idx"]) >= 0}
    found = {int(k): v for k, v in json.loads(keep.read_text()).items()} if keep.exists() else {}
    gcfg = GapConfig(campaign=cc)
    for s in tqdm([s for s in states if s.index not in found], desc="fixed-t_f optima", unit="state", file=sys.stderr):
        ref = state_references(gcfg, s.r0, s.v0, kinds=("fixed",))["fixed"]
        found[s.index] = ref["fuel_used_kg"] if ref["status"] == OPTIMAL else None
        keep.write_text(json.dumps(found, indent=1))  # each as it is solved: an interrupted pass keeps them
    return {(case, i): f for i, f in found.items() if f is not None for case in ("zero", "perturbed")}


def _landing_plan(row) -> str:
    """The run record's ``landing_plan`` (``LCVXMPC.landing_plan``); "-" for a record without one."""
    return json.loads(row.controller_stats or "{}").get("landing_plan", "-")


def _case_line(cfg, case: str, rows, cls: dict, refs: dict) -> str:
    """The table's line of one case: runs, margin classes, unsafe runs by class, the gap to the fixed-t_f optima."""
    bad = [r for r in rows if r.status != LANDED]
    bad_feasible = [f"{r.idx} ({r.status}, {r.final_velocity_mps[2]:.1f} m/s)" for r in bad if cls[r.idx]["feasible"]]
    bad_other = [f"{r.idx} ({r.status})" for r in bad if not cls[r.idx]["feasible"]]
    by_idx = {r.idx: r for r in rows}
    infeasible = [f"{i} ({_landing_plan(by_idx[i])})" for i in sorted(i for i, c in cls.items() if not c["feasible"])]
    gaps = [r.fuel_used_kg / refs[case, r.idx] - 1 for r in rows if r.status == LANDED and (case, r.idx) in refs]
    gap = f"{100 * np.mean(gaps):+.2f} % ({len(gaps)} safe landings)" if gaps else "no references"
    return (
        f"| {case} | {disturbance_margin(cfg, case == 'perturbed'):.3f} T_max | {len(rows)} | "
        f"{len(rows) - sum(not cls[r.idx]['feasible'] for r in rows)} | {len(bad_feasible)}: "
        f"{', '.join(bad_feasible) or '-'} | {len(bad_other)}: {', '.join(bad_other) or '-'} | "
        f"{len(infeasible)}: {', '.join(infeasible) or '-'} | {gap} |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--references", help="a gap study's runs CSV of the same seed and n (ref_fixed_kg per state)")
    ap.add_argument("--out", default="results")
    ap.add_argument("--workers", type=int)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = Config()
    cc = CampaignConfig(n=args.n, seed=args.seed, laws=(LAW,))
    store = Path("results") / f"montecarlo-{cc.campaign_id}.sqlite"
    study = montecarlo.run(cfg, n=args.n, seed=args.seed, laws=(LAW,), store=store, workers=args.workers, progress=True)
    states = study.campaign.states
    classes = _classes(cfg, states, out / f"mpc_safety_classes_seed{args.seed}.json")
    refs = _references(args.references, cc, states, out / f"mpc_safety_refs_seed{args.seed}.json")
    lines = [f"## lcvx-mpc, {args.n} states of seed {args.seed}: safe landings against the margin classes\n"]
    lines.append(
        "| case | margin | runs | feasible with the margin | not landed safely (feasible) | "
        "not landed safely (infeasible) | infeasible states (landing plan) | mean gap to the fixed-t_f optimum |"
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    plans = {}
    for case in ("zero", "perturbed"):
        rows = [r for r in study.campaign.rows if r.case == case and r.law == LAW]
        lines.append(_case_line(cfg, case, rows, classes[case], refs))
        plans[case] = Counter(_landing_plan(r) for r in rows)
    kinds = sorted({k for c in plans.values() for k in c})
    lines += ["", "Landing plans (the run record's `landing_plan`):", ""]
    lines += ["| case | " + " | ".join(kinds) + " |", "|---|" + "---|" * len(kinds)]
    lines += [f"| {case} | " + " | ".join(str(c[k]) for k in kinds) + " |" for case, c in plans.items()]
    text = "\n".join(lines) + "\n"
    path = out / f"mpc_safety_seed{args.seed}.md"
    path.write_text(text)
    table = controller_table_markdown(controller_statistics(study.campaign.rows), {LAW: "LCVX-MPC"})
    (out / f"mpc_controller_seed{args.seed}.md").write_text(table)
    print(text)
    print(f"written: {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
