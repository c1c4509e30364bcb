"""Events between output samples: the path's lowest point, its terrain clearance, the first touchdown.

The integrators give states on a grid (CVODES: a 5 ms event grid inside each
output period; the campaign integrator: its RK4 steps). Between two grid points
t_a, t_b the position is taken as the cubic Hermite interpolant of r and v at
both ends (error O(h^4) times the fourth derivative of r: below 1e-9 m on 5 ms
pieces of these flights), and on each piece :func:`segment_minima` gives, in
closed form:

* ``zmin``: the lowest r_z of the piece (ends, and the interior minimum where v_z
  turns from negative to positive);
* ``cmin``: the smallest terrain clearance r_z - H(q), q = ||(r_x, r_y)||_inf,
  H the step under the lander (:func:`~mss_casadi.model.barriers.terrain_height`);
* ``smin``: the smallest clearance over the part of the piece above a step
  (q >= w_1); ``inf`` when the piece never is.

Because H is a step function that grows with q, the clearance is smallest
either at a piece's ends, at a crossing of a step edge (q = w_j, where the value
is r_z - h_j, the higher side), or at the interior minimum of r_z; those are
the candidates. Crossing times come from the linear interpolant of r_x, r_y; the edge test is the exact
one (the other coordinate inside the edge). A piece whose ends are both short of an edge may still go past
it and back (a graze shorter than the piece): :func:`needs_interior` flags it when the hull of the cubic's Bezier
points reaches past an edge (a cheap bound, for every piece), and on a flagged piece the largest +-r_x, +-r_y of
its Hermite cubic (:func:`_peak`, from the roots of the cubic's derivative) is tested against each edge; on such
a piece the clearance is also taken, on the step, where the path goes past the edge and where it comes back
(:func:`_excursion`: the cubic's crossings of the edge, four Newton steps from the parabola of the peak) and at
the interior minimum of r_z if it lies between them. So a contact shorter than one piece is found whether or
not a piece end lies beyond the edge (1.1e-6 m past the edge for 2.6 ms inside a 5 ms piece, in
``tests/integrate/test_events.py``). Pieces that neither cross nor graze an edge (nearly all of them) are
not refined, and their values are what they were.

Over a terrain map (``terrain.map`` set: the law flies the map's step envelope, the ground is the map,
:attr:`~mss_casadi.model.mapsite.MapSite.ground`) the clearance is r_z - h(r_x, r_y), h the map's bilinear
height relative to the site, taken at each piece's end and at :data:`MAP_POINTS` - 1 evenly spaced points inside
it, on the chord between the ends (the chord is within |a| L^2 / 8 of the Hermite path: 6e-5 m for 20 m/s^2 on
5 ms pieces), and at the interior minimum of r_z. The points are at most |v| L / MAP_POINTS apart (0.15 m at
150 m/s on 5 ms pieces), so a boulder one map cell wide (1 m on a HiRISE DTM) under the path between two
samples is seen; between two points the bilinear ground differs from its chord by at most a quarter of the
cell's twist times the points' spacing squared over the cell's area. ``smin`` is that clearance outside
the envelope's landing pad (q >= w_1). Touchdown stays r_z = z_td: the site's height plus the stop height.

:func:`locate_touchdown` finds the *first* crossing of r_z = z_td inside an
interval: it never gives up a stretch of the interval on which the Hermite
cubic of its evaluated points could still go below z_td, so a down-up-down
path is located at its first crossing.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import casadi as ca
import numpy as np

from mss_casadi.model.barriers import terrain_height
from mss_casadi.model.config import Terrain
from mss_casadi.model.mapsite import map_site
from mss_casadi.model.plant import STATE

__all__ = [
    "EVENT_DT",
    "MAP_POINTS",
    "MAP_GROUND",
    "TOUCHDOWN_TOL",
    "hermite",
    "hermite_rate",
    "point_minima",
    "needs_interior",
    "segment_minima",
    "segment_minima_function",
    "end_minima_function",
    "path_minima",
    "locate_touchdown",
]

#: Largest event-grid spacing of the CVODES simulator [s] (the campaign integrator uses its step, 5 ms).
EVENT_DT = 0.005
#: Touchdown time tolerance [s].
TOUCHDOWN_TOL = 1e-9
#: Points per piece (its end and MAP_POINTS - 1 inside) at which the clearance against a terrain map is taken.
MAP_POINTS = 5
#: Version of the contact rule against a map (part of a campaign's id over a map: a changed rule is a new campaign).
MAP_GROUND = f"map-contact-v1-{MAP_POINTS}-points"


def _ground(terrain: Terrain) -> ca.Function | None:
    """The map's ground function (flight frame, relative to the site) of a terrain with a map, else None."""
    return None if terrain.map is None else map_site(terrain).ground


# ---------------------------------------------------------------- Hermite cubic
def hermite(pa, va, pb, vb, L, s):
    """Cubic Hermite interpolant at s in [0, 1] of a piece of length L with values pa, pb and rates va, vb.

    Parameters
    ----------
    pa, va : float or casadi.SX
        Value and rate (per unit time) at the piece's start (s = 0).
    pb, vb : float or casadi.SX
        Value and rate at the piece's end (s = 1).
    L : float or casadi.SX
        Length of the piece in time [s].
    s : float or casadi.SX
        Position in the piece, in [0, 1].

    Returns
    -------
    float or casadi.SX
        The interpolant's value at ``s``.
    """
    s2 = s * s
    s3 = s2 * s
    return (2 * s3 - 3 * s2 + 1) * pa + (s3 - 2 * s2 + s) * L * va + (3 * s2 - 2 * s3) * pb + (s3 - s2) * L * vb


def hermite_rate(pa, va, pb, vb, L, s):
    """d/ds of :func:`hermite` (divide by L for the rate in time).

    Parameters
    ----------
    pa, va : float or casadi.SX
        Value and rate (per unit time) at the piece's start (s = 0).
    pb, vb : float or casadi.SX
        Value and rate at the piece's end (s = 1).
    L : float or casadi.SX
        Length of the piece in time [s].
    s : float or casadi.SX
        Position in the piece, in [0, 1].

    Returns
    -------
    float or casadi.SX
        The interpolant's derivative with respect to ``s`` at ``s``.
    """
    s2 = s * s
    return (6 * s2 - 6 * s) * pa + (3 * s2 - 4 * s + 1) * L * va + (6 * s - 6 * s2) * pb + (3 * s2 - 2 * s) * L * vb


def _interior_minimum(pa, va, pb, vb, L):
    """(s, value) of the Hermite cubic's interior minimum where the rate turns from - to + (value inf if none): the
    root of the rate's linear interpolant, refined by one Newton step."""
    has = ca.logic_and(va < 0, vb > 0)
    s = ca.if_else(has, va / ca.if_else(has, va - vb, -1.0), 0.5)
    d2 = (12 * s - 6) * pa + (6 * s - 4) * L * va + (6 - 12 * s) * pb + (6 * s - 2) * L * vb
    step = hermite_rate(pa, va, pb, vb, L, s) / ca.if_else(d2 > 0, d2, 1.0)
    s = ca.fmin(ca.fmax(ca.if_else(d2 > 0, s - step, s), 0.0), 1.0)
    return s, ca.if_else(has, hermite(pa, va, pb, vb, L, s), math.inf)


def _power(pa, va, pb, vb, L):
    """Ascending power coefficients in s of the Hermite cubic (:func:`hermite`)."""
    a, b, d = L * va, L * vb, pb - pa
    return pa, a, 3 * d - 2 * a - b, a + b - 2 * d


def _poly(c, s):
    return c[0] + s * (c[1] + s * (c[2] + s * c[3]))


def _clip01(s):
    return ca.fmin(ca.fmax(s, 0.0), 1.0)


def _peak(pa, va, pb, vb, L):
    """(s, value) of the Hermite cubic's largest value on [0, 1]: the largest of its ends and its critical points.

    The critical points are the roots of the derivative's quadratic, taken in the cancellation-free form and clipped
    to [0, 1]; the cubic's value at any s in [0, 1] is one the piece takes, so a spurious root (no real roots, a
    vanishing leading coefficient) only adds a candidate no larger than the maximum."""
    c = _power(pa, va, pb, vb, L)
    qa, qb, qc = 3 * c[3], 2 * c[2], c[1]
    root = ca.sqrt(ca.fmax(qb * qb - 4 * qa * qc, 0.0))
    half = -0.5 * (qb + ca.if_else(qb >= 0, root, -root))
    s1 = ca.if_else(qa != 0, half / ca.if_else(qa != 0, qa, 1.0), 0.0)
    s2 = ca.if_else(half != 0, qc / ca.if_else(half != 0, half, 1.0), 0.0)
    best_s, best = 0.0, pa
    for s in (1.0, _clip01(s1), _clip01(s2)):
        value = _poly(c, s)
        best_s, best = ca.if_else(value > best, s, best_s), ca.fmax(value, best)
    return best_s, best


def _excursion(pa, va, pb, vb, L, s_p, x_p, w):
    """(s_in, s_out): where the Hermite cubic, below w at both ends and x_p >= w at its peak s_p (:func:`_peak`),
    crosses w before and after s_p. From the parabola of the peak's curvature, refined by four Newton steps on each
    side's monotone stretch (the piece is below w at its ends, so each side crosses w once)."""
    c = _power(pa, va, pb, vb, L)
    curv = 2 * c[2] + 6 * c[3] * s_p  # second derivative at the peak (<= 0)
    half = ca.sqrt(2 * ca.fmax(x_p - w, 0.0) / ca.fmax(-curv, 1e-300))
    out = []
    for side, lo, hi in ((-1.0, 0.0, s_p), (1.0, s_p, 1.0)):
        s = ca.fmin(ca.fmax(s_p + side * half, lo), hi)
        for _ in range(4):
            rate = c[1] + s * (2 * c[2] + 3 * s * c[3])
            ok = side * rate < 0  # the cubic falls away from the peak on this side
            s = ca.fmin(ca.fmax(ca.if_else(ok, s - (_poly(c, s) - w) / ca.if_else(ok, rate, 1.0), s), lo), hi)
        out.append(s)
    return out[0], out[1]


def _axis_peaks(ra, va, rb, vb, L):
    """(axis, sign, (s, value)) of the largest of +r_x, -r_x, +r_y, -r_y on the piece (:func:`_peak`)."""
    return [
        (i, sign, _peak(sign * ra[i], sign * va[i], sign * rb[i], sign * vb[i], L)) for i in (0, 1) for sign in (1, -1)
    ]


def point_minima(r, terrain: Terrain):
    """(r_z, clearance, clearance over a step or inf) of one position: the values of a piece's end.

    Parameters
    ----------
    r : casadi.SX or casadi.MX
        Position (r_x, r_y, r_z) [m].
    terrain : Terrain
        The terrain model (:func:`~mss_casadi.model.barriers.terrain_height`; a terrain map's ground if it has one).

    Returns
    -------
    tuple of casadi expressions
        ``(zmin, cmin, smin)`` of the point (module docstring); ``smin`` is inf below the first step (q < w_1).
    """
    q = ca.fmax(ca.fabs(r[0]), ca.fabs(r[1]))
    ground = _ground(terrain)
    c = r[2] - (terrain_height(q, terrain) if ground is None else ground(ca.vertcat(r[0], r[1])))
    return r[2], c, ca.if_else(q >= terrain.widths[0], c, math.inf)


def _chord_minima(ra, rb, terrain: Terrain):
    """(zmin, cmin, smin) over the map points of the piece ra -> rb past its start (its end and MAP_POINTS - 1 inside)."""
    vals = [point_minima(ra + (k / MAP_POINTS) * (rb - ra), terrain) for k in range(1, MAP_POINTS + 1)]
    return tuple(functools.reduce(ca.fmin, column) for column in zip(*vals))


def needs_interior(ra, va, rb, vb, L, terrain: Terrain):
    """True when the piece's minima may lie inside it: v_z turns from - to +, the piece crosses a step edge, or
    its Hermite path may go past an edge and back with both ends short of it (a bound of its largest |r_x|, |r_y|:
    its Bezier points; :func:`segment_minima` takes the exact extremum, :func:`_peak`).

    Parameters
    ----------
    ra, va : casadi.SX or casadi.MX
        Position [m] and velocity [m/s] at the piece's start.
    rb, vb : casadi.SX or casadi.MX
        Position [m] and velocity [m/s] at the piece's end.
    L : casadi.SX or casadi.MX or float
        Length of the piece in time [s].
    terrain : Terrain
        The terrain model (its step widths).

    Returns
    -------
    casadi expression
        1 where the full :func:`segment_minima` is needed, else 0.
    """
    qa = ca.fmax(ca.fabs(ra[0]), ca.fabs(ra[1]))
    qb = ca.fmax(ca.fabs(rb[0]), ca.fabs(rb[1]))
    out = ca.logic_and(va[2] < 0, vb[2] > 0)
    if terrain.map is not None:  # a map's clearance is taken at the piece's points (_chord_minima), edges or not
        return out
    # the Hermite piece lies in the hull of its Bezier points r_a, r_a + L v_a / 3, r_b - L v_b / 3, r_b: a bound of
    # its largest |r_x|, |r_y| in a few operations (segment_minima takes the exact one, _peak, where this flags)
    inner = [ca.fmax(ca.fabs(ra[i] + L * va[i] / 3), ca.fabs(rb[i] - L * vb[i] / 3)) for i in (0, 1)]
    q_hi = ca.fmax(*inner)
    for w in terrain.widths:
        out = ca.logic_or(out, ca.ne(qa >= w, qb >= w))
        out = ca.logic_or(out, ca.logic_and(ca.logic_and(qa < w, qb < w), q_hi >= w))
    return out


def segment_minima(ra, va, rb, vb, L, terrain: Terrain):
    """(zmin, cmin, smin) of one piece of path (module docstring), as CasADi expressions.

    Parameters
    ----------
    ra, va : casadi.SX or casadi.MX
        Position [m] and velocity [m/s] at the piece's start.
    rb, vb : casadi.SX or casadi.MX
        Position [m] and velocity [m/s] at the piece's end.
    L : casadi.SX or casadi.MX or float
        Length of the piece in time [s].
    terrain : Terrain
        The terrain model.

    Returns
    -------
    tuple of casadi expressions
        ``(zmin, cmin, smin)``: lowest r_z, smallest terrain clearance, smallest clearance above a step (inf if
        the piece never is) [m].
    """
    inf = math.inf
    far = _chord_minima(ra, rb, terrain) if terrain.map is not None else point_minima(rb, terrain)
    ends = [ca.fmin(a, b) for a, b in zip(point_minima(ra, terrain), far)]
    s_m, z_m = _interior_minimum(ra[2], va[2], rb[2], vb[2], L)
    r_m = ra + s_m * (rb - ra)  # horizontal position at the interior minimum (linear between the ends)
    inner = point_minima(ca.vertcat(r_m[0], r_m[1], z_m), terrain)
    zmin, cmin, smin = (ca.fmin(e, ca.if_else(z_m < inf, i, inf)) for e, i in zip(ends, inner))
    if terrain.map is not None:
        return zmin, cmin, smin
    qa = ca.fmax(ca.fabs(ra[0]), ca.fabs(ra[1]))
    qb = ca.fmax(ca.fabs(rb[0]), ca.fabs(rb[1]))
    for w, h in zip(terrain.widths, terrain.heights):  # edge q = w of a step of height h: the value on the step
        cross = ca.ne(qa >= w, qb >= w)
        s = (w - qa) / ca.if_else(cross, qb - qa, 1.0)
        edge = ca.if_else(cross, ra[2] + s * (rb[2] - ra[2]) - h, inf)
        cmin, smin = ca.fmin(cmin, edge), ca.fmin(smin, edge)
    for i, sign, (s_p, x_p) in _axis_peaks(ra, va, rb, vb, L):  # past an edge and back inside the piece
        pa, pva, pb, pvb = sign * ra[i], sign * va[i], sign * rb[i], sign * vb[i]
        for w, h in zip(terrain.widths, terrain.heights):
            past = ca.logic_and(x_p >= w, ca.logic_and(pa < w, pb < w))
            s_in, s_out = _excursion(pa, pva, pb, pvb, L, s_p, x_p, w)
            low = ca.fmin(hermite(ra[2], va[2], rb[2], vb[2], L, s_in), hermite(ra[2], va[2], rb[2], vb[2], L, s_out))
            low = ca.fmin(low, ca.if_else(ca.logic_and(s_m >= s_in, s_m <= s_out), z_m, inf))
            edge = ca.if_else(past, low - h, inf)
            cmin, smin = ca.fmin(cmin, edge), ca.fmin(smin, edge)
    return zmin, cmin, smin


@functools.lru_cache(maxsize=32)
def segment_minima_function(terrain: Terrain) -> ca.Function:
    """``minima(xa, xb, L) -> [zmin, cmin, smin]`` of the piece between states xa and xb, L apart in time.

    Parameters
    ----------
    terrain : Terrain
        The stepped terrain whose clearances are taken.

    Returns
    -------
    casadi.Function
    """
    xa = ca.SX.sym("xa", STATE.size)
    xb = ca.SX.sym("xb", STATE.size)
    L = ca.SX.sym("L")
    out = segment_minima(xa[STATE.r], xa[STATE.v], xb[STATE.r], xb[STATE.v], L, terrain)
    return ca.Function("segment_minima", [xa, xb, L], [ca.vertcat(*out)], ["xa", "xb", "L"], ["minima"])


@functools.lru_cache(maxsize=32)
def end_minima_function(terrain: Terrain) -> ca.Function:
    """``ends(xa, xb, L) -> ([zmin, cmin, smin] of xb, interior)``: the cheap form of :func:`segment_minima_function`.

    Over a terrain map the values are those of the piece's map points past xa (its end and the points inside),
    so that only the interior minimum of r_z is left to the full function.

    ``interior`` (:func:`needs_interior`) says when the piece's own minima may be smaller
    than its ends' and the full function is needed.

    Parameters
    ----------
    terrain : Terrain
        The stepped terrain whose clearances are taken.

    Returns
    -------
    casadi.Function
    """
    xa = ca.SX.sym("xa", STATE.size)
    xb = ca.SX.sym("xb", STATE.size)
    L = ca.SX.sym("L")
    rb = xb[STATE.r]
    vals = point_minima(rb, terrain) if terrain.map is None else _chord_minima(xa[STATE.r], rb, terrain)
    flag = needs_interior(xa[STATE.r], xa[STATE.v], xb[STATE.r], xb[STATE.v], L, terrain)
    return ca.Function("end_minima", [xa, xb, L], [ca.vertcat(*vals), flag], ["xa", "xb", "L"], ["minima", "interior"])


#: Pieces per mapped call of :func:`path_minima` (the last call is padded).
_CHUNK = 512


def _mapped(F: ca.Function, *args: np.ndarray) -> list[np.ndarray]:
    """``F`` applied column by column to ``args`` (columns = pieces), in mapped calls of ``_CHUNK`` columns."""
    n = args[0].shape[1]
    G = _map_of(F, _CHUNK)
    outs = []
    for a in range(0, n, _CHUNK):
        cols = [np.pad(x[:, a : a + _CHUNK], ((0, 0), (0, max(0, a + _CHUNK - n))), mode="edge") for x in args]
        res = G(*cols)
        outs.append([np.asarray(o) for o in (res if isinstance(res, (tuple, list)) else [res])])
    return [np.concatenate([o[i] for o in outs], axis=1)[:, :n] for i in range(F.n_out())]


@functools.lru_cache(maxsize=64)
def _map_of(F: ca.Function, n: int) -> ca.Function:
    return F.map(n)


def path_minima(terrain: Terrain, t: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Per piece [zmin, cmin, smin] (rows) of the path through states X (rows, by :data:`STATE`) at times t.

    The values of :func:`segment_minima`: the smaller of a piece's ends, and the closed form where
    :func:`needs_interior` says the minima may lie inside the piece.

    Parameters
    ----------
    terrain : Terrain
        The terrain model.
    t : numpy.ndarray
        Times of the states [s], shape (n + 1,).
    X : numpy.ndarray
        States, one row per time, columns by :data:`~mss_casadi.model.plant.STATE`.

    Returns
    -------
    numpy.ndarray
        Shape (n, 3): [zmin, cmin, smin] of each of the n pieces [m]; (0, 3) for fewer than two states.
    """
    n = t.size - 1
    if n < 1:
        return np.zeros((0, 3))
    xa, xb, L = X[:-1].T, X[1:].T, np.diff(t)[None, :]
    ends, inner = _mapped(end_minima_function(terrain), xa, xb, L)
    first = _mapped(end_minima_function(terrain), xa[:, :1], xa[:, :1], L[:, :1])[0]
    out = np.minimum(np.concatenate([first, ends[:, :-1]], axis=1), ends).T
    k = np.nonzero(inner.ravel())[0]
    if k.size:
        out[k] = _mapped(segment_minima_function(terrain), xa[:, k], xb[:, k], L[:, k])[0].T
    return out


# ------------------------------------------------------------ first crossing
def _cubic(a, b, z_td):
    """Ascending power coefficients in s of the Hermite cubic minus z_td on the piece a -> b ((L, z, v_z) each)."""
    (La, za, va), (Lb, zb, vb) = a, b
    w = Lb - La
    return (za - z_td, w * va, -3 * za - 2 * w * va + 3 * zb - w * vb, 2 * za + w * va - 2 * zb + w * vb)


def _monotone_pieces(c):
    """Knots 0 < s_1 < ... < 1 between which the cubic with coefficients c is monotone."""
    inner: np.ndarray | list[complex] = np.roots([3 * c[3], 2 * c[2], c[1]]) if any(c[1:]) else []
    return [0.0] + sorted(float(s.real) for s in inner if abs(s.imag) < 1e-12 and 0 < s.real < 1) + [1.0]


def _value(c, s):
    return c[0] + s * (c[1] + s * (c[2] + s * c[3]))


def _dips(a, b, z_td) -> bool:
    """True when the Hermite cubic of the piece a -> b reaches z_td (its smallest value is at a knot)."""
    c = _cubic(a, b, z_td)
    return min(_value(c, s) for s in _monotone_pieces(c)) <= 0


def _first_root(a, b, z_td) -> float:
    """Parameter s in (0, 1] where the dipping Hermite piece a -> b first reaches z_td (bisection to 1e-13 on the first
    monotone stretch that reaches it)."""
    c = _cubic(a, b, z_td)
    knots = _monotone_pieces(c)
    for s0, s1 in zip(knots[:-1], knots[1:]):
        if _value(c, s1) <= 0:
            lo, hi = s0, s1
            while hi - lo > 1e-13:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _value(c, mid) > 0 else (lo, mid)
            return hi
    return 0.5


def locate_touchdown(
    run: Callable[[float], np.ndarray],
    x_a: np.ndarray,
    L_hi: float,
    z_td: float,
    *,
    pieces: int = 8,
    tol: float = TOUCHDOWN_TOL,
    max_evals: int = 200,
):
    """The first L in (0, L_hi] with r_z(t_a + L) = z_td, as (L, x(t_a + L)); None if the path stays above.

    The interval is first sampled at ``pieces`` equal pieces; then the first piece whose end is at or below z_td,
    or whose Hermite cubic (from r_z and v_z at its ends) dips to z_td, is split at the cubic's first root, again
    and again. A piece is given up only when it is shorter than ``tol`` with both ends above (a dip that the
    integrator does not confirm), so no earlier crossing is skipped. Shared by the CVODES simulator and the
    campaign integrator.

    Parameters
    ----------
    run : callable
        ``run(L)`` integrates from the state ``x_a`` at t_a over a length L [s] and returns the state.
    x_a : numpy.ndarray
        The state at t_a (r_z above z_td).
    L_hi : float
        Length of the interval searched [s].
    z_td : float
        Touchdown altitude [m].
    pieces : int, optional
        Equal pieces of the first sampling, default 8.
    tol : float, optional
        Time tolerance [s]: a piece no longer than this is not split further; default ``TOUCHDOWN_TOL`` (1e-9 s).
    max_evals : int, optional
        Most search iterations (each splits or clears a piece), default 200; then the first sampled point at or
        below z_td, if any, is returned.

    Returns
    -------
    tuple of (float, numpy.ndarray) or None
        ``(L, x(t_a + L))``, or None when the path stays above z_td.
    """
    x_a = np.asarray(x_a, dtype=float)
    states = {0.0: x_a}

    def sample(L):
        if L not in states:
            states[L] = np.asarray(run(L), dtype=float)
        x = states[L]
        return (L, float(STATE.altitude(x)), float(STATE.vertical_speed(x)))

    pts = [sample(0.0)] + [sample(L_hi * k / pieces) for k in range(1, pieces + 1)]
    start = 0  # every piece before pts[start] is clear
    for _ in range(max_evals):
        i = start
        while i < len(pts) - 1 and pts[i + 1][1] > z_td and not _dips(pts[i], pts[i + 1], z_td):
            i += 1
        if i == len(pts) - 1:
            return None
        a, b = pts[i], pts[i + 1]
        start = i
        w = b[0] - a[0]
        below = b[1] <= z_td
        if w <= tol:
            if below:
                return b[0], states[b[0]]
            start = i + 1  # an unconfirmed dip: the piece is clear
            continue
        s = _first_root(a, b, z_td)
        half = 0.5 * tol / w
        s = min(max(s, half), 1.0 - half)  # keep both new pieces at least tol/2 long
        pts.insert(i + 1, sample(a[0] + s * w))
    last = next((p for p in pts if p[1] <= z_td), None)
    return (last[0], states[last[0]]) if last else None
