"""The compiler's optimisation level (mss_casadi.integrate.compiled): the same arithmetic at every level, and a
bad level refused with its fix.

The level was lowered from -O2 to -O1 to compile faster; without fast-math and FMA contraction the level must not
change a bit of any result, so a function compiled at -O1 and at -O2 is evaluated on the same inputs and compared
bit for bit.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mss_casadi.errors import ConfigError
from mss_casadi.integrate import compiled
from mss_casadi.laws.registry import guidance_function
from mss_casadi.model.config import Config

pytestmark = pytest.mark.skipif(not compiled.compiled_available(), reason="no C compiler")


def _compiled_at(level: str, monkeypatch, tmp_path) -> ca.Function:
    monkeypatch.setenv(compiled.OPT_LEVEL_ENV, level)
    monkeypatch.setenv("MSS_CASADI_CACHE", str(tmp_path))
    monkeypatch.setenv("MSS_CASADI_QUIET", "1")
    g = guidance_function("mss-otalg", Config())  # MSS-OTALG's command: sqrt, powers, tanh, divisions
    ins = g.mx_in()
    fun, ok = compiled.compile_function(ca.Function("guide_flags", ins, g.call(ins)))
    assert ok
    return fun


def test_levels_1_and_2_give_the_same_bits(monkeypatch, tmp_path):
    f1 = _compiled_at("1", monkeypatch, tmp_path)
    f2 = _compiled_at("2", monkeypatch, tmp_path)
    assert len(list(tmp_path.glob("guide_flags_*.so"))) == 2  # one library per level, side by side
    rng = np.random.default_rng(0)
    for _ in range(200):
        t = rng.uniform(0.0, 90.0)
        r = rng.uniform([-2000, -2000, 10], [2000, 2000, 3000])
        v = rng.uniform(-80.0, 80.0, 3)
        m = rng.uniform(1600.0, 1905.0)
        out1, out2 = f1(t, r, v, m), f2(t, r, v, m)  # the command and its terms, 9 outputs
        for a1, a2 in zip(out1, out2):
            a1, a2 = np.array(a1), np.array(a2)
            assert np.all(np.isfinite(a1)) and a1.tobytes() == a2.tobytes()


@pytest.mark.parametrize("level", ["4", "-O2", "fast"])
def test_a_bad_level_is_refused_with_the_fix(monkeypatch, level):
    monkeypatch.setenv(compiled.OPT_LEVEL_ENV, level)
    with pytest.raises(ConfigError, match=r"give 0, 1, 2 or 3"):
        compiled._cflags()


def test_unset_is_level_1(monkeypatch):
    monkeypatch.delenv(compiled.OPT_LEVEL_ENV, raising=False)
    assert compiled._cflags()[0] == "-O1"
