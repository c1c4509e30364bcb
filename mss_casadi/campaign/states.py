"""Initial states of the Monte Carlo campaigns (Table 1 of the paper) and the exclusion rule.

Initial states: normal, mean (0, 0, 2500) m and (0, 0, -80) m/s, spread
(2200, 2200, 400) m and (80, 80, 20) m/s, m0 fixed. The "SD" row is read as
standard deviations (``dispersion="sd"``) or as variances
(``dispersion="variance"``: sd = sqrt of each entry), docs/deviations.md, deviation 10.

Exclusion rule :data:`SAMPLING_RULE` (documented, never silent): draws are
taken one after another from one generator; a draw is *rejected and redrawn*
when

1. ``below_ground``: r_z0 is at or below the touchdown altitude;
2. ``inside_terrain``: r_z0 is at or below the step under the lander
   (:attr:`~mss_casadi.model.barriers.TerrainModel.clearance` <= 0);
3. ``t_f_min``: the minimum feasible final time of Sec. 5.1,
   :func:`minimum_final_time`, with a_max = T_max / m0, is not below t_f;
4. ``cannot_brake``: even full upward thrust cannot stop the descent above
   the step under the lander: the discriminant of the t_f,min formula taken
   with the height above that step, v_z0^2 - 2 (a_max - g) (r_z0 - h(q0)), is
   >= 0, where h(q0) is :func:`~mss_casadi.model.barriers.terrain_height` at the
   lander's infinity-norm horizontal distance q0 (version 1 of the rule used
   the height above the landing site, r_z0, and kept about 1.6e-3 of the
   draws, e.g. state 263 of seed 0, that no law can keep off the plateau).

Over a terrain map (``[terrain] map``; the steps are then the map's envelope, so rules 2 and 4 keep the draws
clear of the map) a fifth reason comes first: ``off_map``, the lander's horizontal position is farther from the
site (infinity norm) than the largest square around the site on the map
(:attr:`~mss_casadi.model.mapsite.MapSite.room_m`): the flight could leave the map. The states of a campaign on a
map are then Table 1's distribution truncated to the map.

State ``i`` is the ``i``-th accepted draw, so the first ``n`` states of a
larger campaign are those of a smaller one. The rejected draws are returned
(and stored) with their reason. :func:`iter_draws` draws lazily, in blocks
(a campaign of 10^9 states starts at once); :func:`sample_initial_states`
collects its first ``n`` states. Both take any object with ``seed``,
``spread``, ``base`` (a :class:`~mss_casadi.model.config.Config`) and ``n``, e.g. a
:class:`~mss_casadi.campaign.spec.CampaignConfig`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.model.barriers import terrain_model
from mss_casadi.model.config import Barrier, Config, Scenario, Terrain
from mss_casadi.model.mapsite import map_site
from mss_casadi.model.plant import STATE
from mss_casadi.validate import integer

__all__ = [
    "TABLE1_MEAN",
    "TABLE1_SPREAD",
    "SAMPLING_RULE",
    "MAP_SAMPLING_RULE",
    "REJECTION_REASONS",
    "InitialState",
    "Rejection",
    "minimum_final_time",
    "rejection_reasons",
    "iter_draws",
    "sample_initial_states",
    "LazySample",
]

#: Table 1: mean of (x, y, z, v_x, v_y, v_z) [m, m/s].
TABLE1_MEAN = (0.0, 0.0, 2500.0, 0.0, 0.0, -80.0)
#: Table 1: the "SD" row of (x, y, z, v_x, v_y, v_z).
TABLE1_SPREAD = (2200.0, 2200.0, 400.0, 80.0, 80.0, 20.0)
#: Version of the sampling and exclusion rule (part of the campaign id). v2: ``cannot_brake`` above the
#: step under the lander, not above the landing site (v1).
SAMPLING_RULE = "sequential-redraw-v2"
#: The rule over a terrain map (rule 5, ``off_map``, added): a campaign on a map names this one in its id.
MAP_SAMPLING_RULE = SAMPLING_RULE + "+off-map"
#: Reasons of a rejected draw, in the order the rule checks them ("" : accepted).
REJECTION_REASONS = ("below_ground", "inside_terrain", "t_f_min", "cannot_brake", "off_map")
#: Draws evaluated per block of :func:`iter_draws` (the generator's stream does not depend on it).
_BLOCK = 128
#: Rejected draws :class:`LazySample` hands over at a time.
REJECTION_CHUNK = 1000


@dataclass(frozen=True)
class InitialState:
    """An accepted draw: the campaign's initial state number ``index``."""

    index: int
    """Position in the campaign (run ``index`` of every law and case starts here)."""
    r0: tuple[float, float, float]
    """Initial position [m]."""
    v0: tuple[float, float, float]
    """Initial velocity [m/s]."""
    draw: int
    """Number of the raw draw this state came from (draws before it may have been rejected)."""


@dataclass(frozen=True)
class _Draw:
    """One raw draw of (r0, v0) from Table 1's distribution."""

    draw: int
    r0: tuple[float, float, float]
    v0: tuple[float, float, float]


@dataclass(frozen=True)
class Rejection(_Draw):
    """A draw that the exclusion rule (module docstring) rejected and redrew.

    Attributes
    ----------
    draw : int
        Number of the raw draw.
    r0 : tuple of float
        Drawn initial position [m].
    v0 : tuple of float
        Drawn initial velocity [m/s].
    """

    reason: str
    """One of :data:`REJECTION_REASONS`."""


def minimum_final_time(r_z0, v_z0, a_max, g):
    """Minimum feasible final time t_f,min of Sec. 5.1 (after Zhang et al. 2017) and its discriminant.

    t_f,min = max{ -v_z0 / (a_max - g), (-v_z0 + sqrt(v_z0^2 - 2 (a_max - g) r_z0)) / (a_max - g) };
    the second candidate exists only when the discriminant is >= 0 (then full
    thrust cannot stop the descent above r_z = 0).

    Parameters
    ----------
    r_z0 : float or casadi.SX
        Initial height [m] (above r_z = 0, or above the step under the lander for ``cannot_brake``).
    v_z0 : float or casadi.SX
        Initial vertical velocity [m/s] (negative: descending).
    a_max : float or casadi.SX
        Largest thrust acceleration T_max / m0 [m/s^2].
    g : float or casadi.SX
        Gravity [m/s^2].

    Returns
    -------
    tuple of casadi expressions
        ``(t_f,min, discriminant)``: [s] and v_z0^2 - 2 (a_max - g) r_z0 [m^2/s^2].
    """
    b = a_max - g
    disc = v_z0 * v_z0 - 2.0 * b * r_z0
    first = -v_z0 / b
    second = ca.if_else(disc >= 0, (-v_z0 + ca.sqrt(ca.fmax(disc, 0.0))) / b, -ca.inf)
    return ca.fmax(first, second), disc


@functools.lru_cache(maxsize=1)
def _tf_min_function() -> ca.Function:
    r, v, a, g = (ca.SX.sym(s) for s in ("r_z0", "v_z0", "a_max", "g"))
    t, d = minimum_final_time(r, v, a, g)
    return ca.Function("t_f_min", [r, v, a, g], [t, d], ["r_z0", "v_z0", "a_max", "g"], ["t_f_min", "disc"])


@functools.lru_cache(maxsize=8)
def _exclusion_function(terrain: Terrain, barrier: Barrier, count: int) -> ca.Function:
    """(r0 3 x count, v_z0, a_max, g) -> (clearance above the step under the lander, t_f,min, braking
    discriminant above that step), each 1 x count: :func:`minimum_final_time` and
    :attr:`TerrainModel.clearance <mss_casadi.model.barriers.TerrainModel>`, nothing re-derived."""
    r = ca.SX.sym("r0", 3)
    v, a, g = (ca.SX.sym(s) for s in ("v_z0", "a_max", "g"))
    clearance = terrain_model(terrain, barrier).clearance(r)
    t_min, _ = minimum_final_time(r[2], v, a, g)
    _, disc_step = minimum_final_time(clearance, v, a, g)
    one = ca.Function("exclusion", [r, v, a, g], [clearance, t_min, disc_step])
    return one.map(count)


def rejection_reasons(cfg: Config, x: np.ndarray) -> list[str]:
    """The rule's reason for each row (r0, v0) of ``x`` (shape (k, 6)); "" where the draw is accepted.

    Parameters
    ----------
    cfg : Config
        The configuration whose terrain, barrier, vehicle, planet, touchdown altitude and t_f the rule uses.
    x : numpy.ndarray
        Draws, shape (k, 6) (one (r0, v0) of length 6 is taken as one row) [m, m/s].

    Returns
    -------
    list of str
        One of :data:`REJECTION_REASONS` or "" per row.
    """
    x = np.atleast_2d(np.asarray(x, float))
    k = x.shape[0]
    a_max = cfg.vehicle.t_max / cfg.vehicle.m0
    f = _exclusion_function(cfg.terrain, cfg.barrier, k)
    clearance, t_min, disc = (
        np.asarray(o).ravel() for o in f(x[:, STATE.r].T, x[:, STATE.v][:, 2], a_max, cfg.planet.g)
    )
    t_f = Scenario.t_f if isinstance(cfg.scenario.t_f, str) else cfg.scenario.t_f  # a rule: the paper's (100 s)
    room = map_site(cfg.terrain).room_m if cfg.terrain.map is not None else math.inf
    off = np.max(np.abs(x[:, :2]), axis=1) > room
    reasons = []
    for i in range(k):
        if off[i]:
            reasons.append("off_map")
        elif x[i, 2] <= cfg.simulation.touchdown_altitude:
            reasons.append("below_ground")
        elif clearance[i] <= 0:
            reasons.append("inside_terrain")
        elif a_max <= cfg.planet.g or t_min[i] >= t_f:
            reasons.append("t_f_min")
        elif disc[i] >= 0:
            reasons.append("cannot_brake")
        else:
            reasons.append("")
    return reasons


def _count(n) -> int:
    return integer("n", n, 1, "must be an integer >= 1; e.g. 300")


def iter_draws(ccfg, n: int | None = None) -> Iterator[InitialState | Rejection]:
    """Every draw in order, accepted (an :class:`InitialState`) or not (a :class:`Rejection`), until ``n`` are accepted.

    Drawn and checked in blocks, lazily.

    Parameters
    ----------
    ccfg : CampaignConfig
        Anything with ``seed``, ``spread``, ``base`` and ``n`` (module docstring).
    n : int or None, optional
        Accepted states to draw; None: ``ccfg.n``.

    Yields
    ------
    InitialState or Rejection
        The draws in order.

    Raises
    ------
    ConfigError
        ``n`` is not an integer >= 1, or fewer than ``n`` states pass the rule in 100 n + 1000 draws.
    """
    n = _count(ccfg.n if n is None else n)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(ccfg.seed, spawn_key=(0,))))
    mean, spread = np.array(TABLE1_MEAN), np.array(ccfg.spread)
    accepted = draw = 0
    while True:
        x = mean + spread * rng.standard_normal((_BLOCK, 6))  # the same stream as one draw of 6 at a time
        for row, why in zip(x, rejection_reasons(ccfg.base, x)):
            if draw > 100 * n + 1000:
                raise ConfigError(
                    f"only {accepted} of {n} initial states passed the exclusion rule in {draw} draws; "
                    f"check the terrain, t_f and thrust settings"
                )
            r0, v0 = tuple(float(a) for a in row[STATE.r]), tuple(float(a) for a in row[STATE.v])
            if why:
                yield Rejection(draw, r0, v0, why)  # type: ignore[arg-type]
            else:
                yield InitialState(accepted, r0, v0, draw)  # type: ignore[arg-type]
                accepted += 1
                if accepted == n:
                    return
            draw += 1


def sample_initial_states(ccfg, n: int | None = None) -> tuple[list[InitialState], list[Rejection]]:
    """The first ``n`` (default ``ccfg.n``) accepted initial states and the draws rejected on the way.

    Parameters
    ----------
    ccfg : CampaignConfig
        Anything with ``seed``, ``spread``, ``base`` and ``n`` (module docstring).
    n : int or None, optional
        Accepted states to draw; None: ``ccfg.n``.

    Returns
    -------
    tuple of (list of InitialState, list of Rejection)

    Raises
    ------
    ConfigError
        As :func:`iter_draws`.
    """
    states: list[InitialState] = []
    rejected: list[Rejection] = []
    for d in iter_draws(ccfg, n):
        (states if isinstance(d, InitialState) else rejected).append(d)  # type: ignore[arg-type]
    return states, rejected


class LazySample:
    """The first ``ccfg.n`` states, drawn as they are needed.

    Iterate it any number of times: the states drawn so far are kept in :attr:`states`.

    Parameters
    ----------
    ccfg : CampaignConfig
        Anything with ``seed``, ``spread``, ``base`` and ``n`` (module docstring).
    on_rejections : callable
        Called with the rejected draws, a list at a time (:data:`REJECTION_CHUNK` or fewer, the rest at
        :meth:`flush` and when the sample is complete).
    """

    def __init__(self, ccfg, on_rejections: Callable[[list[Rejection]], object]):
        self._draws = iter_draws(ccfg)
        self._hand_over = on_rejections
        self.states: list[InitialState] = []
        self.rejected: list[Rejection] = []
        self._unsaved: list[Rejection] = []

    def __iter__(self) -> Iterator[InitialState]:
        i = 0
        while True:
            while i == len(self.states):
                d = next(self._draws, None)
                if d is None:
                    self.flush()
                    return
                if isinstance(d, Rejection):
                    self.rejected.append(d)
                    self._unsaved.append(d)
                    if len(self._unsaved) >= REJECTION_CHUNK:
                        self.flush()
                else:
                    self.states.append(d)
            yield self.states[i]
            i += 1

    def flush(self) -> None:
        """Hand over the rejected draws not handed over yet."""
        if self._unsaved:
            self._hand_over(self._unsaved)
            self._unsaved = []
