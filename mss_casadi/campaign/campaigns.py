"""Monte Carlo campaigns of Sec. 5.3 (Tables 2 and 3, Figs. landingDispersion_0aP and _aP).

A campaign runs the same ``n`` initial states with every law under a_p = 0 ("zero") and a_p != 0 ("perturbed"),
stores one row per run in SQLite as each run finishes (:mod:`mss_casadi.campaign.store`) and resumes where it stopped.

Initial states (Table 1 of the paper) and the exclusion rule that redraws, never silently, the draws no law could
land from: :mod:`mss_casadi.campaign.states` (drawn lazily, so a campaign of any ``n`` starts at once).

Seeds: from the campaign seed ``S``, :class:`numpy.random.SeedSequence` with spawn key (0,) drives the initial-state
draws, and key (1, i) gives run ``i``'s thrust-error seed; run ``i`` uses the same seed with every law and in both
cases (common random numbers, so law-to-law differences are paired).

Executors (same rows, bit for bit, whichever runs them; :mod:`mss_casadi.campaign.executor`): ``workers=0`` in-process;
``workers=W`` a local process pool (default: all cores); a Dask scheduler address runs the same tasks on a
``distributed`` cluster. :func:`run_stored` runs campaigns that share one sample into one store file (one campaign
here, the grid points of :mod:`mss_casadi.analyses.sweep`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from mss_casadi.campaign.executor import (
    SCHEDULER_TIMEOUT_S,
    RunTimeLimitError,
    check_workers,
    error_text,
    limited,
    raise_if_interrupted,
    run_tasks,
    scheduler_client,
)
from mss_casadi.campaign.rows import RunRow, failed_row, run_config, summary_row
from mss_casadi.campaign.states import InitialState, LazySample, Rejection
from mss_casadi.campaign.store import RunStore
from mss_casadi.integrate.fastsim import DEFAULT_BATCH, simulate_many
from mss_casadi.integrate.simulate import simulate
from mss_casadi.laws.userlaws import ensure_laws
from mss_casadi.validate import integer

__all__ = ["CampaignResult", "Executed", "StoredRuns", "Task", "run_chunk", "plan_tasks", "run_stored", "run_campaign"]

from mss_casadi.campaign.spec import CampaignConfig


# ------------------------------------------------------------------ tasks
@dataclass(frozen=True)
class Task:
    """One unit of work: some initial states of one law and case (it runs itself: :meth:`run`)."""

    ccfg: CampaignConfig
    """The campaign."""
    law: str
    """The law's name."""
    case: str
    """The case: "zero" or "perturbed"."""
    states: tuple[InitialState, ...]
    """The initial states to run."""

    def run(self) -> list[RunRow]:
        """The task's rows, in any process; a run that raises is a failed row with the reason."""
        return _run_task_safely(self)

    def failed_rows(self, reason: str, wall: float) -> list[RunRow]:
        """A failed row with ``reason`` for every state of the task (e.g. a task the executor lost)."""
        return [failed_row(self.ccfg, self.law, self.case, st, reason, wall) for st in self.states]


def run_chunk(task: Task) -> list[RunRow]:
    """Run a task (in any process) and return its rows; a run that raises is a failed row with the reason.

    Parameters
    ----------
    task : Task
        The task.

    Returns
    -------
    list of RunRow
        One store row per state of the task.
    """
    ccfg, law, case = task.ccfg, task.law, task.case
    ensure_laws((law,), ccfg.law_sources)  # a worker process re-loads a user law from its source
    cfgs = [run_config(ccfg, st, case, law) for st in task.states]  # law: resolves t_f = "auto"
    if ccfg.integrator == "fast":
        try:  # a batch of n runs is given the time limit of n runs
            summaries = limited(
                lambda: simulate_many(law, cfgs, steps_per_period=ccfg.steps_per_period, batch=len(cfgs)),
                len(cfgs),
                "the run" if len(cfgs) == 1 else f"the batch of {len(cfgs)} runs",
            )
            return [summary_row(ccfg, law, case, st, s) for st, s in zip(task.states, summaries)]
        except Exception:  # isolate the failing run: a run's result does not depend on its batch
            raise_if_interrupted()
            if len(cfgs) == 1:
                raise
            return [row for st in task.states for row in _run_task_safely(Task(ccfg, law, case, (st,)))]
    rows = []
    for st, c in zip(task.states, cfgs):
        t0 = time.perf_counter()
        try:
            rows.append(summary_row(ccfg, law, case, st, limited(lambda c=c: simulate(law, c)).summary))
        except Exception as exc:  # recorded, the campaign goes on
            _raise_if_interrupted(exc)
            rows.append(failed_row(ccfg, law, case, st, error_text(exc), time.perf_counter() - t0))
    return rows


def _run_task_safely(task: Task) -> list[RunRow]:
    t0 = time.perf_counter()
    try:
        return run_chunk(task)
    except Exception as exc:
        _raise_if_interrupted(exc)
        return task.failed_rows(error_text(exc), (time.perf_counter() - t0) / max(1, len(task.states)))


def _raise_if_interrupted(exc: Exception) -> None:
    """After a failed run: KeyboardInterrupt if a Ctrl-C is pending (the error may be CasADi's form of it), unless
    the run outlived its time limit (a failure of its own, recorded)."""
    if not isinstance(exc, RunTimeLimitError):
        raise_if_interrupted()


def plan_tasks(
    ccfg: CampaignConfig, states: Sequence[InitialState], done: set[tuple[str, str, int]], chunk: int
) -> list[Task]:
    """Tasks for the runs not in ``done`` ((law, case, index) triples), ``chunk`` states each.

    Parameters
    ----------
    ccfg : CampaignConfig
        The campaign.
    states : sequence of InitialState
        Its initial states.
    done : set of tuple
        The (law, case, index) triples already stored.
    chunk : int
        States per task.

    Returns
    -------
    list of Task
    """
    return list(_tasks([ccfg], states, {ccfg.campaign_id: done}, chunk))


def _tasks(
    campaigns: Sequence[CampaignConfig],
    states: Iterable[InitialState],
    done: dict[str, set[tuple[str, str, int]]],
    chunk: int,
    claim: Callable[[CampaignConfig, list[tuple[str, str, int]]], set] | None = None,
) -> Iterator[Task]:
    """Tasks of up to ``chunk`` runs of one law and case for the runs not in ``done`` (by campaign id), made
    as ``states`` are drawn. ``claim(campaign, keys)`` gives the keys of a task this process may run (the
    others are stored or claimed by another process): a task holds only those."""
    buffers: dict[tuple[int, str, str], list[InitialState]] = {}

    def task(key: tuple[int, str, str]) -> Task | None:
        i, case, law = key
        todo, buffers[key] = buffers[key], []
        if claim is not None:
            mine = claim(campaigns[i], [(law, case, st.index) for st in todo])
            todo = [st for st in todo if (law, case, st.index) in mine]
        return Task(campaigns[i], law, case, tuple(todo)) if todo else None

    for st in states:
        for i, cc in enumerate(campaigns):
            for case in cc.cases if st.index < cc.n else ():
                for law in cc.laws:
                    if (law, case, st.index) not in done[cc.campaign_id]:
                        key = (i, case, law)
                        buffers.setdefault(key, []).append(st)
                        if len(buffers[key]) == chunk and (t := task(key)):
                            yield t
    for key in list(buffers):
        if buffers[key] and (t := task(key)):
            yield t


# --------------------------------------------------------------- running
@dataclass(kw_only=True)
class Executed:
    """What a run of stored campaigns computed: the fields every campaign-like result ends with."""

    executed: int
    """Runs computed by this call (the others were already stored)."""
    wall_time_s: float
    """Wall time of the call [s]."""
    store_path: Path | None = None
    """The store file (None: the rows were kept in memory)."""


@dataclass
class StoredRuns(Executed):
    """What :func:`run_stored` did: the shared sample, each campaign's stored rows, the runs computed."""

    states: list[InitialState]
    """The shared sample's initial states."""
    rejected: list[Rejection]
    """The draws the exclusion rule rejected on the way."""
    rows: list
    """Stored rows of each campaign's selection (laws x cases x first n states), sorted, in campaign order (or,
    with ``collect``, what it made of each campaign's store)."""


#: Seconds between looks at the store while another process runs claimed runs.
WAIT_POLL_S = 0.5


def _runs(cc: CampaignConfig) -> int:
    return cc.n * len(cc.laws) * len(cc.cases)


def _wait_for_others(
    campaigns: Sequence[CampaignConfig], stores: dict[str, RunStore], desc: str, progress: bool
) -> bool:
    """Wait while runs of the selection are claimed by other running processes. False: every run is
    stored; True: some are neither stored nor claimed (their process ended first): run them here."""
    bar = None
    try:
        while True:
            missing = claimed = 0
            owners: set[str] = set()
            for cc in campaigns:
                stored, others = stores[cc.campaign_id].selection_status(cc.laws, cc.cases, cc.n)
                missing += _runs(cc) - stored
                claimed += sum(others.values())
                owners |= set(others)
            if missing == 0 or missing > claimed:
                return missing > 0
            if bar is None:
                bar = tqdm(
                    total=missing,
                    desc=f"{desc}: waiting for runs of process {', '.join(sorted(owners))}",
                    unit="run",
                    file=sys.stderr,
                    disable=not progress,
                )
            bar.update(bar.total - missing - bar.n)
            time.sleep(WAIT_POLL_S)
    finally:
        if bar is not None:
            bar.close()


def run_stored(
    campaigns: Sequence[CampaignConfig],
    store_path: str | Path | None = None,
    *,
    multi: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    default_chunk: int = DEFAULT_BATCH,
    progress: bool = True,
    scheduler_timeout: float = SCHEDULER_TIMEOUT_S,
    desc: str = "montecarlo",
    collect: Callable[[RunStore, CampaignConfig], object] | None = None,
    **postfix,
) -> StoredRuns:
    """Run (or resume) campaigns of one sample into one store file, all tasks through one executor.

    The campaigns share the seed, dispersion, ``n`` and scenario of ``campaigns[0]`` (they may differ in the model,
    e.g. a law's gains), so the initial states are drawn once; campaigns with the same id share one
    :class:`~mss_casadi.campaign.store.RunStore`. Runs are claimed in the store as their tasks are made
    (:meth:`RunStore.claim <mss_casadi.campaign.store.RunStore.claim>`): a second process on the same store runs only the
    runs nobody has claimed, then waits for the runs the other process claimed (taking them over if it ends before
    storing them), so no run is computed twice and both processes end with every row.

    Parameters
    ----------
    campaigns, store_path, multi
        The campaigns; the store file (None: in memory); ``multi``: a file of several campaigns, the sweep's.
    workers, scheduler, chunk, default_chunk, progress, scheduler_timeout, desc, collect, **postfix
        As :func:`run_campaign`; ``chunk`` defaults to ``default_chunk``; ``desc`` and ``postfix`` label the bar;
        ``rows`` holds ``collect(store, campaign)`` of each campaign (None: its rows).
    """
    workers = check_workers(workers)
    if chunk is not None:
        chunk = integer("chunk", chunk, 1, f"must be an integer >= 1 (runs per task); e.g. {default_chunk}")
    chunk = chunk or default_chunk
    wall0 = time.perf_counter()
    opened = _OpenStores()
    sample = None
    with scheduler_client(scheduler, scheduler_timeout) as client:
        try:
            opened.open(campaigns, store_path, multi)
            # the sample depends on the seed, the dispersion and the scenario, never on the gains: draw it once
            sample = LazySample(campaigns[0], opened.record)
            _run_passes(
                campaigns,
                opened,
                sample,
                chunk,
                workers=workers,
                client=client,
                desc=desc,
                progress=progress,
                **postfix,
            )
            rows = [(collect or _selection_rows)(opened.stores[cc.campaign_id], cc) for cc in campaigns]
        finally:
            if sample is not None:
                sample.flush()
            for st in opened.stores.values():
                st.close()
    return StoredRuns(
        sample.states,
        sample.rejected,
        rows,
        executed=opened.executed,
        wall_time_s=time.perf_counter() - wall0,
        store_path=Path(store_path) if store_path else None,
    )


@dataclass
class _OpenStores:
    """The stores of a :func:`run_stored` call by campaign id, with the runs it stored and left to others."""

    stores: dict[str, RunStore] = field(default_factory=dict)
    """The open stores, by campaign id."""
    executed: int = 0
    """Runs computed and stored by this call."""
    skipped: int = 0
    """Runs of the current pass claimed by another process."""

    def open(self, campaigns: Sequence[CampaignConfig], store_path: str | Path | None, multi: bool) -> None:
        """Open one store per campaign id (those opened before a failure stay here, to be closed)."""
        for cc in campaigns:
            if cc.campaign_id not in self.stores:
                self.stores[cc.campaign_id] = RunStore(store_path, cc, multi=multi)

    def store_rows(self, rows: list[RunRow]) -> None:
        """Store a task's rows in their campaign's store."""
        if rows:
            self.stores[rows[0].campaign_id].add_rows(rows)
            self.executed += len(rows)

    def claim(self, cc: CampaignConfig, keys: list[tuple[str, str, int]]) -> set:
        """The keys of ``cc`` this process claims; the others (claimed elsewhere) count as skipped."""
        mine = self.stores[cc.campaign_id].claim(keys)
        self.skipped += len(keys) - len(mine)
        return mine

    def record(self, rejected: list[Rejection]) -> None:
        """Record the exclusion rule's rejections in every store."""
        for st in self.stores.values():
            st.record_rejections(rejected)


def _run_passes(
    campaigns: Sequence[CampaignConfig],
    opened: _OpenStores,
    sample: LazySample,
    chunk: int,
    *,
    workers: int,
    client,
    desc: str,
    progress: bool,
    **postfix,
) -> None:
    """Run the unstored runs a pass at a time, until none is left or another process stores the rest."""
    stores = opened.stores
    while True:  # a pass; then, if another process left claimed runs unstored, another
        done = {cid: st.done_keys() for cid, st in stores.items()}
        todo = sum(_runs(cc) - len(_selected(done[cc.campaign_id], cc)) for cc in campaigns)
        before, opened.skipped = opened.executed, 0
        run_tasks(
            _tasks(campaigns, sample, done, chunk, opened.claim),
            opened.store_rows,
            workers=workers,
            client=client,
            total=todo,
            desc=desc,
            progress=progress,
            left_to_others=lambda: opened.skipped,  # read late on purpose: the count so far
            **postfix,
        )
        if opened.executed == before and opened.skipped == 0:
            break
        if not _wait_for_others(campaigns, stores, desc, progress):
            break


def _selection_rows(store: RunStore, cc: CampaignConfig) -> list[RunRow]:
    return store.rows(laws=cc.laws, cases=cc.cases, n=cc.n)


def _selected(keys: set[tuple[str, str, int]], cc: CampaignConfig) -> set[tuple[str, str, int]]:
    """The keys of ``cc``'s selection (its laws, cases and first n states)."""
    return {k for k in keys if k[0] in cc.laws and k[1] in cc.cases and k[2] < cc.n}


@dataclass
class CampaignResult(Executed):
    """A campaign's sample and stored rows; ``executed``, ``wall_time_s``, ``store_path`` as in :class:`Executed`."""

    config: CampaignConfig
    """The campaign."""
    states: list[InitialState]
    """Its initial states."""
    rejected: list[Rejection]
    """The draws the exclusion rule rejected on the way."""
    rows: list[RunRow] | None
    """All stored rows of the campaign's selection (laws x cases x first n states), sorted (None with ``collect``)."""
    collected: object = None
    """What ``collect`` made of the store (:func:`run_campaign`); None without it."""


def run_campaign(
    ccfg: CampaignConfig,
    store_path: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: bool = True,
    scheduler_timeout: float = SCHEDULER_TIMEOUT_S,
    collect: Callable[[RunStore, CampaignConfig], object] | None = None,
) -> CampaignResult:
    """Run (or resume) a campaign; rows go to ``store_path`` as each task finishes.

    Parameters
    ----------
    ccfg : CampaignConfig
        The campaign.
    store_path : str or Path or None, optional
        The store file; None keeps the rows in memory only.
    workers, scheduler, chunk, progress, scheduler_timeout
        ``workers``: 0 runs in this process, W >= 1 a pool of W processes (default all cores); ``scheduler``: a Dask
        scheduler address (then ``workers`` is ignored), ``scheduler_timeout`` the seconds to wait for it (default 5);
        ``chunk``: runs per task (default 32 with the fast integrator, 4 with CVODES); ``progress``: the progress bar.
    collect : callable or None, optional
        ``collect(store, ccfg)``, called with the open store after the runs, gives ``collected``, and no row is
        read back (``rows`` is None): statistics of a campaign of any size (:mod:`mss_casadi.campaign.storestats`).
        None (default): ``rows`` holds every row of the selection.

    Returns
    -------
    CampaignResult
        The campaign, its initial states, the rejected draws and the rows (or what ``collect`` made of them).

    Examples
    --------
    Two initial states of Table 1's dispersion, one law, the unperturbed case, in this process and in memory:

    >>> from mss_casadi.campaign.spec import CampaignConfig
    >>> ccfg = CampaignConfig(n=2, laws=("mss-otalg",), cases=("zero",))
    >>> res = run_campaign(ccfg, None, workers=0, progress=False)
    >>> [(row.idx, row.status, round(row.fuel_used_kg, 1)) for row in res.rows]
    [(0, 'landed', 367.9), (1, 'landed', 379.7)]
    """
    done = run_stored(
        [ccfg],
        store_path,
        workers=workers,
        scheduler=scheduler,
        chunk=chunk,
        default_chunk=DEFAULT_BATCH if ccfg.integrator == "fast" else 4,
        progress=progress,
        scheduler_timeout=scheduler_timeout,
        collect=collect,
    )
    return CampaignResult(
        config=ccfg,
        states=done.states,
        rejected=done.rejected,
        rows=None if collect else done.rows[0],
        collected=done.rows[0] if collect else None,
        executed=done.executed,
        wall_time_s=done.wall_time_s,
        store_path=done.store_path,
    )
