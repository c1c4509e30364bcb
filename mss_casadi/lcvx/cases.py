"""AP07's classic test case and the one-shot reference solve."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mss_casadi.model.config import Planet, Vehicle

if TYPE_CHECKING:
    from mss_casadi.lcvx.result import LCVXResult

__all__ = ["ap07_case", "solve_reference"]


def solve_reference(
    r0, v0, m0=None, tf=None, *, vehicle: Vehicle | None = None, planet: Planet | None = None, **options
) -> LCVXResult:
    """One-shot fuel-optimal reference: fixed ``tf`` [s], or free final time when ``tf is None``.

    Parameters
    ----------
    r0, v0 : array_like
        Initial position [m] and velocity [m/s], shape (3,), z up.
    m0 : float, optional
        Initial mass [kg]; default ``vehicle.m0``.
    tf : float, optional
        Final time [s]; ``None`` searches the fuel-optimal free final time
        (:meth:`LCVXProblem.solve_free_tf`).
    vehicle, planet : Vehicle, Planet, optional
        Lander and planet; defaults ``Vehicle()`` and ``Planet()``.
    **options
        Keyword arguments of :class:`LCVXProblem` (``n_nodes``, ``rho1``,
        ``terrain_mode``, ...).

    Returns
    -------
    LCVXResult
        The solve's outcome (arrays ``None`` unless optimal).

    Examples
    --------
    The fuel-optimal reference from the paper's nominal state in t_f = 100 s, on a coarse grid of 30 nodes:

    >>> res = solve_reference((1051.86, 562.15, 2459.07), (-165.0, -26.91, 9.45), 1905.0, 100.0, n_nodes=30)
    >>> res.status, round(res.fuel_used_kg)
    ('optimal', 342)
    """
    from mss_casadi.lcvx.formulation import LCVXProblem  # here: cvxpy takes 0.3 s to import (mss-casadi --help)

    prob = LCVXProblem(vehicle, planet, **options)
    if tf is None:
        return prob.solve_free_tf(r0, v0, m0)
    return prob.solve(r0, v0, m0, tf)


def ap07_case() -> dict:
    """The classic test case of AP07 (docs/reference-and-gap.md), x downrange and z up.

    Returns
    -------
    dict
        ``vehicle`` (dry mass 1505 kg, T_max = 6 x 3100 cos 27 deg),
        ``planet``, ``r0``, ``v0``, ``m0`` and ``options`` (rho1 = 0.3 T_max,
        rho2 = 0.8 T_max, alpha = 1 / (Isp g_e cos 27 deg), 4 deg glide slope) to
        pass as ``LCVXProblem(vehicle, planet, **options)``.
    """
    cant = math.radians(27.0)
    t_max = 6 * 3100.0 * math.cos(cant)
    vehicle = Vehicle(isp=225.0, t_max=t_max, m0=1905.0, dry_mass=1505.0)
    planet = Planet(g=3.7114, g_e=9.807)
    options = dict(
        rho1=0.3 * t_max, rho2=0.8 * t_max, alpha=1.0 / (225.0 * 9.807 * math.cos(cant)), glide_slope_deg=4.0
    )
    return dict(
        vehicle=vehicle, planet=planet, r0=(2000.0, 0.0, 1500.0), v0=(100.0, 0.0, -75.0), m0=1905.0, options=options
    )
