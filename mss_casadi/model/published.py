"""Every published number this package compares with, and the paper's nominal constants, in one place.

Values of Basar & Ghosh (``mss-otalg.tex``) unless a docstring says otherwise.
Tables, reports and tests import them from here; no module writes a
published number as a literal where it is used.
"""

from __future__ import annotations

import math

__all__ = [
    "NOMINAL_R0",
    "NOMINAL_V0",
    "PAPER_NOMINAL",
    "PAPER_SURFACE_TIME_S",
    "PAPER_SURFACE_LAW",
    "PAPER_NOMINAL_EVENTS",
    "PAPER_TABLES",
    "PAPER_T_STAT",
    "AUTHORS_THRUSTERS",
    "AUTHORS_THRUSTER_N",
    "AUTHORS_THRUST_DIVISOR",
    "AUTHORS_A_PMAX_FRACTION",
    "AUTHORS_A_PMAX_MASS_MARGIN_KG",
    "PAPER_MC_STATES",
    "OTBU_PARAMETERS",
    "OTBU_SCENARIO",
    "OTBU_TF_BUFFER_S",
]

#: Nominal initial position of Sec. 5.2 [m].
NOMINAL_R0 = (1051.86, 562.15, 2459.07)
#: Nominal initial velocity of Sec. 5.2 [m/s].
NOMINAL_V0 = (-165.0, -26.91, 9.45)

#: Single-run values of the paper's nominal comparison (Sec. 5.3.1, a_p = 0), keyed by Summary attribute.
PAPER_NOMINAL = {
    "mss-otalg": {"fuel_used_kg": 391.37, "dx_m": 9.31e-7, "dy_m": 3.64e-7, "dvz_mps": -0.02},
    "aug-osg": {"fuel_used_kg": 394.60, "dx_m": -9.98e-6, "dy_m": 3.45e-6, "dvz_mps": -0.01},
    "otalg": {"fuel_used_kg": 379.22, "dx_m": -7.32e-2, "dy_m": 3.0e-3, "dvz_mps": -3.67},
}

#: Time at which the paper's aug. OSG brings s close to zero (Sec. 5.3.1) [s].
PAPER_SURFACE_TIME_S = 44.6
#: The law whose surface time the paper reports (Sec. 5.1: aug. OSG reaches its sliding surface at 44.6 s).
PAPER_SURFACE_LAW = "aug-osg"

#: Event times of the paper's nominal MSS-OTALG run (Sec. 5.2), in seconds.
PAPER_NOMINAL_EVENTS = {
    "v_z turns negative": 4.0,
    "divert 1 begins (A)": 40.2,
    "x = -1000 m crossed / divert 1 ends (B)": 55.5,
    "s2y reaches ~0": 17.3,
    "s2x reaches ~0": 65.8,
}

#: Tables 2 (a_p = 0) and 3 (a_p != 0) of the paper: (mean, sd) per law and quantity (the paper, Tables 2 and 3).
PAPER_TABLES = {
    "zero": {
        "mss-otalg": {
            "fuel_used_kg": (366.67, 12.72),
            "dx_m": (1.65e-5, 6.25e-4),
            "dy_m": (4.37e-5, 6.48e-4),
            "dvz_mps": (-3.32e-2, 8.29e-2),
        },
        "aug-osg": {
            "fuel_used_kg": (371.73, 12.89),
            "dx_m": (1.67e-6, 6.78e-4),
            "dy_m": (-1.55e-5, 6.19e-4),
            "dvz_mps": (-6.69e-2, 0.13),
        },
        "otalg": {
            "fuel_used_kg": (365.91, 19.62),
            "dx_m": (-2.40, 46.29),
            "dy_m": (1.84, 31.23),
            "dvz_mps": (-7.43, 4.22),
        },
    },
    "perturbed": {
        "mss-otalg": {
            "fuel_used_kg": (367.73, 11.74),
            "dx_m": (2.75e-5, 1.37e-3),
            "dy_m": (-4.71e-5, 1.37e-4),
            "dvz_mps": (-0.17, 4.49e-2),
        },
        "aug-osg": {
            "fuel_used_kg": (381.33, 12.46),
            "dx_m": (3.03e-5, 1.05e-3),
            "dy_m": (-9.02e-5, 1.02e-3),
            "dvz_mps": (-0.19, 0.15),
        },
        "otalg": {
            "fuel_used_kg": (361.50, 19.58),
            "dx_m": (-1.87, 36.36),
            "dy_m": (1.41, 23.66),
            "dvz_mps": (-8.21, 3.71),
        },
    },
}
#: The paper's paired t statistic (aug. OSG fuel > MSS-OTALG fuel, a_p = 0).
PAPER_T_STAT = 14.35
#: Initial states of the paper's Monte Carlo campaigns and its t-test (Sec. 5.3: "300 initial conditions").
PAPER_MC_STATES = 300

# The authors' public Python code (GitHub zeeshanbasar/atla_unity_implementation, main.py; notes
# reference-values.md) sets the disturbance bound of eq. (phi_i_FINAL), which the paper does not give, to
# a_pmax = 0.3 T / (m0 - 450 kg) with T = 8 * 3100 N / sqrt(3) (about 14.3 kN; its thrust clip is 31 kN).
#: Thrusters in the authors' a_pmax thrust T.
AUTHORS_THRUSTERS = 8
#: Thrust of one thruster in the authors' a_pmax thrust T [N].
AUTHORS_THRUSTER_N = 3100.0
#: The authors' a_pmax thrust T is AUTHORS_THRUSTERS * AUTHORS_THRUSTER_N divided by this (sqrt(3)).
AUTHORS_THRUST_DIVISOR = math.sqrt(3.0)
#: a_pmax is this fraction of T / (m0 - margin) in the authors' code (the 0.3 of the paper's a_p, Sec. 5.3.2).
AUTHORS_A_PMAX_FRACTION = 0.3
#: Mass margin of the authors' a_pmax: the mass at which T / m is taken is m0 - 450 kg [kg].
AUTHORS_A_PMAX_MASS_MARGIN_KG = 450.0


#: The online terrain barrier update (OTBU, "Algorithm 1: Adaptive Terrain-safe Landing Algorithm") of Basar &
#: Ghosh's next work ("Robust and Near-Fuel-Optimal Landing Guidance with Online Terrain Avoidance", manuscript
#: for IEEE RA-L), as their public code states it (zeeshanbasar/atla_unity_implementation, README section 3.5
#: and Table "Parameters Reference", ``barriers.py``): safety margin delta [m], switching distance Theta [m],
#: update intervals Delta t_1 (within Theta of the site) and Delta t_2 [s], H-maxima threshold alpha [m], barrier
#: order m, and the divert constants l1, l2, l3 (every axis), eq. (3) of their manuscript.
OTBU_PARAMETERS = {
    "delta_m": 95.5,
    "theta_m": 1000.0,
    "dt_near_s": 0.05,
    "dt_far_s": 0.1,
    "alpha_m": 10.0,
    "order": 0.5,
    "l1": 1.0,
    "l2": 9500.0,
    "l3": 500.0,
}

#: Their scenario (README and ``main.py`` table), in their map frame (x east, y north, z height) [m, m/s]:
#: r0, v0 and the landing site r_f.
OTBU_SCENARIO = {
    "r0": (704.0, 145.0, 721.0),
    "v0": (-55.9, 22.9, -83.8),
    "site": (453.0, 786.0, 145.0),
}

#: Buffer [s] their final-time rule adds to the energy-optimal t_go of Guo, Hawkins & Wie (2011) for the diverts
#: (``tgo_min.py``: ``tf = tgo_init(r0, v0, rf, vf) + 20``).
OTBU_TF_BUFFER_S = 20.0
