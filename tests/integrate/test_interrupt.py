"""One Ctrl-C stops a flight even inside one long CVODES call (issue 26, item 3; mss_casadi.integrate.interrupt).

A throttle floor of 30,999 N (above the weight m0 g = 7,070 N; the CLI refuses it, the library flies it) keeps
one CVODES call busy for minutes. Before ``interruptible`` a SIGINT sent 8 s into such a flight was still
unanswered 52 s later (the process had to be killed); now the ``KeyboardInterrupt`` comes within the poll step.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading

import pytest

from mss_casadi.integrate.interrupt import interruptible

SCRIPT = textwrap.dedent(
    """
    import os, signal, threading, time
    from mss_casadi.integrate.simulate import simulate
    from mss_casadi.model.config import Config

    cfg = Config().with_(vehicle={"thrust_min_n": 30999.0})
    sent = []

    def kick():
        time.sleep(4.0)
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=kick, daemon=True).start()
    try:
        simulate("mss-otalg", cfg)
        print("finished")
    except KeyboardInterrupt:
        print(f"interrupted after {time.monotonic() - sent[0]:.3f} s")
    """
)


def test_one_sigint_stops_a_long_cvodes_call():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=90)
    line = out.stdout.strip()
    assert line.startswith("interrupted after"), (line, out.stderr[-2000:])
    # 0.05 s poll step; 2 s allows for a loaded machine (without the helper thread: no answer within 52 s)
    assert float(line.split()[2]) < 2.0


def test_returns_the_value_and_raises_what_the_call_raises():
    assert interruptible(divmod, 7, 2) == (3, 1)
    with pytest.raises(ZeroDivisionError):
        interruptible(divmod, 1, 0)


def test_runs_directly_outside_the_main_thread():
    seen = []
    t = threading.Thread(target=lambda: seen.append(interruptible(threading.current_thread)))
    t.start()
    t.join()
    assert seen == [t]  # the calling thread itself, not the helper thread
