"""Long CasADi calls that one Ctrl-C stops: the call runs in a helper thread while the main thread waits.

A CVODES call is C++ code: Python's SIGINT handler runs only between bytecodes, so a Ctrl-C pressed during one
call waits for it to return, and one interval of a flight that cannot land (a throttle floor above the weight,
say) can take minutes (``simulation.max_steps`` = 100,000 steps). CasADi releases the GIL while it evaluates, so
:func:`interruptible` runs the call in a daemon thread and waits for it in the main thread, where the signal
handler runs (it waits in steps of 50 ms, since the signal may reach the helper thread): the
``KeyboardInterrupt`` is raised in the caller within about 0.1 s. The abandoned call
finishes in its thread (its result is dropped; the thread is not waited for at exit), and the next call gets a new
thread. Outside the main thread (pool and Dask workers, whose Ctrl-C rule is the campaign's) the call runs
directly.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["interruptible"]

T = TypeVar("T")


class _Worker:
    """One daemon thread running the calls given to it, one at a time."""

    def __init__(self) -> None:
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._loop, name="mss-casadi-cvodes", daemon=True).start()

    def _loop(self) -> None:
        while True:
            fn, args, kwargs, reply = self.jobs.get()
            if fn is None:  # abandoned after an interrupt: the thread ends
                return
            try:
                reply.put((True, fn(*args, **kwargs)))
            except BaseException as exc:  # handed to the caller as raised
                reply.put((False, exc))


#: Longest wait [s] of the main thread between two looks at a pending Ctrl-C (the reply wakes it at once).
_POLL_S = 0.05

_worker: _Worker | None = None
_lock = threading.Lock()


def interruptible(fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``fn(*args, **kwargs)``, stopped by one Ctrl-C: in the main thread, run in a helper thread and waited for.

    Parameters
    ----------
    fn : callable
        The call, e.g. a CasADi function whose evaluation releases the GIL.
    *args, **kwargs
        Its arguments.

    Returns
    -------
    object
        What ``fn`` returns.

    Raises
    ------
    KeyboardInterrupt
        At a Ctrl-C while ``fn`` runs (``fn`` is abandoned; it finishes in its thread and its result is dropped).
    BaseException
        Whatever ``fn`` raises.
    """
    global _worker
    if threading.current_thread() is not threading.main_thread():
        return fn(*args, **kwargs)
    with _lock:
        if _worker is None:
            _worker = _Worker()
        worker = _worker
    reply: queue.SimpleQueue = queue.SimpleQueue()
    worker.jobs.put((fn, args, kwargs, reply))
    try:
        while True:  # SIGINT may reach the helper thread, which leaves a blocking get asleep: wait in short steps
            try:
                ok, value = reply.get(timeout=_POLL_S)
                break
            except queue.Empty:
                continue  # back in the interpreter loop: a pending Ctrl-C raises here
    except BaseException:
        with _lock:  # the worker is busy with the abandoned call: the next call gets a new thread
            if _worker is worker:
                _worker = None
        worker.jobs.put((None, None, None, None))
        raise
    if ok:
        return value
    raise value
