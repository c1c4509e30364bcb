"""CVODES flight integration behind :func:`mss_casadi.integrate.simulate.simulate`: the per-interval integrator, the flight in
one call, the loop of one call per segment, the touchdown scan and the failure reasons.

Each thrust-error draw is held over ``scenario.thrust_error_interval`` seconds (docs/deviations.md, deviation 7), so
CVODES is restarted at each interval boundary. Time is scaled inside each interval (x' = L f(t0 + L s, x), s in
[0, 1]) so that one integrator serves every interval. Continuous guidance integrates the whole flight in one call
(``_flight_function``: CasADi's ``mapaccum`` chains the intervals' calls in C++, the draws a piecewise-constant
input, one column per interval), then scans it for the first touchdown; sampled guidance
(:mod:`mss_casadi.integrate.held`) needs the state at each update, so it keeps one call per guidance segment
(``_loop_flight``, also the one-call form's baseline).
"""

from __future__ import annotations

import contextlib
import io
import math

import casadi as ca
import numpy as np

from mss_casadi.integrate.closedloop import PARAMS, closed_loop_functions, param_size
from mss_casadi.integrate.events import EVENT_DT, locate_touchdown, path_minima
from mss_casadi.laws.registry import law_cache
from mss_casadi.model.config import Config
from mss_casadi.model.plant import STATE
from mss_casadi.status import FAILED, LANDED, TIMEOUT

__all__ = ["integration_failure"]


@law_cache(64)
def _integrator(law: str, cfg: Config, n_out: int) -> ca.Function:
    f, _ = closed_loop_functions(law, cfg)
    s = ca.SX.sym("s")
    x = ca.SX.sym("x", STATE.size)
    p = ca.SX.sym("p", param_size(law, cfg))
    t0 = ca.SX.sym("t0")
    L = ca.SX.sym("L")
    ode = L * f(t0 + L * s, x, p)
    so = cfg.simulation
    opts = {
        "abstol": so.atol,
        "reltol": so.rtol,
        "max_num_steps": so.max_steps,
        "print_stats": False,
        "show_eval_warnings": False,
        "disable_internal_warnings": True,
    }
    grid = np.linspace(0.0, 1.0, n_out + 1)[1:]
    dae = {"t": s, "x": x, "p": ca.vertcat(p, t0, L), "ode": ode}
    return ca.integrator("closed_loop", "cvodes", dae, 0.0, grid, opts)


def _run_interval(F: ca.Function, x0: np.ndarray, param: np.ndarray, t0: float, L: float) -> np.ndarray:
    res = F(x0=x0, p=np.concatenate([param, [t0, L]]))
    return np.asarray(res["xf"])  # (STATE.size, n_out)


#: What each CVODES failure flag means for a flight, and what to do about it.
_CVODES_FLAGS = {
    "CV_TOO_MUCH_WORK": "CVODES used up simulation.max_steps = {max_steps} steps in one interval",
    "CV_TOO_MUCH_ACC": "CVODES cannot reach the tolerances simulation.rtol = {rtol:g}, atol = {atol:g} (loosen them)",
    "CV_ERR_FAILURE": "CVODES' error test failed again and again",
    "CV_CONV_FAILURE": "CVODES' corrector did not converge",
    "RHSFUNC": "the closed loop evaluated to NaN or inf",
}


def integration_failure(exc: BaseException | str, t_start: float, t_end: float, cfg: Config) -> str:
    """The reason of a failed flight in words a user can act on: when, what the integrator reported, what to check.

    Parameters
    ----------
    exc : BaseException or str
        The integrator's error (CasADi's text names the CVODES flag) or a description such as "non-finite state".
    t_start, t_end : float
        The interval it could not cross [s].
    cfg : Config
        The flight's configuration (its ``simulation`` settings are named in the text).

    Returns
    -------
    str
    """
    text = str(exc)
    what = next((v for k, v in _CVODES_FLAGS.items() if k in text), text.splitlines()[0] if text else "unknown error")
    so = cfg.simulation
    what = what.format(max_steps=so.max_steps, rtol=so.rtol, atol=so.atol)
    return (
        f"integration failed: the integrator could not follow the flight in [{t_start:.3f}, {t_end:.3f}] s ({what}); "
        f"the state or the command grew without bound or changes too fast: check the initial state "
        f"(scenario.r0, scenario.v0), the vehicle and the gains, or raise simulation.max_steps"
    )


def _event_substeps(cfg: Config, k: int) -> int:
    """Event-grid points per output sample: pieces of at most :data:`~mss_casadi.integrate.events.EVENT_DT`."""
    return max(1, math.ceil(cfg.scenario.thrust_error_interval / k / EVENT_DT - 1e-9))


def _reachable(Z, V, h, z_td):
    """True where an interval can reach ``z_td``: its lowest point less the largest dip a piece's Hermite cubic can
    make (0.3 h max|v_z|, taken as h max|v_z|) is at or below it. ``Z``, ``V``: altitudes and vertical speeds from the
    interval's start on (last axis), ``h`` the event-grid spacing; an interval with a NaN counts as reachable."""
    return ~(Z.min(axis=-1) - h * np.abs(V).max(axis=-1) > z_td)


def _first_touchdown(F1, terrain, x, param, t0, tf, X, z_td):
    """First touchdown on one interval's event grid (``X`` the states at times ``tf``, x at t0): (piece index, t, x)
    or None."""
    Z = np.concatenate([[STATE.altitude(x)], STATE.altitude(X)])
    V = np.concatenate([[STATE.vertical_speed(x)], STATE.vertical_speed(X)])
    if not _reachable(Z, V, tf[0] - t0, z_td):
        return None
    minima = path_minima(terrain, np.concatenate([[t0], tf]), np.column_stack([x, X]).T)
    for j in np.nonzero(minima[:, 0] <= z_td)[0]:
        ta, xa = (tf[j - 1], X[:, j - 1]) if j > 0 else (t0, x)

        def run(L: float, xa: np.ndarray = xa, ta: float = ta) -> np.ndarray:
            return _run_interval(F1, xa, param, ta, L)[:, -1]

        found = locate_touchdown(run, xa, tf[j] - ta, z_td, pieces=2)
        if found is not None:
            return j, ta + found[0], found[1]
    return None


#: Intervals per inner block of :func:`_flight_function` (a nested mapaccum builds in ~10 ms, a flat one of 1000
#: intervals in ~0.4 s).
_BLOCK = 32


@law_cache(16)
def _flight_function(law: str, cfg: Config, n_pts: int, n_int: int) -> ca.Function:
    """The whole flight in one call, ``(x0, P) -> X``: interval i's CVODES call (``P[:, i]`` = ``[e (3), amp, t0, L]``)
    chained by ``mapaccum``, bit for bit the loop (why not CVODES' input ``u``: docs/performance.md)."""
    F = _integrator(law, cfg, n_pts)
    x, p = ca.MX.sym("x", STATE.size), ca.MX.sym("p", F.sparsity_in("p").size1())
    X = F(x0=x, p=p)["xf"]
    step = ca.Function("interval", [x, p], [X[:, -1], X])
    m = min(_BLOCK, n_int)
    q, r = divmod(n_int, m)
    Pb = ca.MX.sym("Pb", p.numel(), m)
    ends, Xb = step.mapaccum("block", m)(x, Pb)
    outer = ca.Function("blocks", [x, Pb], [ends[:, -1], Xb]).mapaccum("blocks", q)
    P = ca.MX.sym("P", p.numel(), n_int)
    ends, Xa = outer(x, P[:, : q * m])
    if r:
        Xa = ca.horzcat(Xa, step.mapaccum("rest", r)(ends[:, -1], P[:, q * m :])[1])
    return ca.Function("flight", [x, P], [Xa], ["x0", "P"], ["X"])


def _one_call_flight(law, cfg, F1, x0, draws, amp, dt_e, n_int, n_pts, sub):
    """Continuous guidance's flight from one :func:`_flight_function` call, then :func:`_loop_flight`'s event scan;
    the loop itself when CVODES fails anywhere (its messages dropped), so a failure is reported as before."""
    sc, z_td = cfg.scenario, cfg.simulation.touchdown_altitude
    t0 = np.arange(n_int) * dt_e
    L = np.minimum(dt_e, sc.t_f - t0)
    P = np.vstack([draws.T, np.full(n_int, amp), t0, L])  # each column: the closed loop's [e, amp], then t0, L
    p = P[PARAMS.plant]  # the closed loop's parameters of each interval
    try:
        with contextlib.redirect_stderr(io.StringIO()):  # CasADi prints each nested call's inputs when one fails
            X = np.asarray(_flight_function(law, cfg, n_pts, n_int)(x0, P)).reshape(STATE.size, n_int, n_pts)
    except RuntimeError:
        return None
    TF = t0[:, None] + L[:, None] * np.arange(1, n_pts + 1) / n_pts
    starts = np.column_stack([x0, X[:, :-1, -1]])  # each interval's initial state
    Z = np.column_stack([STATE.altitude(starts), STATE.altitude(X)])
    V = np.column_stack([STATE.vertical_speed(starts), STATE.vertical_speed(X)])
    bad = np.nonzero(~np.isfinite(X).all(axis=(0, 2)))[0]
    i_nf = int(bad[0]) if bad.size else n_int
    fail: tuple[int | np.integer, str | BaseException] | None
    fail = (i_nf, f"non-finite state in [{t0[i_nf]:.3f}, {t0[i_nf] + L[i_nf]:.3f}] s") if bad.size else None
    hit, n_full = None, i_nf  # n_full: the intervals kept whole
    for i in np.nonzero(_reachable(Z, V, TF[:, 0] - t0, z_td))[0]:
        if i >= i_nf:
            break
        try:
            hit = _first_touchdown(F1, cfg.terrain, starts[:, i], p[:, i], t0[i], TF[i], X[:, i], z_td)
        except RuntimeError as exc:
            fail, n_full = (i, exc), i
            break
        if hit is not None:
            n_full = i
            break
    if hit is not None:
        status, reason = LANDED, ""
    elif fail is not None:
        status, reason = FAILED, integration_failure(fail[1], t0[fail[0]], t0[fail[0]] + L[fail[0]], cfg)
    else:
        status, reason = TIMEOUT, f"no touchdown before t_f = {sc.t_f} s"
    n_fine = hit[0] if hit is not None else 0  # event-grid points of the last interval before its touchdown piece
    grid_t = [np.zeros(1), TF[:n_full].ravel(), TF[n_full, :n_fine] if n_fine else np.zeros(0)]
    last = X[:, n_full, :n_fine].T if n_fine else np.zeros((0, STATE.size))
    grid_x = [x0[None, :], X[:, :n_full].reshape(STATE.size, -1).T, last]
    out_t = [np.zeros(1), TF[:n_full, sub - 1 :: sub].ravel()]
    out_x = [x0[None, :], X[:, :n_full, sub - 1 :: sub].reshape(STATE.size, -1).T]
    out_p = [p[:, :1].T, np.repeat(p[:, :n_full].T, n_pts // sub, axis=0)]
    if hit is not None:
        idx = np.arange(sub - 1, n_fine, sub)
        out_t += [TF[n_full, idx], np.array([hit[1]])]
        out_x += [X[:, n_full, idx].T, hit[2][None, :]]
        out_p.append(np.repeat(p[:, n_full][None, :], idx.size + 1, axis=0))
        grid_t.append(np.array([hit[1]]))
        grid_x.append(hit[2][None, :])
    return (np.concatenate(out_t), np.vstack(out_x), np.vstack(out_p), grid_t, grid_x, status, reason)


def _loop_flight(law, cfg, guide, grid, F, F1, x, hold, draws, amp, dt_e, n_pts, sub):
    """The flight one CVODES call per segment from Python (the one-call form's baseline; sampled guidance)."""
    sc, n_g, z_td = cfg.scenario, grid.per_interval, cfg.simulation.touchdown_altitude
    ts, xs, ps = [0.0], [x], [PARAMS.pack(draws[0], amp, hold)]
    grid_t, grid_x = [np.zeros(1)], [x[None, :]]  # the event grid, for the path's clearance
    status, reason = TIMEOUT, f"no touchdown before t_f = {sc.t_f} s"
    try:
        for j in range(grid.n_segments):
            i, seg = divmod(j, n_g)
            t0 = i * dt_e
            L = min(dt_e, sc.t_f - t0)
            if n_g > 1:  # the interval's segment seg (the last interval, shortened at t_f, split evenly)
                t0, L = t0 + seg * (L / n_g), L / n_g
            if guide is not None and j and j % grid.update_every == 0:  # a guidance update: the command held from here
                hold = guide.command(j // grid.update_every, t0, x)
            param = PARAMS.pack(draws[i], amp, hold)
            X = _run_interval(F, x, param, t0, L)
            if not np.all(np.isfinite(X)):
                raise RuntimeError(f"non-finite state in [{t0:.3f}, {t0 + L:.3f}] s")
            tf = t0 + L * np.arange(1, n_pts + 1) / n_pts
            hit = _first_touchdown(F1, cfg.terrain, x, param, t0, tf, X, z_td)
            n_fine = tf.size if hit is None else hit[0]  # event-grid points before the touchdown piece
            grid_t.append(tf[:n_fine])
            grid_x.append(X[:, :n_fine].T)
            if n_g == 1:  # output samples inside the segment
                out = np.arange(sub - 1, n_fine, sub)
            else:  # one sample at the end of every grid.segments_per_output-th segment
                out = np.arange(n_pts - 1, n_fine) if (seg + 1) % grid.segments_per_output == 0 else np.arange(0)
            ts.extend(tf[out].tolist())
            xs.extend(X[:, out].T)
            ps.extend([param] * out.size)
            if hit is not None:
                _, t_td, x_td = hit
                ts.append(t_td)
                xs.append(x_td)
                ps.append(param)
                grid_t.append(np.array([t_td]))
                grid_x.append(x_td[None, :])
                status, reason = LANDED, ""
                break
            x = X[:, -1]
    except RuntimeError as exc:
        status, reason = FAILED, integration_failure(exc, t0, t0 + L, cfg)
    return np.array(ts), np.array(xs), np.array(ps), grid_t, grid_x, status, reason
