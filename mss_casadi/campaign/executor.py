"""Executors of campaign-like work: in this process, in a spawn process pool, or on a Dask cluster.

A *task* is any picklable object; by default a task runs itself (its method
``run()`` returns its result, a list of rows), so the campaign's tasks
(:class:`mss_casadi.campaign.campaigns.Task`) need no runner, and any other study hands
:func:`execute` a picklable module-level function ``run(task)`` instead (the
gap study's references). The same tasks give the same results, bit for bit,
whichever executor runs them:

* ``workers=0``: one after another in this process;
* ``workers=W``: a spawn pool of up to W processes (default: all cores; a
  single task runs in this process); workers that die are replaced and their
  tasks rerun, up to three times;
* ``client``: a ``distributed.Client`` (:func:`connect_scheduler`); tasks that
  run themselves only, a task Dask loses gives ``task.failed_rows(reason)``.

Ctrl-C while the results are read finishes the task at hand (its result is
delivered and stored by the caller), then stops, saying so on stderr; a second
Ctrl-C stops at once. :func:`run_tasks` adds the caller's store and one
progress bar. A Dask cluster left with no workers is said on stderr (the
campaign waits for one).

Each campaign run has a wall-clock time limit (:func:`time_limit`, default
:data:`RUN_TIME_LIMIT_S`, :func:`set_run_time_limit`): a run that outlives it
(a law in an endless loop) is a failed run saying so. Pool workers send their
stdout to stderr: the program's output on stdout is the parent's alone.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import itertools
import logging
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import closing, contextmanager, suppress

from mss_casadi.errors import ConfigError, RunTimeLimit
from mss_casadi.status import FAILED
from mss_casadi.validate import integer, positive

__all__ = [
    "SCHEDULER_TIMEOUT_S",
    "RUN_TIME_LIMIT_S",
    "FIRST_CTRL_C",
    "RunTimeLimitError",
    "set_run_time_limit",
    "run_time_limit",
    "time_limit",
    "limited",
    "run_task",
    "error_text",
    "raise_if_interrupted",
    "connect_scheduler",
    "scheduler_client",
    "default_workers",
    "check_workers",
    "pool_size",
    "execute",
    "run_tasks",
]

#: Seconds to wait for a Dask scheduler before giving up with a ConfigError.
SCHEDULER_TIMEOUT_S = 5.0
#: Seconds between a pool worker's looks at its parent (where prctl's parent-death signal is missing).
PARENT_POLL_S = 0.5
_NAN = float("nan")
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
#: Default wall-clock time limit of one campaign run [s]. Measured on 2 shared cores: the slowest built-in run is
#: lcvx-mpc-free's, 8 s with the campaign integrator (5 s with CVODES); the slowest first run of a process, the
#: campaign model's compile with an empty cache included, 27 s (mss-otalg). 300 s is 11 times that.
RUN_TIME_LIMIT_S = 300.0
#: What the first Ctrl-C of a campaign prints on stderr.
FIRST_CTRL_C = "finishing the runs in flight; Ctrl-C again to stop now"
#: Seconds between looks at a Dask cluster's workers while no result arrives.
DASK_WORKER_POLL_S = 2.0
#: Seconds between a timed-out run's repeated alarms (CasADi may turn one into an error and carry on).
_REALARM_S = 1.0
_run_limit: list[float | None] = [RUN_TIME_LIMIT_S]  # this process's per-run time limit (set_run_time_limit)
_log = logging.getLogger(__name__)
_warned: set[tuple[int, int]] = set()


def run_task(task):
    """The default runner: a task runs itself (``task.run()``).

    Parameters
    ----------
    task : Task
        Anything with a ``run()`` method, e.g. a :class:`~mss_casadi.campaign.campaigns.Task`.

    Returns
    -------
    object
        What ``task.run()`` returns (a campaign task: its rows).
    """
    return task.run()


def error_text(exc: BaseException) -> str:
    """One line (at most 500 characters) naming an exception: the reason column of a failed run.

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        ``"<type>: <message>"``, its first line, cut at 500 characters.
    """
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:500]


# ------------------------------------------------------------- Ctrl-C rule
class _Interrupt:
    """Ctrl-C during a campaign: finish the task at hand, store it, then stop (a second Ctrl-C stops at once)."""

    # CasADi polls Python's signal handlers during evaluation and turns a KeyboardInterrupt raised there into an
    # ordinary error: deferring the interrupt keeps it from being recorded as a failed run
    requested = False

    @classmethod
    def handler(cls, signum, frame):
        if cls.requested:
            raise KeyboardInterrupt
        cls.requested = True
        with suppress(Exception):  # the message must not break the campaign (a closed stderr)
            sys.stderr.write(f"\n{FIRST_CTRL_C}\n")
            sys.stderr.flush()


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C was deferred (call it where an error would be recorded)."""
    if _Interrupt.requested:
        raise KeyboardInterrupt


@contextmanager
def _deferred_interrupts():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _Interrupt.requested = False
    old = signal.signal(signal.SIGINT, _Interrupt.handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        _Interrupt.requested = False


# ------------------------------------------------------------ time limit
class RunTimeLimitError(Exception):
    """A campaign run outlived its time limit: the reason of its failed row."""


def set_run_time_limit(seconds: float | None) -> float | None:
    """Set this process's wall-clock time limit of one campaign run [s] (None: none); returns the old one.

    Pool workers get the limit of the process that starts the pool.

    Parameters
    ----------
    seconds : float or None
        A number > 0 [s]; None: no limit.

    Returns
    -------
    float or None
        The limit before.

    Raises
    ------
    ConfigError
        ``seconds`` is not a number > 0.
    """
    old = _run_limit[0]
    _run_limit[0] = None if seconds is None else positive("run time limit [s]", seconds)
    return old


def run_time_limit() -> float | None:
    """This process's wall-clock time limit of one campaign run [s] (None: none; default :data:`RUN_TIME_LIMIT_S`)."""
    return _run_limit[0]


class _Clock:
    """One :func:`time_limit` block: whether its alarm may fire (``active``) and whether it fired (``expired``)."""

    def __init__(self, seconds: float | None) -> None:
        self.seconds, self.active, self.expired = seconds, True, False
        self.timer: threading.Timer | None = None

    def fire(self, *_args) -> None:
        if self.active:
            self.expired = True
            raise RunTimeLimit(f"{self.seconds:g} s")


@contextmanager
def time_limit(seconds: float | None) -> Iterator[_Clock]:
    """A block given ``seconds`` of wall-clock time: then :class:`~mss_casadi.errors.RunTimeLimit` is raised in it,
    again every second until it ends (CasADi turns an exception raised during its evaluation into its own error).

    The main thread uses SIGALRM (an endless loop or a sleep is interrupted); another thread (a Dask worker's) an
    asynchronous exception (an endless Python loop is interrupted, a sleep in C only when it returns). The yielded
    clock's ``expired`` tells whether the limit was reached.

    Parameters
    ----------
    seconds : float or None
        The limit [s]; None: no limit.

    Yields
    ------
    _Clock
        ``expired``: the limit was reached.
    """
    clock = _Clock(seconds)
    if seconds is None:
        yield clock
        return
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
        old = signal.signal(signal.SIGALRM, clock.fire)
        signal.setitimer(signal.ITIMER_REAL, seconds, _REALARM_S)
        try:
            yield clock
        finally:
            clock.active = False
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
        return
    with _async_limit(clock, threading.get_ident()):
        yield clock


@contextmanager
def _async_limit(clock: _Clock, thread: int) -> Iterator[None]:
    """:func:`time_limit` in a thread that is not the main one: a timer raises RunTimeLimit in ``thread``."""
    lock = threading.Lock()
    set_exc = ctypes.pythonapi.PyThreadState_SetAsyncExc

    def fire() -> None:
        with lock:
            if not clock.active:
                return
            clock.expired = True
            set_exc(ctypes.c_ulong(thread), ctypes.py_object(RunTimeLimit))
            clock.timer = threading.Timer(_REALARM_S, fire)
            clock.timer.daemon = True
            clock.timer.start()

    clock.timer = threading.Timer(clock.seconds or 0.0, fire)
    clock.timer.daemon = True
    clock.timer.start()
    try:
        yield
    finally:
        with lock:
            clock.active = False
            if clock.timer is not None:
                clock.timer.cancel()
            if clock.expired:  # an exception not raised yet must not fall on the caller
                set_exc(ctypes.c_ulong(thread), None)


def limited(call: Callable[[], object], runs: int = 1, what: str = "the run"):
    """``call()`` under the time limit of ``runs`` campaign runs (:func:`run_time_limit` each).

    Parameters
    ----------
    call : callable
        The work, no arguments.
    runs : int, optional
        Runs it holds (default 1): its limit is ``runs`` times a run's.
    what : str, optional
        The work in the message (default "the run").

    Returns
    -------
    object
        What ``call()`` returns.

    Raises
    ------
    RunTimeLimitError
        The limit was reached (whatever ``call`` raised or returned after it).
    """
    limit = _run_limit[0]
    seconds = None if limit is None else limit * max(1, runs)
    try:
        with time_limit(seconds) as clock:
            out = call()
    except (Exception, RunTimeLimit):
        if not clock.expired:
            raise
        out = None
    if clock.expired:
        raise RunTimeLimitError(
            f"{what} did not finish within its time limit of {seconds:g} s (wall clock; a law in an endless loop?): "
            f"fix the law, or raise the limit (--run-time-limit SECONDS, set_run_time_limit)"
        )
    return out


def _worker_init(parent: int, limit: float | None = RUN_TIME_LIMIT_S) -> None:
    """Pool worker initializer: Ctrl-C is the parent's to handle; the worker exits when ``parent`` dies; its stdout
    (Python's and the C library's) goes to stderr; its runs have the parent's time ``limit``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _run_limit[0] = limit
    with suppress(OSError, ValueError, AttributeError):  # a law's prints must not mix with the parent's stdout
        sys.stdout.flush()
        os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    sys.stdout = sys.stderr
    if sys.platform.startswith("linux"):  # the kernel's SIGKILL when the parent dies, even inside a long CasADi call
        with suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    # everywhere: a daemon thread polls the parent pid (without workers the pool's resource tracker exits too)
    threading.Thread(target=_watch_parent, args=(parent,), name="mss-casadi-parent-watch", daemon=True).start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


# -------------------------------------------------------------- executors
def _serial(tasks: Iterable, run: Callable) -> Iterator:
    for t in tasks:
        yield run(t)


def _local(tasks: Iterable, workers: int, run: Callable) -> Iterator:
    """In this process (``workers`` 0, or a single task) or in a pool of at most ``workers`` processes, one
    per task at most: the first tasks are taken from ``tasks`` when the first result is asked for."""
    source = iter(tasks)
    head = list(itertools.islice(source, max(workers, 2) if workers else 0))
    if len(head) <= 1:
        yield from _serial(itertools.chain(head, source), run)
    else:
        yield from _pool(itertools.chain(head, source), min(workers, len(head)), run)


def _pool(tasks: Iterator, workers: int, run: Callable) -> Iterator:
    """A spawn pool of ``workers`` processes; tasks are submitted as it has room (2 per process in flight)."""
    ctx = multiprocessing.get_context("spawn")
    numbered = enumerate(tasks)
    pending: dict[int, object] = {}  # taken from ``tasks``, not finished: resubmitted after a break
    exhausted, breaks = False, 0
    while pending or not exhausted:
        ex = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(), _run_limit[0])
        )
        retry, futs, broken = list(pending), {}, False
        try:
            while True:
                while len(futs) < 2 * workers and not broken and (retry or not exhausted):
                    if retry:
                        i = retry.pop(0)
                    elif (item := next(numbered, None)) is None:
                        exhausted = True
                        break
                    else:
                        i, pending[item[0]] = item[0], item[1]
                    try:
                        futs[ex.submit(run, pending[i])] = i
                    except cf.process.BrokenProcessPool:
                        broken = True
                if not futs:
                    break
                finished, _ = cf.wait(futs, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    i = futs.pop(fut)
                    try:
                        result = fut.result()
                    except cf.process.BrokenProcessPool:
                        broken = True
                        continue
                    del pending[i]
                    yield result
        except BaseException:
            procs = list((getattr(ex, "_processes", None) or {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in procs:  # don't leave workers finishing abandoned tasks
                proc.terminate()
            raise
        ex.shutdown(wait=True, cancel_futures=True)
        if broken:
            breaks += 1
            if breaks >= 3:
                raise RuntimeError(
                    f"worker processes died {breaks} times; finished runs are stored, {len(pending)} tasks in flight "
                    f"were lost: run the same command again to resume"
                )


def _probe_scheduler(distributed, address: str, timeout: float) -> None:
    """Raise OSError or ValueError unless ``address`` parses and, for TCP, something listens there."""
    scheme, loc = distributed.comm.parse_address(address)
    if scheme in ("tcp", "tls"):
        host, port = distributed.comm.parse_host_port(loc)  # ValueError: e.g. no port
        socket.create_connection((host, port), timeout=timeout).close()


def connect_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT_S):
    """A ``distributed.Client`` for ``address``, or a ConfigError within ``timeout`` seconds.

    The address is checked (and, for TCP, a connection tried) before a client
    exists; a client whose start fails is discarded at once, so it leaves no
    background close that times out later.

    Parameters
    ----------
    address : str
        The Dask scheduler's address, e.g. ``tcp://127.0.0.1:8786``.
    timeout : float, optional
        Seconds to wait for it, default :data:`SCHEDULER_TIMEOUT_S` (5 s).

    Returns
    -------
    distributed.Client

    Raises
    ------
    ConfigError
        Dask is not installed, or no scheduler is reachable at ``address`` within ``timeout``.
    """
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            "--scheduler needs Dask: install the optional extra (pip install 'mss-casadi[dask]') or drop --scheduler"
        ) from None
    client = None
    try:
        _probe_scheduler(distributed, address, timeout)
        client = distributed.Client.__new__(distributed.Client)
        client.__init__(address, timeout=f"{timeout}s", set_as_default=False)
        return client
    except (OSError, TimeoutError, ValueError) as exc:
        if client is not None:
            _discard(client)
        raise ConfigError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s ({type(exc).__name__}: {exc}); "
            f"start one (dask scheduler) and give its address, e.g. tcp://127.0.0.1:8786, or drop --scheduler"
        ) from None


def _discard(client) -> None:
    """Stop a client whose start failed (its own ``__del__`` would wait for a close that times out)."""
    with suppress(Exception):
        client._loop_runner.stop()
    with suppress(Exception):
        client.status = "closed"


@contextmanager
def scheduler_client(address: str | None, timeout: float = SCHEDULER_TIMEOUT_S):
    """A ``distributed.Client`` for ``address`` (None: no client, yields None), closed on exit.

    Parameters
    ----------
    address : str or None
        The Dask scheduler's address; None: no client.
    timeout : float, optional
        Seconds to wait for the scheduler, default :data:`SCHEDULER_TIMEOUT_S` (5 s).

    Yields
    ------
    distributed.Client or None

    Raises
    ------
    ConfigError
        As :func:`connect_scheduler`.
    """
    client = connect_scheduler(address, timeout) if address else None
    try:
        yield client
    finally:
        if client is not None:
            client.close()


def _run_dask_task(task, limit: float | None):
    """A Dask worker's runner: ``task.run()`` under the campaign's per-run time ``limit``."""
    _run_limit[0] = limit
    return task.run()


def _dask(tasks: Iterable, client) -> Iterator[list[dict]]:
    import distributed

    try:
        threads = sum(client.nthreads().values())
    except Exception:  # an older scheduler or a lost connection: keep two tasks in flight
        threads = 1
    limit = 2 * max(1, threads)
    source = iter(tasks)
    futs: dict = {}
    flow = distributed.as_completed(loop=client.loop)
    watch = _WorkerWatch(client)

    def top_up() -> None:
        for t in itertools.islice(source, max(0, limit - len(futs))):
            fut = client.submit(_run_dask_task, t, _run_limit[0], pure=False)
            futs[fut] = t
            flow.add(fut)

    try:
        top_up()
        while not flow.is_empty():
            if not flow.has_ready():  # nothing finished: is anyone left to run the tasks?
                time.sleep(0.05)
                watch.look(len(futs))
                continue
            fut = next(flow)
            task = futs.pop(fut)
            try:
                rows = fut.result()
            except Exception as exc:  # e.g. KilledWorker after Dask's own retries: record, go on
                rows = task.failed_rows("dask: " + error_text(exc), _NAN)
            yield rows
            top_up()
    finally:
        for f in futs:
            f.cancel()


class _WorkerWatch:
    """Says on stderr, once each time it happens, that a Dask cluster has no workers left (the campaign waits)."""

    def __init__(self, client) -> None:
        self.client, self.last, self.warned = client, time.monotonic(), False

    def look(self, waiting: int) -> None:
        if time.monotonic() - self.last < DASK_WORKER_POLL_S:
            return
        self.last = time.monotonic()
        try:
            workers = len(self.client.nthreads())
        except Exception as exc:  # the scheduler is gone too
            workers, why = 0, f"cannot reach its scheduler ({error_text(exc)})"
        else:
            why = "has no workers left"
        if workers and self.warned:
            self.warned = False
            sys.stderr.write(f"the Dask cluster has {workers} worker(s) again; the campaign goes on\n")
        elif not workers and not self.warned:
            self.warned = True
            address = getattr(getattr(self.client, "scheduler", None), "address", "") or "the scheduler"
            sys.stderr.write(
                f"\nthe Dask cluster at {address} {why}: {waiting} task(s) wait for a worker; start one "
                f"(dask worker {address}) or press Ctrl-C (finished runs are stored; run the command again to resume)\n"
            )


def default_workers() -> int:
    """The cores this process may use (its CPU affinity where the platform tells it)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def check_workers(workers) -> int:
    """``workers`` (None: all cores) checked: 0 runs in this process, W >= 1 a pool of W processes.

    Parameters
    ----------
    workers : int or None
        Processes asked for; None: :func:`default_workers`.

    Returns
    -------
    int

    Raises
    ------
    ConfigError
        ``workers`` is not an integer >= 0.
    """
    if workers is None:
        return default_workers()
    return integer("workers", workers, 0, "must be 0 (in this process) or a positive number of processes")


def pool_size(workers: int) -> int:
    """Processes of a pool asked for ``workers``: at most one per core.

    CPU-bound runs gain nothing from more, and each process costs memory; a larger request is capped, with
    one warning per process.

    Parameters
    ----------
    workers : int
        Processes asked for (>= 1).

    Returns
    -------
    int
    """
    cores = default_workers()
    if workers <= cores:
        return workers
    if (workers, cores) not in _warned:
        _warned.add((workers, cores))
        _log.warning(
            "workers = %d is more than the %d cores of this machine: using %d processes", workers, cores, cores
        )
    return cores


def execute(tasks: Iterable, *, workers: int | None = None, client=None, run: Callable | None = None) -> Iterator:
    """Run ``tasks`` and yield each one's result as it finishes (in completion order).

    ``tasks`` may be a generator: tasks are taken from it as the executor has
    room. ``run`` (a picklable module-level function of one task) defaults to
    :func:`run_task`: a task runs itself (a campaign :class:`~mss_casadi.campaign.campaigns.Task`
    gives its rows, a run that raises gives a failed row with the reason).
    ``workers``: 0 runs in this process, W >= 1 a spawn pool of up to W
    processes that ignore Ctrl-C and exit with their parent (default all
    cores; at most one per core, :func:`pool_size`; a single task runs in this
    process); ``client``: a ``distributed.Client`` (tasks that run themselves
    only; a task Dask loses gives ``task.failed_rows(reason, nan)``).

    Ctrl-C while the results are read finishes the task at hand: its result is
    yielded and the next request for a result raises KeyboardInterrupt (a
    second Ctrl-C raises at once), so a caller that stores each result before
    asking for the next loses no finished task. Close the iterator (or
    exhaust it) to stop the pool or cancel the Dask futures at once.

    Parameters
    ----------
    tasks : iterable
        The tasks (a generator is fine).
    workers : int or None, optional
        0 runs in this process, W >= 1 a pool of up to W processes; None (default): all cores.
    client : distributed.Client or None, optional
        Run on this Dask client (tasks that run themselves only); default None.
    run : callable or None, optional
        Picklable module-level function of one task; None (default): :func:`run_task`.

    Yields
    ------
    object
        Each task's result, in completion order.

    Raises
    ------
    ConfigError
        ``workers`` is not an integer >= 0.
    """
    workers = check_workers(workers)
    if client is not None:
        if run is not None:
            raise ValueError("a Dask client runs campaign tasks only; leave run=None")
        stream = _dask(tasks, client)
    else:
        stream = _local(tasks, pool_size(workers) if workers else 0, run or run_task)
    return _until_interrupted(stream)


def _until_interrupted(stream: Iterator) -> Iterator:
    try:
        with _deferred_interrupts():
            for result in stream:
                yield result
                raise_if_interrupted()
    finally:
        stream.close()


def _failed_runs(rows: Sequence) -> int:
    """Rows of status failed among a campaign task's rows (:class:`~mss_casadi.campaign.rows.RunRow`)."""
    return sum(r.status == FAILED for r in rows)


def run_tasks(
    tasks: Iterable,
    store: Callable[[list], None],
    *,
    workers: int | None = None,
    client=None,
    run: Callable | None = None,
    total: int | None = None,
    desc: str = "montecarlo",
    unit: str = "run",
    failures: Callable[[list], int] | None = _failed_runs,
    progress: bool = True,
    left_to_others: Callable[[], int] | None = None,
    **postfix,
) -> int:
    """:func:`execute` ``tasks``, hand each result to ``store`` as it arrives, under one progress bar (stderr).

    Parameters
    ----------
    tasks, workers, client, run
        As :func:`execute`.
    store : callable
        Called with each result as it arrives.
    total : int or None, optional
        Runs the bar counts to (it advances by ``len(result)`` per task); None: the states of the campaign
        tasks when ``tasks`` is a sequence.
    desc, unit : str, optional
        The bar's label (default "montecarlo") and unit (default "run").
    failures : callable or None, optional
        Counts the failures of a result (default: rows with status "failed"); None: not shown.
    progress : bool, optional
        Show the bar (default True).
    left_to_others : callable or None, optional
        Counts the runs of ``total`` that another process took: the total shrinks by them.
    **postfix
        Fields shown beside the failures.

    Returns
    -------
    int
        The number of failures.
    """
    from tqdm import tqdm

    if total is None and isinstance(tasks, Sequence):
        total = sum(len(t.states) for t in tasks)
    failed = 0

    def shown() -> dict:
        return {**postfix, "failures": failed} if failures is not None else postfix

    with (
        closing(execute(tasks, workers=workers, client=client, run=run)) as stream,
        tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=not progress or total == 0) as bar,
    ):  # nothing left to run: no empty bar
        if shown():
            bar.set_postfix(**shown())
        for result in stream:
            store(result)
            if failures is not None:
                failed += failures(result)
            if left_to_others is not None and total is not None and bar.total != total - left_to_others():
                bar.total = total - left_to_others()
            bar.update(len(result))
            if shown():
                bar.set_postfix(**shown())
    return failed
