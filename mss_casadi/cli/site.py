"""``mss-casadi site``: is the landing site safe? The hazard map at the lander's scale around a site on a map.

ALHAT's deterministic hazard detection (:mod:`mss_casadi.model.hazard`): a plane fitted under a lander of
diameter ``--lander-diameter`` at each cell; a cell is safe when the plane's slope is at most ``--slope-max`` and
the ground's largest height above it at most ``--roughness-max`` (defaults 10 m, 10 deg, 0.2 m, kentotomita/pydem's).
Prints the site's slope, roughness and verdict, the safe fraction of the square of half-width ``--radius`` around
it and the nearest safe cell, and draws the three maps (``site_hazard.png`` and ``.pdf`` in the output folder).
``simulate`` refuses an unsafe site unless told ``--allow-unsafe-site``.
"""

from __future__ import annotations

from mss_casadi.cli.common import add_map_args, add_out_option, config_from_args, out_dir, print_json, real
from mss_casadi.model.hazard import HAZARD_DEFAULTS, hazard_map, site_safety
from mss_casadi.model.mapsite import map_site

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    """Register the ``site`` command and its options.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of the ``mss-casadi`` parser.
    """
    p = sub.add_parser(
        "site", help="is the landing site safe? the hazard map around a site on a map", description=__doc__
    )
    p.add_argument("--config", metavar="FILE", help="TOML configuration file ([terrain] map and site)")
    add_map_args(p)
    p.add_argument(
        "--radius",
        **real(100.0, lo=0.0, hi=1e5, what="half-width of the square"),
        default=100.0,
        metavar="M",
        help="half-width of the square examined around the site [m] (default 100)",
    )
    d = HAZARD_DEFAULTS
    p.add_argument(
        "--lander-diameter",
        **real(10.0, lo=0.0, hi=1e3, what="lander diameter"),
        default=d["lander_diameter_m"],
        metavar="M",
        help=f"lander diameter [m] (default {d['lander_diameter_m']:g})",
    )
    p.add_argument(
        "--slope-max",
        **real(10.0, lo=0.0, hi=90.0, what="largest slope"),
        default=d["slope_max_deg"],
        metavar="DEG",
        help=f"largest safe slope [deg] (default {d['slope_max_deg']:g})",
    )
    p.add_argument(
        "--roughness-max",
        **real(0.2, lo=0.0, hi=100.0, what="largest roughness"),
        default=d["roughness_max_m"],
        metavar="M",
        help=f"largest safe roughness [m] (default {d['roughness_max_m']:g})",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--no-figures", action="store_true", help="do not draw the hazard map")
    add_out_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Print (and draw) the site's safety.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of ``mss-casadi site``.

    Returns
    -------
    int
        0.
    """
    cfg = config_from_args(args)
    ms = map_site(cfg.terrain)
    limits = dict(
        lander_diameter_m=args.lander_diameter, slope_max_deg=args.slope_max, roughness_max_m=args.roughness_max
    )
    rep = site_safety(ms.tmap, ms.site, args.radius, **limits)
    files = []
    if not args.no_figures:
        from mss_casadi.plotting.hazard import plot_hazard_map

        hm = hazard_map(ms.tmap, ms.site, args.radius, **limits)
        files = [str(f) for f in plot_hazard_map(hm, ms.site, rep, out_dir(args.out, "site") / "site_hazard")]
    if args.json:
        print_json({**rep, "map": ms.spec, "files": files})
        return 0
    near = rep["nearest_safe_site"]
    rows = [
        ("map", ms.spec),
        ("site", f"({rep['site'][0]:g}, {rep['site'][1]:g}) m"),
        ("slope", f"{rep['slope_deg']:.2f} deg (limit {rep['slope_max_deg']:g})"),
        ("roughness", f"{rep['roughness_m']:.3f} m (limit {rep['roughness_max_m']:g})"),
        ("verdict", "safe" if rep["safe"] else "UNSAFE"),
        ("lander footprint", f"{rep['footprint_m']:g} m square"),
        ("safe fraction", f"{100 * rep['safe_fraction']:.1f} % within {rep['radius_m']:g} m"),
        (
            "nearest safe cell",
            f"({near[0]:g}, {near[1]:g}) m, {rep['nearest_safe_distance_m']:.1f} m away" if near else "none",
        ),
        *[("wrote", f) for f in files],
    ]
    w = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:<{w}}  {v}" for k, v in rows))
    return 0
