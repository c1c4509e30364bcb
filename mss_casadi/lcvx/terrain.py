"""Terrain of the convex reference: the convex bound and the exact variant's piece assignment.

``"convex"`` imposes ``z >= max_j (s_j ||(x, y)||_inf + b_j)`` at the nodes
(:func:`convex_terrain_lines`). ``"exact"`` keeps every interval's Bezier
control points (:func:`~mss_casadi.lcvx.common.control_points`) in one convex
piece of the terrain's complement (:func:`terrain_pieces`), the pieces visited
top first; the interval at which the path enters each lower piece is chosen by
coordinate search over convex solves (:func:`solve_exact`). The functions that
take ``prob`` work on a :class:`~mss_casadi.lcvx.LCVXProblem`.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from mss_casadi.lcvx.canonical import assign
from mss_casadi.lcvx.common import LENGTH_SCALE, control_points
from mss_casadi.model.config import Terrain

__all__ = [
    "convex_terrain_lines",
    "terrain_pieces",
    "start_piece",
    "convex_constraints",
    "exact_constraints",
    "interval_inside",
    "interval_switches",
    "piece_values",
    "set_pieces",
    "saving_bound",
    "solve_exact",
    "twin",
]

_LATERAL_FREE = 1.0e5  # [m] lateral bound of the top terrain piece (never active)
#: Smallest fuel saving [kg] for which the entry-node search takes a move.
_MIN_SAVING_KG = 1e-6


def convex_terrain_lines(terrain: Terrain) -> list[tuple[float, float]]:
    """Lines ``(s_j, b_j)`` of the conservative convex terrain bound ``z >= max_j (s_j q + b_j)``.

    ``q = ||(x, y)||_inf``. The bound is the smallest convex piecewise-linear
    function through the landing site (0, 0) lying on or above every step
    corner (w_j, h_j): walking from the origin, each line runs to the
    remaining corner of steepest slope, and lines that would make the slope
    decrease are dropped (the previous line already covers the corners
    beyond). Every slope is positive, so the bound is nondecreasing in q and
    lies above the height h_j of every step for q >= w_j: the region is
    conservative. Lines pass through the origin or below it, so the target is
    feasible.

    Parameters
    ----------
    terrain : Terrain
        The stepped terrain (step widths w_j and heights h_j [m]).

    Returns
    -------
    list of tuple
        The lines ``(s_j, b_j)``: slope and intercept [m].
    """
    pts = [(0.0, 0.0)] + list(zip(terrain.widths, terrain.heights))
    lines: list[tuple[float, float]] = []
    i = 0
    while i < len(pts) - 1:
        q0, h0 = pts[i]
        slopes = [(h - h0) / (q - q0) for q, h in pts[i + 1 :]]
        s = max(slopes)
        j = i + 1 + max(k for k, sl in enumerate(slopes) if sl == s)  # farthest corner of that slope
        if not lines or s > lines[-1][0]:
            lines.append((s, h0 - s * q0))
        i = j
    return lines


def terrain_pieces(terrain: Terrain) -> list[tuple[float, float]]:
    """Exact-terrain pieces, top first: (lateral bound [m], floor [m]).

    Parameters
    ----------
    terrain : Terrain
        The stepped terrain (step widths w_j and heights h_j [m]).

    Returns
    -------
    list of tuple
        ``(lateral bound, floor)`` [m] per piece; the top piece's lateral bound is never active.
    """
    h, w = terrain.heights, terrain.widths
    pieces = [(_LATERAL_FREE, h[-1])]
    for j in range(terrain.n - 1, -1, -1):
        pieces.append((w[j], h[j - 1] if j > 0 else 0.0))
    return pieces


def start_piece(pieces: list[tuple[float, float]], r0) -> int | None:
    """The highest piece holding the point ``r0`` [m] (None: inside the terrain).

    Parameters
    ----------
    pieces : list of tuple
        The pieces (:func:`terrain_pieces`).
    r0 : array_like
        The point [m], shape (3,).

    Returns
    -------
    int or None
        Index of the piece.
    """
    qn = max(abs(r0[0]), abs(r0[1]))
    for i, (lat, flo) in enumerate(pieces):
        if qn <= lat and r0[2] >= flo:
            return i
    return None


def convex_constraints(lines: list[tuple[float, float]], r) -> list:
    """``s q + b <= z`` at every node for each line of the convex bound (``r`` scaled).

    Parameters
    ----------
    lines : list of tuple
        The lines ``(s_j, b_j)`` (:func:`convex_terrain_lines`), b_j in metres.
    r : cvxpy.Expression
        Scaled positions at the nodes, shape (N + 1, 3).

    Returns
    -------
    list
        The cvxpy constraints (both signs of x and y for each line).
    """
    cons = []
    for sl, b in lines:
        bs = b / LENGTH_SCALE
        for col in (0, 1):
            cons += [sl * r[:, col] + bs <= r[:, 2], -sl * r[:, col] + bs <= r[:, 2]]
    return cons


def exact_constraints(r, v, n: int, *, compact: bool = True) -> tuple[dict, list]:
    """Each interval's control points in that interval's piece: (Parameters by name, constraints).

    The cvxpy Parameters: ``lateral_bound`` and ``floor`` per interval (scaled) and ``half_dt``.
    ``compact`` (default) writes the same feasible set with fewer rows: a node ends one interval
    and starts the next, so its two control-point constraints become one, in the intersection of
    the two intervals' pieces (boxes ``|x|, |y| <= w``, ``z >= f``: lateral bound the smaller,
    floor the higher; Parameters ``node_lateral_bound``, ``node_floor``, set by :func:`set_pieces`),
    and ``|x| <= w`` is written as two linear rows instead of through cvxpy's ``abs`` (which adds a
    variable and three rows). 2N + 1 points of 5 rows instead of 3N of 7 rows and 2 variables: the
    same optimum (to the solver's tolerance) for about a quarter less solver time.
    ``compact=False`` is the earlier layout (kept for comparison).

    Parameters
    ----------
    r, v : cvxpy.Expression
        Scaled positions and velocities at the nodes, shape (N + 1, 3).
    n : int
        Number of intervals N.
    compact : bool
        The compact layout; default True.

    Returns
    -------
    tuple
        ``(params, constraints)``: the Parameters under the keys ``wlat``, ``floor``, ``hdt`` (and, compact,
        ``wnode``, ``fnode``), and the cvxpy constraints.
    """
    params = dict(
        wlat=cp.Parameter(n, nonneg=True, name="lateral_bound"),
        floor=cp.Parameter(n, name="floor"),
        hdt=cp.Parameter(nonneg=True, name="half_dt"),
    )
    cons = []
    if not compact:
        for pt in control_points(r, v, params["hdt"]):
            cons += [
                cp.abs(pt[:, 0]) <= params["wlat"],
                cp.abs(pt[:, 1]) <= params["wlat"],
                pt[:, 2] >= params["floor"],
            ]
        return params, cons
    params.update(
        wnode=cp.Parameter(n + 1, nonneg=True, name="node_lateral_bound"), fnode=cp.Parameter(n + 1, name="node_floor")
    )
    _, mid, _ = control_points(r, v, params["hdt"])
    for pt, w, f in ((mid, params["wlat"], params["floor"]), (r, params["wnode"], params["fnode"])):
        cons += [pt[:, 0] <= w, -pt[:, 0] <= w, pt[:, 1] <= w, -pt[:, 1] <= w, pt[:, 2] >= f]
    return params, cons


def interval_inside(prob, r, v, tf, *, floors: bool = True, tol: float = 1e-3) -> np.ndarray:
    """(N, pieces) bool: the three control points of interval k lie in piece i (``r`` [m], ``v`` [m/s]).

    ``floors=False`` checks the lateral bounds only; ``tol`` [m] absorbs the solver's tolerance.

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (its ``pieces``, ``n`` and piece Parameters).
    r, v : array_like
        Positions [m] and velocities [m/s] at the nodes, shape (N + 1, 3).
    tf : float
        Final time [s].
    floors : bool
        Check the floors too; default True.
    tol : float
        Tolerance [m]; default 1e-3.

    Returns
    -------
    numpy.ndarray
        Shape (N, number of pieces).
    """
    pts = np.stack(control_points(np.asarray(r), np.asarray(v), 0.5 * tf / prob.n))  # (3, N, 3)
    qn = np.max(np.abs(pts[..., :2]), axis=(0, 2))
    zmin = np.min(pts[..., 2], axis=0)
    return np.array([(qn <= lat + tol) & ((zmin >= flo - tol) | (not floors)) for lat, flo in prob.pieces]).T


def interval_switches(prob, r, v, tf, *, tol: float = 1e-3) -> tuple[int, ...] | None:
    """Entry intervals of a descending piece assignment holding every interval's control points, or None.

    Greedy: each interval goes to the highest piece at or below the previous
    interval's piece that holds it, which leaves the most pieces open for the
    following intervals (:meth:`LCVXProblem.interval_switches <mss_casadi.lcvx.LCVXProblem.interval_switches>`).

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (its ``pieces``, ``n`` and piece Parameters).
    r, v : array_like
        Positions [m] and velocities [m/s] at the nodes, shape (N + 1, 3).
    tf : float
        Final time [s].
    tol : float
        Tolerance [m]; default 1e-3.

    Returns
    -------
    tuple of int or None
        The interval at which the path enters each piece below the start piece; None if the start is
        inside the terrain or no descending assignment holds the path.
    """
    inside = interval_inside(prob, r, v, tf, tol=tol)
    start = start_piece(prob.pieces, np.asarray(r)[0])
    if start is None:
        return None
    piece = np.empty(prob.n, dtype=int)
    lo = start
    for k in range(prob.n):
        ok = np.nonzero(inside[k, lo:])[0]
        if ok.size == 0:
            return None
        lo = piece[k] = lo + ok[0]
    return tuple(int(np.searchsorted(piece, p)) for p in range(start + 1, len(prob.pieces)))


def piece_values(prob, switch: tuple[int, ...], start: int) -> tuple[np.ndarray, ...]:
    """The piece Parameters' values [m] of an assignment: intervals before ``switch[0]`` in piece ``start``, and so on.

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (its ``pieces`` and ``n``).
    switch : tuple of int
        Entry interval of each following piece (nondecreasing).
    start : int
        The start piece.

    Returns
    -------
    tuple of numpy.ndarray
        ``(lateral bound, floor)`` per interval (N,) and per node (N + 1,) (the compact layout's node pieces:
        node k in the pieces of intervals k - 1 and k, :func:`exact_constraints`).
    """
    lat = np.empty(prob.n)
    flo = np.empty(prob.n)
    bounds = [0] + list(switch) + [prob.n]
    # intervals bounds[i]..bounds[i+1]-1 are in piece start + i; the switch node bounds[i]
    # ends an interval of the piece above and starts one of its own, so it lies in both
    for i in range(len(bounds) - 1):
        lat[bounds[i] : bounds[i + 1]], flo[bounds[i] : bounds[i + 1]] = prob.pieces[start + i]
    wn = np.concatenate(([lat[0]], np.minimum(lat[:-1], lat[1:]), [lat[-1]]))
    fn = np.concatenate(([flo[0]], np.maximum(flo[:-1], flo[1:]), [flo[-1]]))
    return lat, flo, wn, fn


def set_pieces(prob, switch: tuple[int, ...], start: int) -> None:
    """Set the piece Parameters to :func:`piece_values` (scaled).

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (its ``pieces``, ``n`` and piece Parameters).
    switch : tuple of int
        Entry interval of each following piece (nondecreasing).
    start : int
        The start piece.
    """
    lat, flo, wn, fn = piece_values(prob, switch, start)
    assign(prob.p_wlat, lat / LENGTH_SCALE)
    assign(prob.p_floor, flo / LENGTH_SCALE)
    nodes = getattr(prob, "p_node_pieces", None)
    if nodes is not None:  # compact layout
        assign(nodes[0], wn / LENGTH_SCALE)
        assign(nodes[1], fn / LENGTH_SCALE)


def _clip_switch(n: int, sw) -> tuple[int, ...]:
    out, lo = [], 1
    for k in sw:
        k = min(max(int(k), lo), n)
        out.append(k)
        lo = k
    return tuple(out)


def _fuel_of(entry) -> float:
    snap, _, hist = entry
    return hist[-1] if snap is not None else math.inf


def solve_exact(prob, r0, v0, m0, tf, guesses, switch0, search, step0=None):
    """Exact terrain: (snapshot, status, fuel history, entry nodes) of the best piece assignment found.

    Candidates: ``switch0`` (a neighbouring solution's), else the assignments read
    off the convex-terrain and terrain-free solutions; a uniform split; leaving
    the start piece at once. With ``search``, a coordinate search with halving
    steps from the best candidate (each evaluation one re-linearised solve).

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (exact terrain), its initial state and t_f already set.
    r0, v0, m0, tf : array_like, array_like, float, float
        Initial position [m], velocity [m/s] and mass [kg]; final time [s].
    guesses : list of numpy.ndarray
        Log-mass expansion profiles tried in turn by the re-linearisation.
    switch0 : tuple of int or None
        A neighbouring solution's entry nodes.
    search : bool
        Run the coordinate search.
    step0 : int, optional
        Its first step from ``switch0``; default N // 50 (at least 1). 1 moves one entry node by one
        interval at a time while the fuel falls: from a nearby final time's entries (the final-time
        search's warm start) that needs about half the solves of N // 50 and ends at the same entries
        in the states checked (docs/performance.md).

    Returns
    -------
    tuple
        ``(snapshot, status, fuel history, entry nodes)``; the snapshot is None when infeasible.
    """
    start = start_piece(prob.pieces, r0)
    nfree = len(prob.pieces) - 1 - start  # entry nodes of the pieces below the start piece
    if nfree == 0:
        set_pieces(prob, (), start)
        snap, status, hist = prob._relinearise(m0, guesses)
        return snap, status, hist, ()
    cache: dict[tuple[int, ...], tuple] = {}

    def evaluate(sw, gs):
        if sw not in cache:
            set_pieces(prob, sw, start)
            cache[sw] = prob._relinearise(m0, gs)
        return cache[sw]

    candidates = []
    if switch0 is not None and len(switch0) == nfree:
        candidates.append(tuple(int(k) for k in switch0))
    if switch0 is None:  # assignments read off the conservative convex solution and the terrain-free one
        candidates += _twin_assignments(prob, r0, v0, m0, tf, start, nfree)
    candidates.append(tuple(int(round(prob.n * (i + 1) / (nfree + 1))) for i in range(nfree)))
    candidates.append(tuple(range(1, nfree + 1)))  # leave the start piece at once
    best_sw, best = None, None
    screen = _screen(prob, start)
    for sw in candidates:
        sw = _clip_switch(prob.n, sw)
        if best is not None and screen is not None and screen(best[0], best_sw, sw):
            continue  # it cannot beat the best candidate so far by _MIN_SAVING_KG: no solve
        entry = evaluate(sw, guesses)
        if entry[0] is not None and (best is None or _fuel_of(entry) < _fuel_of(best)):
            best_sw, best = sw, entry
            if not search:
                break
    if best is None:
        return None, cp.INFEASIBLE, [], None
    if search:
        step = max(1, prob.n // 16) if switch0 is None else max(1, int(step0 or prob.n // 50))
        best_sw, best = _coordinate_search(prob.n, evaluate, cache, best_sw, best, guesses, nfree, step, screen)
    set_pieces(prob, best_sw, start)
    return best[0], best[1], best[2], best_sw


def saving_bound(prob, snap: dict, switch: tuple[int, ...], other: tuple[int, ...], start: int) -> float:
    """Upper bound [kg] on the fuel the assignment ``other`` saves over ``switch``, whose solve is ``snap``.

    The convex problem's optimum is concave in the right-hand sides of its rows, so moving the pieces from
    ``switch`` to ``other`` (the rows' bounds, :func:`piece_values`) raises the final log-mass by at most the
    multipliers of the rows (``snap["terrain_duals"]``, compact layout) times the moves of their bounds.
    It holds for a solve about the same expansion point; the search's re-linearisation moves the optimum by
    its predicted change (:attr:`LCVXProblem.predicted_stop_kg <mss_casadi.lcvx.LCVXProblem.predicted_stop_kg>`).

    Parameters
    ----------
    prob : LCVXProblem
        The compiled problem (exact terrain, compact layout).
    snap : dict
        The solve of ``switch`` (its ``q`` and ``terrain_duals``).
    switch, other : tuple of int
        Entry nodes of the two assignments.
    start : int
        The start piece.

    Returns
    -------
    float
        The bound [kg] (negative: ``other`` costs at least that much more fuel).
    """
    a, b = piece_values(prob, switch, start), piece_values(prob, other, start)
    lam = snap["terrain_duals"]
    dq = 0.0
    for i, (w, f) in enumerate(((0, 1), (2, 3))):  # interval points, then nodes
        lat = lam[5 * i] + lam[5 * i + 1] + lam[5 * i + 2] + lam[5 * i + 3]
        dq += float(np.dot(lat, b[w] - a[w]) + np.dot(lam[5 * i + 4], a[f] - b[f]))
    return prob.m_ref * math.exp(float(snap["q"][-1])) * math.expm1(dq / LENGTH_SCALE)


def _screen(prob, start: int):
    """``screen(snapshot, switch, other)``: True when ``other`` cannot save :data:`_MIN_SAVING_KG` over ``switch``
    (:func:`saving_bound`); None unless ``prob.screen_moves`` and the compact layout."""
    if not prob.screen_moves or getattr(prob, "terrain_rows", None) is None:
        return None

    def screen(snap, switch, other):
        return saving_bound(prob, snap, switch, other, start) < _MIN_SAVING_KG

    return screen


def _coordinate_search(n, evaluate, cache, best_sw, best, guesses, nfree, step, screen=None):
    """Move one entry node at a time by +-step while the fuel falls by more than :data:`_MIN_SAVING_KG`, then halve
    the step; ``screen(snapshot, switch, other)``, if given, True skips the move to ``other`` unsolved."""
    while step >= 1:
        improved = True
        while improved:
            improved = False
            for i in range(nfree):
                for d in (-step, step):
                    sw = list(best_sw)
                    sw[i] += d
                    sw = tuple(sw)
                    if sw != _clip_switch(n, sw) or sw in cache and cache[sw][0] is None:
                        continue
                    if screen is not None and screen(best[0], best_sw, sw):
                        continue  # its saving bound is below the step the search takes: no solve
                    entry = evaluate(sw, [best[0]["q"]] + guesses)
                    if entry[0] is not None and _fuel_of(entry) < _fuel_of(best) - _MIN_SAVING_KG:
                        best_sw, best, improved = sw, entry, True
        step //= 2
    return best_sw, best


def _twin_assignments(prob, r0, v0, m0, tf, start, nfree):
    """Candidate entry nodes read off the convex-terrain and terrain-free solutions, each made monotone (descending)."""
    out = []
    for mode in ("convex", "none"):
        res = twin(prob, mode).solve(r0, v0, m0, tf, verify=False, explain=False)
        if not res.ok:
            continue
        # convex: the lowest piece holding each interval's control points; none: the piece of their lateral distance
        inside = interval_inside(prob, res.r, res.v, tf, floors=mode != "none", tol=1e-6)
        lowest = np.array([max(np.nonzero(row)[0], default=start) for row in inside])
        lowest = np.maximum.accumulate(np.maximum(lowest, start))
        sw = []
        for p in range(start + 1, start + 1 + nfree):
            idx = np.nonzero(lowest >= p)[0]
            sw.append(int(idx[0]) if idx.size else prob.n)
        out.append(tuple(sw))
    prob._set_state(r0, v0, m0, tf)  # the twins share no parameters, but keep ours current
    return out


def twin(prob, mode: str):
    """The same problem with another terrain variant (cached on ``prob``), with ``prob``'s current settings.

    The twin is compiled once; at every call it takes ``prob``'s current thrust ceiling ``rho2`` and final
    state (``p_rf``, ``p_vf``), which a caller may change between solves (:mod:`mss_casadi.lcvx.mpc`), so that
    its solutions do not depend on the settings ``prob`` had when the twin was first built.

    Parameters
    ----------
    prob : LCVXProblem
        The problem to copy (every setting but the terrain variant).
    mode : {"none", "convex", "exact"}
        The other terrain variant.

    Returns
    -------
    LCVXProblem
        The twin.
    """
    twins = prob.__dict__.setdefault("_twins", {})
    other = twins.get(mode)
    if other is None:
        other = type(prob)(
            prob.vehicle,
            prob.planet,
            n_nodes=prob.n,
            rho1=prob.rho1,
            rho2=prob.rho2,
            pointing_deg=prob.pointing_deg,
            glide_slope_deg=prob.glide_slope_deg,
            min_altitude=prob.min_altitude,
            terrain_mode=mode,
            terrain=prob.terrain,
            alpha=prob.alpha,
            solver=prob.solver,
            solver_options=prob.solver_options,
            fuel_tol=prob.fuel_tol,
            max_iterations=prob.max_iterations,
            compact_terrain=prob.compact_terrain,
        )
        twins[mode] = other
    other.rho2, other.reuse_solver = prob.rho2, prob.reuse_solver  # rho2: read by its _set_state, _set_expansion
    other.direct = prob.direct
    other.predicted_stop_kg = prob.predicted_stop_kg
    other.p_rf.value, other.p_vf.value = prob.p_rf.value, prob.p_vf.value
    return other
