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

The laws themselves are registered in :mod:`mss_casadi.laws.builtin` (and by users: :mod:`mss_casadi.laws.userlaws`);
their shared expressions are :mod:`mss_casadi.laws.expressions`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import re
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mss_casadi.errors import ConfigError
from mss_casadi.laws.expressions import sliding_surfaces, time_to_go, zem_zev_acceleration
from mss_casadi.laws.runparams import TF_FIELD, bind, gain_fields
from mss_casadi.laws.usercode import law_code, raised
from mss_casadi.model.barriers import barrier_distances, divert_term
from mss_casadi.model.config import Config
from mss_casadi.model.sections import Section

__all__ = [
    "Law",
    "OUTPUTS",
    "DIAGNOSTIC_LAMBDA",
    "register_law",
    "unregister_law",
    "law_cache",
    "scoped_registry",
    "get_law",
    "law_names",
    "USER_LAW_FORMS",
    "runtime_fields",
    "law_label",
    "law_color",
    "law_labels",
    "check_law",
    "guidance_expressions",
    "law_outputs",
    "guidance_function",
    "user_function",
    "make_controller",
    "controller_command",
]

#: Output names of every guidance function.
OUTPUTS = ("a_cmd", "zem_zev", "divert", "sliding", "s1", "s2", "Phi", "p", "d")

#: Lambda of s2 for the laws whose own gains have none (OGL, OTALG: s2 is only a
#: diagnostic there; aug. OSG: the reconstruction's surface, docs/deviations.md, deviation 11).
DIAGNOSTIC_LAMBDA = 2.0


@dataclass(frozen=True)
class Law:
    """A guidance law as the registry knows it: the one place that says what a law is.

    ``terms(cfg, q) -> (divert, sliding, Phi)`` builds the law's own terms from the shared quantities ``q``
    (a dict with ``t``, ``r``, ``v``, ``m``, ``t_go``, ``g``, ``zem_zev``, ``d``, ``p``, ``s1``, ``s2``);
    every law's command is ``zem_zev + divert + sliding`` (eq. classical_acc plus the law's terms), so OGL
    is the law with no terms.
    """

    name: str
    """Identifier used on the command line, in stores and in file names (e.g. ``"mss-otalg"``)."""
    label: str
    """Name in tables and plots (e.g. ``"MSS-OTALG"``)."""
    color: str
    """Matplotlib colour of the law in every figure."""
    gains: type[Section] | None
    """The law's gains: the class of the configuration section that holds them (e.g.
    :class:`~mss_casadi.model.config.MSSGains`, TOML table ``[mss]``), None if it has none. Its numeric fields are
    the law's run-time parameters in the campaign integrator (:func:`~mss_casadi.laws.runparams.gain_fields`) and the
    gains a sweep can vary."""
    Lambda: Callable[[Config], float] | None
    """Lambda of the law's second sliding surface s2 (eq. surf2New), from the configuration
    (None: :data:`DIAGNOSTIC_LAMBDA`, s2 only a diagnostic)."""
    terms: Callable[[Config, dict], tuple] | None
    """Builder of the law's CasADi terms, see the class docstring (None for a law given by ``function``)."""
    description: str = ""
    """One line on the law and its equation labels."""
    function: Callable[[Config], ca.Function] | None = None
    """A user's law as a whole: ``function(cfg) -> casadi.Function(t, r, v, m) -> (a_cmd, ...)``,
    the first output the commanded thrust acceleration (3x1, gravity compensation included),
    further outputs optional and named from :data:`OUTPUTS` (see :meth:`from_function`)."""
    source: str = ""
    """Where the law came from (built-in, a file with the hash of its text, a module), for stores."""
    controller: Callable[[Config], object] | None = None
    """A discrete-time controller law: ``controller(cfg)`` returns an object called at the guidance
    rate as ``obj(t, r, v, m) -> a_cmd`` (3 values), the command held until the next call (see
    :meth:`from_controller`)."""
    free_tf: bool = False
    """True for a law that chooses its own final time in flight (its summary's controller statistics hold the
    ``t_f_s`` it chose); the configuration's t_f is then where its search starts."""
    gains_from_paper: bool = False
    """True when the defaults of the law's gains are the paper's (MSS-OTALG), False for a project's choice
    (tables mark a point with the default gains "paper" or "default")."""

    @classmethod
    def from_function(
        cls,
        name: str,
        function: Callable[[Config], ca.Function],
        *,
        label: str | None = None,
        color: str = "tab:purple",
        description: str = "",
        source: str = "",
    ) -> Law:
        """A law given as ``function(cfg) -> casadi.Function`` of ``(t, r, v, m)`` (a user's law).

        Outputs the function does not give are filled in: ``zem_zev``, ``s1``, ``s2`` (with
        :data:`DIAGNOSTIC_LAMBDA`), ``p`` and ``d`` are the state's diagnostics every law shares;
        ``divert``, ``sliding`` and ``Phi``, the law's own decomposition, are NaN.
        """
        return cls(name, label or name, color, None, None, None, description, function=function, source=source)

    @classmethod
    def from_controller(
        cls,
        name: str,
        factory: Callable[[Config], object],
        *,
        label: str | None = None,
        color: str = "tab:purple",
        description: str = "",
        source: str = "",
    ) -> Law:
        """A discrete-time controller law: ``factory(cfg)`` returns a controller object (a user's law).

        The object is called at the guidance rate as ``obj(t, r, v, m) -> a_cmd`` (3 values, the commanded thrust
        acceleration, gravity compensation included; r, v as the navigation sees them), the command held until the
        next call (zero-order hold). Optional: ``reset()``, called before each flight, and ``rate_hz``, its guidance
        rate when ``[guidance] rate_hz`` is not set (the configuration's rate wins; a controller with neither is a
        ConfigError where the run starts). The object is built once per flight (:func:`make_controller`), in the
        process that flies it. Diagnostics: ``zem_zev``, ``s1``, ``s2``, ``p``, ``d`` are the shared ones,
        ``divert``, ``sliding``, ``Phi`` NaN, as for :meth:`from_function`.
        """
        return cls(name, label or name, color, None, None, None, description, source=source, controller=factory)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            raise ConfigError(
                f"law name {self.name!r} is not a valid identifier; use lower-case letters, digits and '-' "
                f"(e.g. 'my-law')"
            )
        if sum(x is not None for x in (self.terms, self.function, self.controller)) != 1:
            raise ConfigError(
                f"law {self.name!r}: give exactly one of terms (a built-in law's terms), function "
                f"(a whole law) or controller (a discrete-time controller)"
            )
        if self.gains is not None and self.gains not in _gain_sections():
            raise ConfigError(
                f"law {self.name!r}: gains = {self.gains!r} must be the class of its gains section in Config, "
                f"e.g. MSSGains (one of {[c.__name__ for c in _gain_sections()]})"
            )

    @property
    def section(self) -> str | None:
        """Name of the configuration section (and TOML table) of the law's gains, None if it has none."""
        return self.gains._section if self.gains is not None else None

    @property
    def gain_fields(self) -> tuple[tuple[str | None, str], ...]:
        """The law's numeric gains as ``(section, field)`` (:func:`~mss_casadi.laws.runparams.gain_fields`)."""
        return gain_fields(self.gains) if self.gains is not None else ()  # type: ignore[arg-type]  # a class is Hashable (mypy#20409)


_NAME_RE = re.compile(r"[a-z][a-z0-9-]*")


@functools.cache
def _gain_sections() -> tuple[type, ...]:
    """The section classes of :class:`~mss_casadi.model.config.Config` whose fields can be a law's gains."""
    hints = typing.get_type_hints(Config)
    return tuple(hints[f.name] for f in dataclasses.fields(Config) if isinstance(hints[f.name], type))


_REGISTRY: dict[str, Law] = {}


def register_law(law: Law, *, replace: bool = False) -> Law:
    """Add ``law`` to the registry (``replace=True`` to redefine a name). Returns ``law``.

    Laws registered here are available to :func:`guidance_function`, the
    simulators, campaigns, tables and plots by their name.

    Parameters
    ----------
    law : Law
        The law to register.
    replace : bool, optional
        Redefine a registered name (default False: a ConfigError); functions built from the old law are not
        reused (:func:`law_cache`).

    Returns
    -------
    Law
        ``law`` itself.

    Examples
    --------
    A PD law on the landing site, the command ``-k_p r - k_d v + g`` (gravity compensation included), flown by
    name; :func:`scoped_registry` undoes the registration at the end of the block:

    >>> import casadi as ca
    >>> from mss_casadi.integrate.simulate import simulate
    >>> from mss_casadi.model.config import Config
    >>> def pd(cfg):
    ...     t, m, r, v = ca.SX.sym("t"), ca.SX.sym("m"), ca.SX.sym("r", 3), ca.SX.sym("v", 3)
    ...     g = ca.DM([0.0, 0.0, cfg.planet.g])
    ...     return ca.Function("pd", [t, r, v, m], [-0.05 * r - 0.5 * v + g])
    >>> with scoped_registry():
    ...     law = register_law(Law.from_function("pd", pd, label="PD"))
    ...     s = simulate("pd", Config()).summary
    ...     "pd" in law_names()
    True
    >>> s.status, round(s.fuel_used_kg, 1), "pd" in law_names()
    ('landed', 451.4, False)
    """
    if not isinstance(law, Law):
        raise ConfigError(f"register_law takes a mss_casadi.laws.registry.Law, got {type(law).__name__}")
    if law.name in _REGISTRY and not replace:
        raise ConfigError(f"a guidance law named {law.name!r} is already registered; pass replace=True to redefine it")
    _REGISTRY[law.name] = law  # caches of functions built from a law are keyed on the Law itself (law_cache)
    return law


def law_cache(maxsize: int = 64) -> Callable[[Callable], Callable]:
    """``functools.lru_cache`` for a function whose first argument is a law's name, keyed on the registered
    :class:`Law` as well: a law redefined under its name (``register_law(replace=True)``, ``unregister_law``,
    :func:`scoped_registry`) misses the cache instead of flying its old definition, with nothing to clear.

    Parameters
    ----------
    maxsize : int, optional
        Entries kept (default 64), as for :func:`functools.lru_cache`.
    """

    def decorate(f: Callable) -> Callable:
        @functools.lru_cache(maxsize=maxsize)
        def cached(spec: Law | None, law: str, *args, **kwargs):
            return f(law, *args, **kwargs)

        @functools.wraps(f)
        def wrapper(law: str, *args, **kwargs):
            return cached(_REGISTRY.get(law), law, *args, **kwargs)

        wrapper.cache_clear = cached.cache_clear  # type: ignore[attr-defined]
        wrapper.cache_info = cached.cache_info  # type: ignore[attr-defined]
        return wrapper

    return decorate


def unregister_law(name: str) -> Law:
    """Remove the law called ``name`` from the registry and the caches built from it; returns the law.

    Parameters
    ----------
    name : str
        A registered law's name (a ConfigError naming the choices otherwise).
    """
    law = get_law(name)
    del _REGISTRY[name]
    return law


@contextlib.contextmanager
def scoped_registry() -> Iterator[None]:
    """A ``with`` block whose registrations are undone at its end: the registry and its caches as before.

    For tests and notebooks that register laws for a while (a law redefined inside the block is
    restored to its old definition on leaving it).
    """
    saved = dict(_REGISTRY)
    try:
        yield
    finally:
        _REGISTRY.clear()
        _REGISTRY.update(saved)


def runtime_fields() -> tuple[tuple[str | None, str], ...]:
    """The run-time parameters of the campaign integrator's models, their order in ``theta``.

    t_f (:data:`~mss_casadi.laws.runparams.TF_FIELD`), then the :attr:`Law.gain_fields` of every registered law's
    gains section, each section once, in the registry's order: every numeric gain of every law, so a model
    compiled once flies any gains (:mod:`mss_casadi.laws.runparams`).
    """
    fields: list[tuple[str | None, str]] = [TF_FIELD]
    for gains in dict.fromkeys(law.gains for law in _REGISTRY.values() if law.gains is not None):
        fields += gain_fields(gains)  # type: ignore[arg-type]  # a class is Hashable (mypy#20409)
    return tuple(fields)


#: The forms of a law that is not registered, named by every unknown-law message (:func:`get_law`, the campaigns').
USER_LAW_FORMS = (
    "or give a user law as FILE.py:NAME (a function NAME in a Python file) or package.module:NAME (in an "
    "importable module), see docs/user-laws.md"
)


def law_names() -> tuple[str, ...]:
    """Names of every registered law, built-in laws first (the order of tables and plots)."""
    return tuple(_REGISTRY)


def get_law(name: str) -> Law:
    """The registered law called ``name``; a :class:`ConfigError` naming the choices otherwise.

    Parameters
    ----------
    name : str
        Law name (e.g. ``"mss-otalg"``)."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown guidance law {name!r}; choose one of {list(_REGISTRY)}, {USER_LAW_FORMS}") from None


def check_law(name: str) -> str:
    """Return ``name`` if it is a registered law, else raise a :class:`ConfigError`.

    Parameters
    ----------
    name : str
        Law name."""
    return get_law(name).name


def law_label(name: str) -> str:
    """The law's label for tables and plots (the name itself for an unknown law).

    Parameters
    ----------
    name : str
        Law name."""
    law = _REGISTRY.get(name)
    return law.label if law else name


def law_labels() -> dict[str, str]:
    """Label of every registered law, by name (for the table writers' ``labels`` argument)."""
    return {name: law.label for name, law in _REGISTRY.items()}


def law_color(name: str, default: str | None = "0.5") -> str | None:
    """The law's plot colour (``default`` for an unknown law).

    Parameters
    ----------
    name : str
        Law name.
    default : str or None, optional
        Colour of an unknown law (default ``"0.5"``, grey)."""
    law = _REGISTRY.get(name)
    return law.color if law else default


def guidance_expressions(law: str, cfg: Config, t, r, v, m, *, literal_gravity: bool = False) -> dict:
    """Symbolic outputs of ``law`` at (t, r, v, m), a dict keyed by :data:`OUTPUTS`.

    Parameters
    ----------
    law : str
        Registered law name.
    cfg : Config
        The run's configuration.
    t, r, v, m : casadi.SX
        Time [s], position [m], velocity [m/s] and mass [kg].
    literal_gravity : bool, optional
        Subtract g once more, the literal eq. (accMain) (docs/deviations.md, deviation 1; default False).
    """
    d = barrier_distances(r, cfg.terrain, cfg.barrier)
    b = cfg.barrier
    p = divert_term(d, ca.DM(b.l1), ca.DM(b.l2), ca.DM(b.l3))
    return law_outputs(law, cfg, t, r, v, m, d, p, literal_gravity=literal_gravity)


def law_outputs(law: str, cfg: Config, t, r, v, m, d, p, *, literal_gravity: bool = False) -> dict:
    """The outputs of ``law`` at (t, r, v, m) with the barrier distances ``d`` and the divert term ``p`` given.

    :func:`guidance_expressions` is this with the paper's barriers (eq. (rho_ij), the vertical barrier);
    a law whose barriers come from elsewhere (the online barriers of :mod:`mss_casadi.laws.otbu`) passes its own.

    Parameters
    ----------
    law : str
        Registered law name.
    cfg : Config
        The run's configuration.
    t, r, v, m : casadi.SX
        Time [s], position [m], velocity [m/s] and mass [kg].
    d, p : casadi.SX
        Barrier distances d (3) [m] and divert term p (3) [m/s^2] (eq. (p_i)).
    literal_gravity : bool, optional
        As for :func:`guidance_expressions`.
    """
    spec = get_law(law)
    g = ca.DM(cfg.planet.gravity)
    t_go = time_to_go(t, cfg.scenario.t_f, cfg.simulation.t_go_min)
    zz = zem_zev_acceleration(r, v, g, t_go)
    s1, s2 = sliding_surfaces(r, v, t_go, (spec.Lambda or _diagnostic_lambda)(cfg))
    if spec.function is not None or spec.controller is not None:
        shared = dict(zem_zev=zz, s1=s1, s2=s2, p=p, d=d)
        if spec.controller is not None:  # its command is the held one (integrate.closedloop.closed_loop_expressions)
            return _filled({"a_cmd": ca.DM.nan(3)}, shared)
        return _function_law_outputs(spec, cfg, shared, t, r, v, m)
    q = dict(t=t, r=r, v=v, m=m, t_go=t_go, g=g, zem_zev=zz, d=d, p=p, s1=s1, s2=s2)
    assert spec.terms is not None  # Law.__post_init__: exactly one of terms, function, controller
    divert, sliding, Phi = spec.terms(cfg, q)
    a_cmd = zz + divert + sliding
    if literal_gravity:
        a_cmd = a_cmd - g
    return dict(a_cmd=a_cmd, zem_zev=zz, divert=divert, sliding=sliding, s1=s1, s2=s2, Phi=Phi, p=p, d=d)


def _function_law_outputs(spec: Law, cfg: Config, shared: dict, t, r, v, m) -> dict:
    """The outputs of a law given by ``function`` at (t, r, v, m), missing ones filled in (see :meth:`Law.from_function`)."""
    F = user_function(spec.name, cfg)
    res = F.call([t, r, v, m])
    out = {"a_cmd": ca.reshape(res[0], 3, 1)}
    out.update({k: res[i] for i, k in enumerate(F.name_out()) if i > 0 and k in OUTPUTS})
    return _filled(out, shared)


def _filled(out: dict, shared: dict) -> dict:
    """``out`` with every missing output of :data:`OUTPUTS` taken from ``shared`` or NaN (3)."""
    nan3 = ca.DM.nan(3)
    for k in OUTPUTS:
        out.setdefault(k, shared.get(k, nan3))
    return out


@law_cache(64)
def user_function(law: str, cfg: Config) -> ca.Function:
    """The ``casadi.Function`` of a law given by ``function``, built for ``cfg`` and checked for its form.

    A :class:`ConfigError` names the law and what is wrong: not a ``casadi.Function``, not four
    inputs of sizes 1, 3, 3, 1 (t, r, v, m), a first output that is not 3 x 1.

    Parameters
    ----------
    law : str
        Name of a registered law given by ``function``.
    cfg : Config
        The configuration the function is built for.
    """
    spec = get_law(law)
    where = f"guidance law {law!r}{f' ({spec.source})' if spec.source else ''}"
    if spec.function is None:
        raise ConfigError(f"{where} is not a law given by function (Law.from_function)")
    try:
        with law_code():  # the user's code: its prints go to stderr, its sys.exit is an error of the law
            F = spec.function(cfg)
    except ConfigError:
        raise
    except Exception as exc:  # a user's code: say whose it is and what it raised
        raise ConfigError(f"{where}: building it for the configuration raised {raised(exc)}") from exc
    if not isinstance(F, ca.Function):
        raise ConfigError(
            f"{where}: NAME(cfg) must return a casadi.Function of (t, r, v, m), got {type(F).__name__}; "
            f"e.g. return casadi.Function('law', [t, r, v, m], [a_cmd])"
        )
    sizes = [F.size_in(i) for i in range(F.n_in())]
    if F.n_in() != 4 or [s[0] * s[1] for s in sizes] != [1, 3, 3, 1]:
        raise ConfigError(
            f"{where}: the function must take (t, r, v, m) of sizes 1, 3, 3, 1; it takes {F.n_in()} inputs of sizes "
            f"{[f'{a}x{b}' for a, b in sizes]}"
        )
    if F.n_out() < 1 or F.size1_out(0) * F.size2_out(0) != 3:
        got = f"{F.size1_out(0)}x{F.size2_out(0)}" if F.n_out() else "no output"
        raise ConfigError(f"{where}: its first output must be the 3x1 commanded thrust acceleration a_cmd; it is {got}")
    return F


def make_controller(law: str, cfg: Config):
    """A new controller object of the controller law ``law`` (:meth:`Law.from_controller`), built for ``cfg``.

    Its ``reset()``, if it has one, is called. A :class:`ConfigError` names the law and what is wrong:
    the factory raised, or returned something that is not a callable object (e.g. a casadi.Function,
    whose place is :meth:`Law.from_function`).

    Parameters
    ----------
    law : str
        Registered controller law name.
    cfg : Config
        The run's configuration.
    """
    spec = get_law(law)
    where = f"guidance law {law!r}{f' ({spec.source})' if spec.source else ''}"
    if spec.controller is None:
        raise ConfigError(f"{where} is not a controller law (Law.from_controller)")
    try:
        with law_code():  # the user's code: its prints go to stderr, its sys.exit is an error of the law
            obj: typing.Any = spec.controller(cfg)  # a user's object: called, maybe with reset() and rate_hz
            if isinstance(obj, ca.Function) or not callable(obj):
                raise ConfigError(
                    f"{where}: NAME(cfg) must return a controller object called as obj(t, r, v, m) -> a_cmd, got "
                    f"{type(obj).__name__}; give the object a __call__(self, t, r, v, m) method"
                )
            if callable(getattr(obj, "reset", None)):
                obj.reset()
    except ConfigError:
        raise
    except Exception as exc:  # a user's code: say whose it is and what it raised
        raise ConfigError(f"{where}: building the controller raised {raised(exc)}") from exc
    return obj


def controller_command(obj, law: str, t: float, r, v, m: float) -> np.ndarray:
    """``obj(t, r, v, m)`` as a float array of 3 (a ConfigError naming the law if it raises or is not 3 values).

    Parameters
    ----------
    obj : callable
        The controller object (:func:`make_controller`).
    law : str
        Law name, for the message.
    t, m : float
        Time [s] and mass [kg].
    r, v : array_like
        Position [m] and velocity [m/s] (as the navigation sees them).
    """
    try:
        with law_code():  # the user's code: its prints go to stderr, its sys.exit is an error of the law
            a = np.asarray(obj(float(t), np.array(r, dtype=float), np.array(v, dtype=float), float(m)), dtype=float)
    except Exception as exc:
        kind, _, text = raised(exc).partition(": ")
        raise ConfigError(
            f"guidance law {law!r}: the controller raised {kind} at t = {t:.3f} s{': ' + text if text else ''}"
        ) from exc
    if a.size != 3:
        raise ConfigError(
            f"guidance law {law!r}: the controller must return the 3 components of a_cmd [m/s^2], got shape {a.shape}"
        )
    return a.reshape(3)


@law_cache(64)
def guidance_function(law: str, cfg: Config, literal_gravity: bool = False) -> ca.Function:
    """The law as ``casadi.Function(t, r, v, m) -> OUTPUTS`` (SX, cached per configuration).

    Parameters
    ----------
    law : str
        Registered law name.
    cfg : Config or RuntimeModel
        The configuration the function is built for (a :class:`~mss_casadi.laws.runparams.RuntimeModel`: a fifth input
        ``theta``, the run-time t_f and gains).
    literal_gravity : bool, optional
        Build the literal eq. (accMain) (docs/deviations.md, deviation 1; default False).
    """
    check_law(law)
    t, r, v, m = ca.SX.sym("t"), ca.SX.sym("r", 3), ca.SX.sym("v", 3), ca.SX.sym("m")
    view, theta = bind(cfg)  # a RuntimeModel: t_f and gains are the input theta (mss_casadi.laws.runparams)
    out = guidance_expressions(law, view, t, r, v, m, literal_gravity=literal_gravity)
    names = ["t", "r", "v", "m"] + ["theta"] * len(theta)
    return ca.Function(law.replace("-", "_"), [t, r, v, m, *theta], [out[k] for k in OUTPUTS], names, list(OUTPUTS))


# ------------------------------------------------------------- built-in laws


def _diagnostic_lambda(cfg: Config) -> float:
    return DIAGNOSTIC_LAMBDA
