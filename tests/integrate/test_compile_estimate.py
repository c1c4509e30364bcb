"""The "compiling N models (first run only, about M s)" line's estimate (mss_casadi.integrate.compiled)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from mss_casadi.integrate.compiled import _SECONDS_PER_CHAR, _SECONDS_PER_DATA_CHAR, _estimate_s, _source_chars


def _interpolant_source(n: int) -> str:
    """The generated C source of a function with an n x n bilinear table (an elevation map's form)."""
    g = np.linspace(0.0, 1.0, n)
    table = ca.interpolant("t", "linear", [g, g], np.random.default_rng(0).random(n * n))
    p = ca.SX.sym("p", 2)
    cg = ca.CodeGenerator("f.c", {"with_header": False})
    cg.add(ca.Function("f", [p], [table(p) * 2.0]))
    return cg.dump()


def test_a_maps_table_counts_as_data_and_the_code_as_code():
    src = _interpolant_source(200)
    code, data = _source_chars(src)
    assert code + data == len(src)
    assert data > 0.9 * len(src)  # 40,000 values: almost all of the source
    assert code > 1000  # the interpolation routines stay code


def test_the_estimate_weighs_a_table_at_the_data_rate():
    """A 200 x 200 table costs at the data rate: its estimate is far below the code rate's on the same length."""
    src = _interpolant_source(200)
    est = _estimate_s([("f", src, None)], 1)
    assert est < 0.2 * len(src) * _SECONDS_PER_CHAR
    code, data = _source_chars(src)
    assert est == code * _SECONDS_PER_CHAR + data * _SECONDS_PER_DATA_CHAR
    assert _estimate_s([("f", src, None)] * 2, 2) == est  # two jobs on two cores: the same time
