"""Guidance laws as CasADi functions with one common signature.

Every law is built by :func:`guidance_function` into a :class:`casadi.Function`
``law(t, r, v, m) -> (a_cmd, zem_zev, divert, sliding, s1, s2, Phi, p, d)``:

``a_cmd``
    commanded thrust acceleration (gravity compensation included);
``zem_zev``
    the landing term (6/t_go^2) ZEM - (2/t_go) ZEV of eq. (classical_acc);
``divert``
    the terrain term: p t_go^2/12 of eq. (aOptimal) (OTALG, MSS-OTALG), the
    Zhang altitude penalty (aug. OSG), zero for OGL;
``sliding``
    the sliding term -Phi sat(s/eps) (zero for OGL and OTALG);
``s1, s2``
    the sliding variables of eq. (surf2New) (s2 with the law's Lambda; 2 for
    aug. OSG and, as a diagnostic, for the laws without sliding);
``Phi``
    the per-axis sliding gain; ``p``, ``d``: divert term and barrier distances.

Laws (labels of ``mss-otalg.tex``):

* ``ogl``: eq. (classical_acc), ZEM/ZEV of eq. (zeroeffort);
* ``otalg``: eq. (aOptimal);
* ``mss-otalg``: eq. (accMain) in its consistent form
  a_c = a_OTALG - Phi sat(s2 / eps), the gain of eq. (phi_i_FINAL)
  (README, deviation 1: a_OTALG already compensates gravity, so the
  literal "- g" of eq. (accMain) is not applied; ``literal_gravity=True``
  builds the literal form for the symbolic checks);
* ``aug-osg``: the reconstructed augmented optimal sliding guidance
  (README, deviation 11).
"""

from __future__ import annotations

import functools

import casadi as ca

from .barriers import barrier_distances, divert_term, vertical_barrier
from .config import Config
from .errors import ConfigError

__all__ = [
    "LAWS",
    "OUTPUTS",
    "time_to_go",
    "zero_effort_miss",
    "zero_effort_velocity",
    "zem_zev_acceleration",
    "sliding_surfaces",
    "sliding_gain",
    "saturation",
    "zhang_altitude_penalty",
    "guidance_expressions",
    "guidance_function",
    "check_law",
]

#: Names of the guidance laws, in the order used by tables and plots.
LAWS = ("mss-otalg", "aug-osg", "otalg", "ogl")

#: Output names of every guidance function.
OUTPUTS = ("a_cmd", "zem_zev", "divert", "sliding", "s1", "s2", "Phi", "p", "d")


def check_law(name: str) -> str:
    """Return ``name`` if it is a known law, else raise a :class:`ConfigError`."""
    if name not in LAWS:
        raise ConfigError(f"unknown guidance law {name!r}; choose one of {list(LAWS)}")
    return name


def time_to_go(t, t_f, t_go_min):
    """t_go = t_f - t (eq. classical_acc), floored at t_go_min (README, deviation 8)."""
    return ca.fmax(t_f - t, t_go_min)


def zero_effort_miss(r, v, g, t_go, r_f=0.0):
    """ZEM of eq. (zeroeffort): r_f - (r + v t_go + g t_go^2 / 2)."""
    return r_f - (r + v * t_go + 0.5 * g * t_go**2)


def zero_effort_velocity(v, g, t_go, v_f=0.0):
    """ZEV of eq. (zeroeffort): v_f - (v + g t_go)."""
    return v_f - (v + g * t_go)


def zem_zev_acceleration(r, v, g, t_go):
    """(6 / t_go^2) ZEM - (2 / t_go) ZEV, eq. (classical_acc)."""
    return 6.0 / t_go**2 * zero_effort_miss(r, v, g, t_go) - 2.0 / t_go * zero_effort_velocity(v, g, t_go)


def sliding_surfaces(r, v, t_go, Lambda):
    """s1 = r - r_f and s2 = v + (Lambda / t_go) r, eqs. (surf2) and (surf2New) with r_f = v_f = 0."""
    return r, v + Lambda / t_go * r


def sliding_gain(p, t_go, k1, k2, a_pmax):
    """Phi_i = k1 |p_i| t_go^2 / 12 + k2 a_pmax, eq. (phi_i_FINAL)."""
    return k1 * ca.fabs(p) * t_go**2 / 12.0 + k2 * a_pmax


def saturation(s, eps):
    """sat(s / eps): the boundary-layer replacement of sgn(s) (Sec. 5.1)."""
    return ca.fmin(ca.fmax(s / eps, -1.0), 1.0)


def zhang_altitude_penalty(h, t_go, c, d):
    """Zhang et al. (2017) eq. (28): c (h^2 - u) t_go^2 / (24 (h^2 + u)^2), u = d^2 / 3.

    ``h`` is the height above the vertical barrier (README, deviation 11).
    """
    u = d * d / 3.0
    return c * (h * h - u) * t_go**2 / (24.0 * (h * h + u) ** 2)


def guidance_expressions(law: str, cfg: Config, t, r, v, m, *, literal_gravity: bool = False) -> dict:
    """Symbolic outputs of ``law`` at (t, r, v, m), a dict keyed by :data:`OUTPUTS`."""
    check_law(law)
    g = ca.DM(cfg.planet.gravity)
    t_go = time_to_go(t, cfg.scenario.t_f, cfg.simulation.t_go_min)
    zz = zem_zev_acceleration(r, v, g, t_go)
    d = barrier_distances(r, cfg.terrain, cfg.barrier)
    b = cfg.barrier
    p = divert_term(d, ca.DM(b.l1), ca.DM(b.l2), ca.DM(b.l3))
    zero = ca.DM.zeros(3)
    Lambda = cfg.mss.Lambda if law == "mss-otalg" else 2.0
    s1, s2 = sliding_surfaces(r, v, t_go, Lambda)
    divert, sliding, Phi = zero, zero, zero
    if law in ("otalg", "mss-otalg"):
        divert = p * t_go**2 / 12.0
    if law == "mss-otalg":
        Phi = sliding_gain(p, t_go, cfg.mss.k1, cfg.mss.k2, cfg.a_pmax)
        sliding = -Phi * saturation(s2, cfg.mss.eps)
    if law == "aug-osg":
        osg = cfg.aug_osg
        h = r[2] - vertical_barrier(r, cfg.terrain, cfg.barrier)
        divert = ca.vertcat(0.0, 0.0, zhang_altitude_penalty(h, t_go, osg.c, osg.d))
        Phi = ca.DM.ones(3) * osg.phi
        sliding = -Phi * saturation(s2, osg.eps)
    a_cmd = zz + divert + sliding
    if literal_gravity:
        a_cmd = a_cmd - g
    return dict(a_cmd=a_cmd, zem_zev=zz, divert=divert, sliding=sliding, s1=s1, s2=s2, Phi=Phi, p=p, d=d)


@functools.lru_cache(maxsize=64)
def guidance_function(law: str, cfg: Config, literal_gravity: bool = False) -> ca.Function:
    """The law as ``casadi.Function(t, r, v, m) -> OUTPUTS`` (SX, cached per configuration)."""
    t = ca.SX.sym("t")
    r = ca.SX.sym("r", 3)
    v = ca.SX.sym("v", 3)
    m = ca.SX.sym("m")
    out = guidance_expressions(law, cfg, t, r, v, m, literal_gravity=literal_gravity)
    return ca.Function(
        law.replace("-", "_"), [t, r, v, m], [out[k] for k in OUTPUTS], ["t", "r", "v", "m"], list(OUTPUTS)
    )
