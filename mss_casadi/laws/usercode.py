"""Running a user law's code: its prints go to stderr, its ``SystemExit`` and ``KeyboardInterrupt`` are its errors.

A user law is code that runs inside the harness: at import, when it is built (``NAME(cfg)``, a controller's
``reset()``) and, for a controller, at every guidance update in flight. :class:`law_code` wraps each of those calls:

* ``sys.stdout`` is ``sys.stderr`` while the law's code runs, so its ``print`` cannot corrupt a command's
  output on stdout (``--json``); campaign pool workers send all their stdout to stderr
  (:mod:`mss_casadi.campaign.executor`);
* a ``SystemExit`` (``sys.exit`` in the law) or a ``KeyboardInterrupt`` that no Ctrl-C caused, raised by the
  law's code, becomes a :class:`LawExit` (an ordinary ``Exception``): the law's error, reported as any other
  exception of the law (a failed run with the reason; a one-line error in ``simulate``). A Ctrl-C of the user
  while the law's code runs stays a ``KeyboardInterrupt`` (the SIGINT handler counts the signals it sees).
  :class:`~mss_casadi.errors.RunTimeLimit` (a campaign's per-run time limit) passes through.
"""

from __future__ import annotations

import _signal
import signal
import sys
import threading

from mss_casadi.errors import RunTimeLimit

__all__ = ["LawExit", "law_code", "raised"]


class LawExit(Exception):
    """A law's code raised ``SystemExit``, a ``KeyboardInterrupt`` no Ctrl-C caused, or another ``BaseException``.

    Parameters
    ----------
    original : BaseException
        What the law's code raised (kept as ``original``; the message is :func:`raised` of it).
    """

    def __init__(self, original: BaseException) -> None:
        self.original = original
        super().__init__(raised(original))


def raised(exc: BaseException) -> str:
    """``"<type>: <message>"`` of what a law's code raised (the original of a :class:`LawExit`).

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        E.g. ``"SystemExit: 3"``, ``"ValueError: no model of a_p"``.
    """
    if isinstance(exc, LawExit):
        exc = exc.original
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


class _Sigint:
    """SIGINTs seen while a law's code runs (a ``KeyboardInterrupt`` with none seen is the law's own)."""

    seen = 0

    @classmethod
    def wrap(cls, old):
        def handler(signum, frame):
            cls.seen += 1
            old(signum, frame)

        handler.mss_casadi_counts = True  # type: ignore[attr-defined]
        return handler


def _counting_sigint():
    """Install the counting SIGINT handler around a callable one (main thread only); returns what to restore."""
    if threading.current_thread() is not threading.main_thread():
        return None  # signals are delivered to the main thread: a KeyboardInterrupt here is the law's own
    old = _signal.getsignal(signal.SIGINT)  # _signal's: signal.getsignal's enum conversion costs 100 times more
    if not callable(old) or getattr(old, "mss_casadi_counts", False):
        return None  # SIG_IGN (a pool worker), SIG_DFL, or counted already (nested)
    _signal.signal(signal.SIGINT, _Sigint.wrap(old))
    return old


class law_code:  # noqa: N801 - used as a function: ``with law_code():``
    """Run a law's code (``with law_code(): ...``): prints to stderr; ``SystemExit`` and its own
    ``KeyboardInterrupt`` as :class:`LawExit`.

    Raises
    ------
    LawExit
        The law's code raised ``SystemExit``, a ``KeyboardInterrupt`` that no SIGINT caused, or another
        ``BaseException`` that is not an ``Exception`` (other exceptions pass through unchanged, as do
        :class:`~mss_casadi.errors.RunTimeLimit` and a Ctrl-C's ``KeyboardInterrupt``).
    """

    __slots__ = ("seen", "old", "stdout")

    def __enter__(self) -> None:
        self.seen = _Sigint.seen
        self.old = _counting_sigint()
        self.stdout = sys.stdout if sys.stdout is not sys.stderr else None  # None: nested, or another thread's
        if self.stdout is not None:
            sys.stdout = sys.stderr

    def __exit__(self, kind, exc, tb) -> None:  # None: never swallows an exception
        if self.stdout is not None:  # first: no signal handler can run before it (statements without a call)
            sys.stdout = self.stdout
        if self.old is not None:
            _signal.signal(signal.SIGINT, self.old)
        if exc is None or isinstance(exc, (Exception, RunTimeLimit, GeneratorExit)):
            return
        if isinstance(exc, KeyboardInterrupt) and _Sigint.seen != self.seen:
            return  # a SIGINT came while the law's code ran: the user's Ctrl-C
        raise LawExit(exc) from None  # SystemExit, the law's own KeyboardInterrupt or BaseException
