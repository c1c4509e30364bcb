"""What a campaign is: its runs, seeds and model (:class:`CampaignConfig`), the cases, dispersions and integrators.

The runner (:mod:`mss_casadi.campaign.campaigns`), the run rows (:mod:`mss_casadi.campaign.rows`) and the studies
take a :class:`CampaignConfig`; its :attr:`~CampaignConfig.campaign_id` names the rows that are interchangeable.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from mss_casadi.campaign.states import MAP_SAMPLING_RULE, SAMPLING_RULE, TABLE1_MEAN, TABLE1_SPREAD
from mss_casadi.errors import ConfigError
from mss_casadi.integrate.events import MAP_GROUND
from mss_casadi.integrate.fastsim import DEFAULT_STEPS_PER_PERIOD
from mss_casadi.integrate.held import check_flight
from mss_casadi.laws.builtin import LAWS
from mss_casadi.laws.registry import USER_LAW_FORMS, law_names
from mss_casadi.laws.userlaws import check_laws, ensure_laws, identity_sources
from mss_casadi.model.barriers import check_config
from mss_casadi.model.config import Config, config_to_toml
from mss_casadi.outputs import DEFAULT_OUT
from mss_casadi.validate import integer

__all__ = ["DISPERSIONS", "DEFAULT_DISPERSION", "CASES", "INTEGRATORS", "CampaignConfig", "check_names", "identity_id"]

#: Readings of Table 1's "SD" row (docs/deviations.md, deviation 10).
DISPERSIONS = ("sd", "variance")
#: Default reading, chosen from the evidence of both campaigns (docs/deviations.md, deviation 10).
DEFAULT_DISPERSION = "sd"
#: Campaign cases: a_p = 0 (Table 2) and a_p != 0 (Table 3).
CASES = ("zero", "perturbed")
#: Integrators: the compiled RK4 campaign integrator or the CVODES reference.
INTEGRATORS = ("fast", "cvodes")


def identity_id(identity: dict) -> str:
    """The campaign id of an identity (:meth:`CampaignConfig.identity`): the first 16 hex digits of the SHA-256 of
    its JSON text, keys sorted (the store checks its stored identity against its campaign id with it).

    Parameters
    ----------
    identity : dict
        A campaign's identity (JSON-able).

    Returns
    -------
    str
        The campaign id.
    """
    text = json.dumps(identity, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: The campaigns' unknown-law message (a template of :func:`check_names`).
_UNKNOWN_LAW = "unknown law {x!r}; choose from {allowed} (comma-separated), " + USER_LAW_FORMS


def check_names(
    kind: str,
    names: str | Sequence[str],
    allowed: Sequence[str],
    *,
    prefix: str = "",
    empty: str | None = None,
    unknown: str | None = None,
) -> tuple[str, ...]:
    """``names`` (one name or several) as a tuple of distinct names from ``allowed``, else a ConfigError.

    Parameters
    ----------
    kind, names, allowed
        The plural ("laws", "cases"), the name or names given, and the names allowed.
    prefix, empty, unknown : str, optional
        ``prefix`` starts every message; ``empty`` replaces the message for no names and ``unknown`` (a
        :meth:`str.format` template of ``x`` and ``allowed``) the one for a name not allowed.
    """
    names = (names,) if isinstance(names, str) else tuple(names)
    if not names:
        raise ConfigError(prefix + (empty or f"no {kind} given; choose one or more of {list(allowed)}"))
    unknown = unknown or f"unknown {kind[:-1]} {{x!r}}; choose from {{allowed}} (comma-separated)"
    for x in names:
        if x not in allowed:
            raise ConfigError(prefix + unknown.format(x=x, allowed=list(allowed)))
    if len(set(names)) != len(names):
        raise ConfigError(f"{prefix}{kind} {list(names)} repeat a name; give each once")
    return names


def _positive_int(name: str, value, example) -> int:
    return integer(name, value, 1, f"must be an integer >= 1; e.g. {example}")


#: Scenario fields set per run (excluded from the campaign id).
_PER_RUN_FIELDS = ("r0", "v0", "seed", "perturbation")


def _model_toml(cfg: Config) -> str:
    """TOML of ``cfg`` without the per-run scenario fields."""
    lines = [ln for ln in config_to_toml(cfg).splitlines() if ln.split(" = ")[0] not in _PER_RUN_FIELDS]
    return "\n".join(lines)


@dataclass(frozen=True)
class CampaignConfig:
    """One Monte Carlo campaign. ``n``, ``laws`` and ``cases`` select runs; the rest defines them."""

    n: int = 300
    """Number of initial states (>= 1)."""
    seed: int = 0
    """Campaign seed (initial states and every run's thrust-error seed)."""
    laws: tuple[str, ...] = LAWS
    """Guidance laws to run."""
    cases: tuple[str, ...] = CASES
    """"zero" (a_p = 0) and/or "perturbed" (a_p != 0)."""
    dispersion: str = DEFAULT_DISPERSION
    """Reading of Table 1's "SD" row: "sd" or "variance" (docs/deviations.md, deviation 10)."""
    integrator: str = "fast"
    """"fast" (compiled RK4, :mod:`mss_casadi.integrate.fastsim`) or "cvodes" (:func:`mss_casadi.integrate.simulate.simulate`)."""
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
    """RK4 steps per output period of the fast integrator."""
    base: Config = field(default_factory=Config)
    """Model and scenario settings; r0, v0, seed and perturbation are set per run."""
    law_sources: tuple[tuple[str, str], ...] = ()
    """(name, source) of each user law of ``laws`` (filled in; a worker re-loads the laws from it)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "n", _positive_int("n", self.n, 300))
        object.__setattr__(self, "seed", integer("seed", self.seed, 0, "must be a non-negative integer"))
        laws = (self.laws,) if isinstance(self.laws, str) else tuple(self.laws)
        object.__setattr__(self, "law_sources", ensure_laws(laws, self.law_sources))
        object.__setattr__(self, "laws", check_names("laws", self.laws, law_names(), unknown=_UNKNOWN_LAW))
        object.__setattr__(self, "cases", check_names("cases", self.cases, CASES))
        if self.dispersion not in DISPERSIONS:
            raise ConfigError(f"dispersion = {self.dispersion!r} is unknown; choose one of {list(DISPERSIONS)}")
        check_config(self.base)
        for law in self.laws:  # navigation errors need a guidance rate
            check_flight(law, self.base)
        check_laws(self.laws, self.base)  # a user law is built and evaluated at the initial state before any run
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"integrator = {self.integrator!r} is unknown; choose one of {list(INTEGRATORS)}")
        object.__setattr__(
            self, "steps_per_period", _positive_int("steps_per_period", self.steps_per_period, DEFAULT_STEPS_PER_PERIOD)
        )
        if not isinstance(self.base, Config):
            raise ConfigError(f"base = {self.base!r} must be a mss_casadi.model.config.Config")

    @property
    def spread(self) -> tuple[float, ...]:
        """Standard deviations of (x, y, z, v_x, v_y, v_z) under the chosen reading."""
        if self.dispersion == "sd":
            return TABLE1_SPREAD
        return tuple(math.sqrt(s) for s in TABLE1_SPREAD)

    def identity(self) -> dict:
        """Everything that changes a run's result (``n``, ``laws`` and ``cases`` only select runs)."""
        return {
            "seed": self.seed,
            "dispersion": self.dispersion,
            "mean": list(TABLE1_MEAN),
            "spread": list(self.spread),
            "sampling": SAMPLING_RULE if self.base.terrain.map is None else MAP_SAMPLING_RULE,
            "integrator": self.integrator,
            "steps_per_period": self.steps_per_period if self.integrator == "fast" else None,
            "config": _model_toml(self.base),
            **({"ground": MAP_GROUND} if self.base.terrain.map is not None else {}),
            **({"user_laws": identity_sources(self.law_sources)} if self.law_sources else {}),
        }

    @functools.cached_property  # a campaign is frozen: hashed once, not once per run (tasks carry it to workers)
    def campaign_id(self) -> str:
        """Hash of :meth:`identity` (:func:`identity_id`): rows of one campaign id are interchangeable."""
        return identity_id(self.identity())

    def with_(self, **changes) -> CampaignConfig:
        return replace(self, **changes)

    def default_store(self, folder: str | Path = DEFAULT_OUT) -> Path:
        """The campaign's store in ``folder`` unless one is named: ``<folder>/montecarlo-<campaign id>.sqlite``.

        One name per campaign, whichever command flies it: ``montecarlo``, ``gap`` and ``reproduce`` (its
        Monte Carlo and gap steps) find the runs of the same campaign in the same folder.

        Parameters
        ----------
        folder : str or pathlib.Path, optional
            The folder of the stores (default :data:`~mss_casadi.outputs.DEFAULT_OUT`, ``results``: the
            commands' own, shared by their output folders ``results/<command>/``).

        Returns
        -------
        pathlib.Path
            ``<folder>/montecarlo-<campaign id>.sqlite``.
        """
        return Path(folder) / f"montecarlo-{self.campaign_id}.sqlite"
