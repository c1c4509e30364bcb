"""``mss-casadi simulate``: one closed-loop run with a readable or JSON summary.

With ``--terrain SPEC`` (a map file or ``synthetic:SEED``; or ``[terrain] map`` in ``--config``) the run's
``[terrain]`` is the nested-step envelope of the map around the landing site
(:func:`mss_casadi.model.mapsite.resolve_terrain`), as for every command, and the ground is the map itself: the
integrator's terrain clearance and the outcome (``terrain`` on a contact) are taken against the map between the
samples (:mod:`mss_casadi.integrate.events`). After the flight the report adds where the smallest clearance was
(``map_min_clearance_m`` and ``_at_m``, from the samples at the map's resolution) and the ground's slope under the
lander at touchdown (``touchdown_slope_deg``).
"""

from __future__ import annotations

import argparse

from mss_casadi.cli.common import add_flight_args, add_scenario_args, add_tf_option, config_from_args, print_json
from mss_casadi.errors import ConfigError
from mss_casadi.integrate.simulate import simulate
from mss_casadi.laws.registry import law_names
from mss_casadi.laws.userlaws import check_laws, resolve_law
from mss_casadi.lcvx.autotf import resolve_tf
from mss_casadi.model.config import Config
from mss_casadi.model.hazard import HAZARD_DEFAULTS, site_safety
from mss_casadi.model.mapsite import MapSite, map_report, map_rows, map_site
from mss_casadi.status import FAILED, FLIGHT_OUTCOMES, LANDED

#: The exit statuses of ``simulate`` (its ``--help``; docs/getting-started.md, Exit status).
EXIT_STATUSES = (
    f"Exit status: 0 when the flight ran to an outcome ({', '.join(o for o in FLIGHT_OUTCOMES if o != FAILED)}: "
    f"read status in the output), 1 when it {FAILED} (the integrator stopped) and, with --fail-unless-landed, for "
    f"every outcome but {LANDED}; 2 for a user mistake (an option or configuration out of range: one line on "
    "stderr); 130 when interrupted."
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate", help="one closed-loop run of a guidance law", description=__doc__, epilog=EXIT_STATUSES
    )
    p.add_argument(
        "--law",
        default="mss-otalg",
        help=f"guidance law, one of {list(law_names())} (default mss-otalg), "
        "or a user law FILE.py:NAME / package.module:NAME (docs/user-laws.md)",
    )
    add_scenario_args(p)
    add_tf_option(p)
    add_flight_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument(
        "--fail-unless-landed",
        action="store_true",
        help=f"exit with status 1 unless the outcome is {LANDED} (for scripts; the output is the same)",
    )
    p.add_argument(
        "--allow-unsafe-site",
        action="store_true",
        help="fly to a map site that the hazard check finds unsafe (slope or roughness beyond the limits; "
        "mss-casadi site)",
    )
    p.set_defaults(func=run)


def format_summary(s, extra=()) -> str:
    rows = [
        ("law", s.law),
        ("status", s.status),
        *([("reason", s.reason)] if s.reason else []),
        ("fuel used", f"{s.fuel_used_kg:.3f} kg"),
        ("touchdown time", f"{s.touchdown_time_s:.6f} s (t_f = {s.t_f_s:g} s)"),
        ("final position", "(" + ", ".join(f"{x:.4g}" for x in s.final_position_m) + ") m"),
        ("final velocity", "(" + ", ".join(f"{x:.4g}" for x in s.final_velocity_mps) + ") m/s"),
        ("miss distance (3-D)", f"{s.miss_distance_m:.4g} m"),
        (
            "min terrain clearance",
            f"{s.min_terrain_clearance_m:.2f} m (over the steps: {s.min_step_clearance_m:.2f} m)",
        ),
        ("terrain violated", "yes" if s.terrain_violated else "no"),
        ("peak thrust", f"{s.peak_thrust_n:.0f} N"),
        ("wall time", f"{s.wall_time_s:.2f} s"),
        *extra,
    ]
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


def map_config(args: argparse.Namespace) -> tuple[Config, MapSite | None]:
    """The run's configuration over its map (``--terrain`` or ``[terrain] map``), checked, and the map's site.

    :func:`~mss_casadi.cli.common.config_from_args` makes the map's envelope the run's ``[terrain]``
    (:func:`~mss_casadi.model.mapsite.resolve_terrain`) and checks the configuration; here the flight's region is
    checked to be on the map too (:meth:`~mss_casadi.model.mapsite.MapSite.check_region`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``simulate``.

    Returns
    -------
    cfg : Config
        The configuration flying the envelope.
    ms : MapSite or None
        The map, the site and the envelope; None if the configuration names no map.

    Raises
    ------
    ConfigError
        If the map cannot be read, the site is off it or has no landing pad, the initial state is inside the
        envelope or the flight's region is off the map (one line with the fix).
    """
    cfg = config_from_args(args)  # first: its [laws] table may name the law
    if cfg.terrain.map is None:
        return cfg, None
    ms = map_site(cfg.terrain)  # cached: resolve_terrain read it
    ms.check_region(cfg.scenario.r0)
    if not getattr(args, "allow_unsafe_site", False):
        check_site_safety(ms)
    return cfg, ms


def check_site_safety(ms: MapSite) -> None:
    """A ConfigError if the site is unsafe for the lander (:func:`~mss_casadi.model.hazard.site_safety`).

    A map coarser than the lander (its footprint more than twice the lander's diameter) cannot show hazards at the
    lander's scale: the site is then not judged (``mss-casadi site`` reports it at the map's scale).

    Parameters
    ----------
    ms : MapSite
        The map and the site.

    Raises
    ------
    ConfigError
        One line: the site's slope and roughness against the limits, the nearest safe cell, and the fix.
    """
    rep = site_safety(ms.tmap, ms.site, 100.0)
    if rep["safe"] or rep["footprint_m"] > 2 * HAZARD_DEFAULTS["lander_diameter_m"]:
        return
    near = rep["nearest_safe_site"]
    hint = f"the nearest safe cell is ({near[0]:g}, {near[1]:g}) m; " if near else ""
    raise ConfigError(
        f"the landing site ({ms.site[0]:g}, {ms.site[1]:g}) m on {ms.spec} is unsafe for a "
        f"{HAZARD_DEFAULTS['lander_diameter_m']:g} m lander: slope {rep['slope_deg']:.1f} deg (limit "
        f"{rep['slope_max_deg']:g}), roughness {rep['roughness_m']:.2f} m (limit {rep['roughness_max_m']:g}); {hint}"
        f"see 'mss-casadi site', or fly it anyway with --allow-unsafe-site"
    )


def run(args) -> int:
    cfg, ms = map_config(args)
    law = resolve_law(args.law)
    check_laws((law,), cfg)
    res = simulate(law, resolve_tf(law, cfg))  # t_f = "auto": chosen for this law and state
    rep = map_report(ms, res.trajectory.r) if ms is not None else {}
    if args.json:
        print_json({**res.summary.to_dict(), **rep})
    else:
        print(format_summary(res.summary, map_rows(rep) if rep else ()))
    return exit_status(res.summary.status, fail_unless_landed=args.fail_unless_landed)


def exit_status(status: str, *, fail_unless_landed: bool = False) -> int:
    """The exit status of a flight's outcome (:data:`EXIT_STATUSES`).

    Parameters
    ----------
    status : str
        The outcome, one of :data:`mss_casadi.status.FLIGHT_OUTCOMES`.
    fail_unless_landed : bool, optional
        1 for every outcome but ``landed`` (``--fail-unless-landed``); default False: 1 for ``failed`` only.

    Returns
    -------
    int
        0 or 1.
    """
    if status == FAILED or (fail_unless_landed and status != LANDED):
        return 1
    return 0
