"""Fuel against the final time from one initial state: every law's closed loop and the convex optimum.

The evidence behind ``t_f = "auto"`` (:mod:`mss_casadi.lcvx.autotf`, issue 13 part 3): for each law the fuel of
the rule's disturbance-free flight (:func:`mss_casadi.lcvx.autotf.fly`) on a grid of final times, with which of
them are safe; the fuel-optimal convex reference at the same times (fixed t_f,
:meth:`mss_casadi.lcvx.LCVXProblem.solve`) and with the final time free; the minimum feasible t_f; each law's
auto choice and its fuel at the scenario's fixed t_f. :func:`tf_curves` computes it,
:func:`mss_casadi.plotting.tfcurves.plot_tf_curves` draws it (``gap_tf_curves``, written by ``mss-casadi gap
--tf auto``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mss_casadi.lcvx.autotf import auto_tf, fly
from mss_casadi.model.config import Config

__all__ = ["DEFAULT_TIMES", "tf_curves"]

#: Final times of the curves, as multiples of the minimum feasible t_f (then clipped to at most 120 s).
DEFAULT_TIMES = tuple(np.round(np.geomspace(1.02, 4.3, 24), 4))


def tf_curves(
    cfg: Config,
    laws: Sequence[str],
    *,
    fixed_tf: float | None = None,
    n_nodes: int = 100,
    times: Sequence[float] | None = None,
) -> dict:
    """Fuel against t_f from ``cfg``'s initial state for every law and for the convex optimum (JSON-able).

    Parameters
    ----------
    cfg : Config
        The configuration (initial state, model; ``scenario.t_f`` is not used).
    laws : sequence of str
        Registered law names.
    fixed_tf : float or None, optional
        The fixed final time the auto choice is compared with [s]; None: ``cfg``'s t_f, or 100 s for
        ``"auto"``.
    n_nodes : int, optional
        Intervals of the convex reference (default 100).
    times : sequence of float or None, optional
        Final times of the curves [s]; None: :data:`DEFAULT_TIMES` x t_min, at most 120 s.

    Returns
    -------
    dict
        ``times_s``, ``t_min_s``, ``optimum`` (``fuel_kg`` per time, NaN where infeasible; ``free_tf_s``,
        ``free_fuel_kg``) and ``laws``: per law ``fuel_kg`` and ``safe`` per time, ``auto_tf_s``,
        ``auto_fuel_kg``, ``fixed_tf_s``, ``fixed_fuel_kg``.
    """
    from mss_casadi.lcvx.formulation import LCVXProblem

    sc = cfg.scenario
    fixed = float(fixed_tf if fixed_tf is not None else (100.0 if isinstance(sc.t_f, str) else sc.t_f))
    prob = LCVXProblem(cfg.vehicle, cfg.planet, n_nodes=n_nodes)
    free = prob.solve_free_tf(sc.r0, sc.v0, cfg.vehicle.m0, verify=False)
    t_min = float(free.tf_search.get("tf_min_s", math.nan)) if free.tf_search else math.nan
    if times is None:
        times = sorted({min(round(t_min * f, 2), 120.0) for f in DEFAULT_TIMES} | {fixed})
    times = [float(t) for t in times]
    opt = []
    for t in times:
        r = prob.solve(sc.r0, sc.v0, cfg.vehicle.m0, t, verify=False)
        opt.append(r.fuel_used_kg if r.ok else math.nan)
    out = {
        "times_s": times,
        "t_min_s": t_min,
        "fixed_tf_s": fixed,
        "optimum": {
            "fuel_kg": opt,
            "free_tf_s": free.tf_s if free.ok else math.nan,
            "free_fuel_kg": free.fuel_used_kg if free.ok else math.nan,
        },
        "laws": {},
    }
    for law in laws:
        flights = fly(law, cfg, times)
        choice = auto_tf(law, cfg)
        ((fuel_fixed, _),) = fly(law, cfg, [fixed])
        out["laws"][law] = {
            "fuel_kg": [f for f, _ in flights],
            "safe": [s for _, s in flights],
            "auto_tf_s": choice.t_f_s,
            "auto_fuel_kg": choice.fuel_kg,
            "auto_safe": choice.safe,
            "fixed_tf_s": fixed,
            "fixed_fuel_kg": fuel_fixed,
        }
    return out
