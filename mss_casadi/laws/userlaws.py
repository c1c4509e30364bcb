"""User laws: a guidance law written by a user, loaded from a file, a module, a TOML table or a package.

A law is a callable ``NAME(cfg) -> casadi.Function`` of ``(t, r, v, m)`` whose first output is the
commanded thrust acceleration ``a_cmd`` (3x1, gravity compensation included, as the built-in laws);
further outputs are optional and named from :data:`mss_casadi.laws.registry.OUTPUTS`
(:meth:`mss_casadi.laws.registry.Law.from_function`). It is given as

* a spec ``path/to/file.py:NAME`` or ``package.module:NAME`` (:func:`load_law`, every ``--law`` /
  ``--laws`` option through :func:`resolve_laws`);
* a top-level ``[laws]`` table of a TOML configuration, ``name = "spec"`` (paths relative to the
  TOML file; :func:`load_table`, run by :func:`mss_casadi.model.config.load_config`, notes the entries, each
  loaded when a command names it);
* in Python, ``laws.registry.register_law(Law.from_function(...))``;
* an installed package's entry point of the group :data:`ENTRY_POINT_GROUP`
  (``my-law = "my_pkg.laws:my_law"``), looked up when a law name is not registered.

The law's name is the object's ``name`` attribute if it has one, else ``NAME`` with ``_`` as ``-``
(``my_law`` -> ``my-law``); ``label``, ``color`` and ``description`` attributes are used the same
way. Its :attr:`~mss_casadi.laws.registry.Law.source` is ``<absolute path or module>:NAME sha256=<hash
of the file>``, from which a fresh process re-loads it (:func:`ensure_laws`: campaign workers do
not share the parent's registry) and which campaign identities record (:func:`identity_sources`).

Bad laws are a one-line :class:`~mss_casadi.errors.ConfigError` naming the law, its source and the
fix: a missing file or module, a missing name, an object that is not callable, or that raises when
built (at load); the wrong form or a non-finite ``a_cmd`` at the initial state (:func:`check_laws`,
where a run or campaign starts). A law's code runs under :class:`mss_casadi.laws.usercode.law_code`: its prints go
to stderr, its ``sys.exit`` is an error of the law.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import math
import re
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca

from mss_casadi.errors import ConfigError
from mss_casadi.laws.builtin import LAWS
from mss_casadi.laws.registry import Law, get_law, guidance_function, law_names, register_law
from mss_casadi.laws.usercode import law_code, raised
from mss_casadi.model.config import Config, register_table_loader

__all__ = [
    "register_laws_table",
    "ENTRY_POINT_GROUP",
    "is_spec",
    "load_law",
    "resolve_law",
    "resolve_laws",
    "load_table",
    "entry_point_law",
    "law_sources",
    "ensure_laws",
    "identity_sources",
    "check_laws",
]

#: Entry-point group of installed packages' laws (name = "package.module:NAME").
ENTRY_POINT_GROUP = "mss_casadi.laws"
#: Plot colours given in turn to user laws without a ``color`` attribute (the built-ins use the others).
_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:red")
_SOURCE_RE = re.compile(r"(?P<spec>.+) sha256=(?P<sha>[0-9a-f]*)")
_FIX = "give FILE.py:NAME or package.module:NAME, e.g. --law examples/zem_zev.py:zem_zev"
#: Laws loaded in this process: (source, name asked for) -> law name (re-loading one is a no-op).
_LOADED: dict[tuple[str, str | None], str] = {}
#: ``[laws]`` entries of the configurations read in this process: name -> (spec, folder of the TOML file); each is
#: loaded when a command names it (:func:`resolve_law`), not when its configuration is read.
_TABLE: dict[str, tuple[str, Path]] = {}


def is_spec(text: str) -> bool:
    """True for ``FILE.py:NAME`` / ``package.module:NAME`` (a law name has no ``:``).

    Parameters
    ----------
    text : str
        A law name or a spec.

    Returns
    -------
    bool
        Whether ``text`` is a string with a ``:``.
    """
    return isinstance(text, str) and ":" in text


def _split(spec: str) -> tuple[str, str]:
    target, _, attr = spec.rpartition(":")
    if not target or not attr.isidentifier():
        raise ConfigError(f"law spec {spec!r} is not FILE.py:NAME or package.module:NAME (NAME a Python name); {_FIX}")
    return target, attr


def _is_file(target: str) -> bool:
    return target.endswith(".py") or "/" in target or "\\" in target


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _locate(spec: str, base_dir: str | Path | None) -> tuple[str, str, Path | None]:
    """(canonical target, NAME, file of the code or None) of ``spec``; a file target made absolute."""
    target, attr = _split(spec)
    if not _is_file(target):
        return target, attr, None
    path = Path(target).expanduser()
    if not path.is_absolute():
        path = Path(base_dir or ".") / path
    path = path.resolve()
    if not path.is_file():
        where = (
            f" (relative to {str(Path(base_dir).resolve())!r})" if base_dir and not Path(target).is_absolute() else ""
        )
        raise ConfigError(f"law {spec!r}: no file {str(path)!r}{where}; check the path, {_FIX}")
    return str(path), attr, path


def _import(target: str, path: Path | None, sha: str, spec: str):
    """The module of ``target``: a file executed under a name of its hash, or an imported module."""
    try:
        with law_code():  # the user's code: its prints go to stderr, its sys.exit is an error of the law
            return _exec(target, path, sha)
    except ModuleNotFoundError as exc:
        if path is None and exc.name and (target == exc.name or target.startswith(exc.name + ".")):
            raise ConfigError(
                f"law {spec!r}: no module named {exc.name!r}; install it, check PYTHONPATH, "
                f"or give a file path instead ({_FIX})"
            ) from None
        raise ConfigError(
            f"law {spec!r}: loading it raised ModuleNotFoundError: {exc}; install what it imports"
        ) from None
    except Exception as exc:  # the user's code: say whose it is
        raise ConfigError(f"law {spec!r}: loading it raised {raised(exc)}; fix the file") from None


def _exec(target: str, path: Path | None, sha: str):
    """:func:`_import`'s module, the user's code run."""
    if path is None:
        return importlib.import_module(target)
    modname = f"_mss_casadi_user_{re.sub(r'[^0-9a-zA-Z_]', '_', path.stem)}_{sha[:16]}"
    if modname in sys.modules:
        return sys.modules[modname]
    folder = str(path.parent)
    if folder not in sys.path:  # as for a script: the file's own folder is importable (its helper modules)
        sys.path.append(folder)
    mspec = importlib.util.spec_from_file_location(modname, path)
    if mspec is None or mspec.loader is None:  # no loader for its suffix (e.g. a .txt file)
        raise ImportError(f"no Python loader for {str(path)!r} (a law file is FILE.py)")
    module = importlib.util.module_from_spec(mspec)
    sys.modules[modname] = module  # dataclasses and pickling look a module up by name
    try:
        mspec.loader.exec_module(module)
    except BaseException:
        del sys.modules[modname]
        raise
    return module


def _law_name(attr: str, obj, name: str | None) -> str:
    given = name or getattr(obj, "name", None)
    return given if isinstance(given, str) else attr.replace("_", "-").lower()


def _law_of(name: str, obj, source: str, attr: str) -> Law:
    """The registry entry of ``obj``: a function law, or (``NAME(cfg)`` gives a callable) a controller."""
    where = f"guidance law {name!r} ({source})"
    try:
        with law_code():
            built = obj(Config())
    except ConfigError:
        raise
    except Exception as exc:  # a user's code
        raise ConfigError(
            f"{where}: building it, {attr}(cfg) with the default configuration, raised {raised(exc)}; fix the law"
        ) from None
    used = {get_law(n).color for n in law_names()}
    color = getattr(obj, "color", None) or next((c for c in _COLORS if c not in used), _COLORS[0])
    doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
    kw: dict[str, Any] = dict(
        label=getattr(obj, "label", None),
        color=color,
        description=getattr(obj, "description", None) or (doc[0] if doc else ""),
        source=source,
    )
    if not isinstance(built, ca.Function) and callable(built):
        if not hasattr(Law, "from_controller"):
            raise ConfigError(
                f"{where}: {attr}(cfg) returned a {type(built).__name__}, a controller object; "
                f"controllers are not supported yet: return a casadi.Function of (t, r, v, m)"
            )
        return Law.from_controller(name, obj, **kw)
    return Law.from_function(name, obj, **kw)


def load_law(spec: str, *, base_dir: str | Path | None = None, name: str | None = None, replace: bool = False) -> str:
    """Register the law of ``spec`` (``FILE.py:NAME`` or ``package.module:NAME``) and return its name.

    Loading the same source again returns the same name; another source under a taken name is a
    ConfigError unless ``replace``.

    Parameters
    ----------
    spec : str
        ``FILE.py:NAME`` or ``package.module:NAME``.
    base_dir : str or pathlib.Path or None, optional
        Folder of a relative file path (default None: the working directory).
    name : str or None, optional
        The law's name (default None: the object's ``name``, else ``NAME`` with ``-`` for ``_``).
    replace : bool, optional
        Redefine a name taken by another law (default False).

    Returns
    -------
    str
        The registered law's name.

    Raises
    ------
    ConfigError
        For a bad spec, a missing file, module or name, an object that is not callable or raises when
        built, or a taken name.
    """
    if not is_spec(spec):
        raise ConfigError(f"law spec {spec!r} has no ':NAME'; {_FIX}")
    target, attr, path = _locate(spec, base_dir)
    sha = _sha256(path) if path is not None else ""
    module = _import(target, path, sha, spec)
    if path is None and getattr(module, "__file__", None):
        sha = _sha256(Path(module.__file__))
    source = f"{target}:{attr} sha256={sha}"
    known = _LOADED.get((source, name))
    if known and known in law_names() and get_law(known).source == source:
        return known
    if not hasattr(module, attr):
        public = sorted(k for k, v in vars(module).items() if callable(v) and not k.startswith("_"))[:12]
        raise ConfigError(
            f"law {spec!r}: {target!r} has no {attr!r}; it defines {public or 'no public callable'}; "
            f"check the name after ':'"
        )
    obj = getattr(module, attr)
    if not callable(obj):
        raise ConfigError(
            f"law {spec!r}: {attr} is a {type(obj).__name__}, not callable; a law is a function "
            f"NAME(cfg) returning casadi.Function('law', [t, r, v, m], [a_cmd])"
        )
    law_name = _law_name(attr, obj, name)
    if law_name in law_names() and not replace:
        old = get_law(law_name).source
        if old == source:
            _LOADED[(source, name)] = law_name
            return law_name
        raise ConfigError(
            f"law {spec!r}: the name {law_name!r} is taken by {'a built-in law' if not old else old}; "
            f"give the law another name (set {attr}.name = 'my-name' in its file, or a key of a TOML "
            f"[laws] table)"
        )
    register_law(_law_of(law_name, obj, source, attr), replace=replace)
    _LOADED[(source, name)] = law_name
    return law_name


def entry_point_law(name: str) -> str | None:
    """Register the installed law called ``name`` (entry-point group :data:`ENTRY_POINT_GROUP`); None if none.

    Parameters
    ----------
    name : str
        Entry-point name.

    Returns
    -------
    str or None
        The registered law's name, None if no installed package gives ``name``.
    """
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return load_law(ep.value, name=name)
    return None


def resolve_law(item: str, *, base_dir: str | Path | None = None) -> str:
    """The registered name of ``item``: a law name (a ``[laws]`` entry, registered, or an installed entry point) or a
    spec; a ``[laws]`` entry or a spec is loaded here.

    An unknown name is returned as it is, for the caller's check to name the choices.

    Parameters
    ----------
    item : str
        A law name or a spec (:func:`load_law`).
    base_dir : str or pathlib.Path or None, optional
        Folder of a relative file path (default None: the working directory).

    Returns
    -------
    str
        The law's name.
    """
    if is_spec(item):
        return load_law(item, base_dir=base_dir)
    if isinstance(item, str) and item in _TABLE:  # a [laws] entry: loaded now that a command uses it
        spec, folder = _TABLE[item]
        return load_law(spec, base_dir=folder, name=item)
    if item in law_names():
        return item
    found = entry_point_law(item) if isinstance(item, str) else None
    return found or item  # an unknown name: the caller's check names the choices


def resolve_laws(items: Iterable[str] | None, *, base_dir: str | Path | None = None) -> tuple[str, ...] | None:
    """:func:`resolve_law` of each item (None stays None: the command's default laws).

    Parameters
    ----------
    items : iterable of str or None
        Law names and specs.
    base_dir : str or pathlib.Path or None, optional
        Folder of a relative file path (default None: the working directory).

    Returns
    -------
    tuple of str or None
        The laws' names.
    """
    return None if items is None else tuple(resolve_law(x, base_dir=base_dir) for x in items)


def load_table(table, base_dir: Path) -> None:
    """Note the laws of a TOML ``[laws]`` table, ``name = "FILE.py:NAME"`` (paths relative to ``base_dir``).

    Nothing is imported here: an entry is loaded (:func:`load_law`) when a command names it
    (:func:`resolve_law`), so a command that flies none of the table's laws runs none of their code.

    Parameters
    ----------
    table : dict
        The table: law name -> spec.
    base_dir : pathlib.Path
        Folder of the TOML file.

    Raises
    ------
    ConfigError
        If ``table`` is not a table or a value is not a string.
    """
    if not isinstance(table, dict):
        raise ConfigError(f'[laws] must be a table of name = "FILE.py:NAME", got {table!r}')
    for key, spec in table.items():
        if not isinstance(spec, str):
            raise ConfigError(f'[laws] {key} = {spec!r} must be a string "FILE.py:NAME" or "package.module:NAME"')
        _TABLE[key] = (spec, Path(base_dir))


def law_sources(names: Sequence[str]) -> tuple[tuple[str, str], ...]:
    """(name, source) of each law of ``names`` that is not built in (its source, or a note that it has none).

    Parameters
    ----------
    names : sequence of str
        Law names; built-in and unregistered names are skipped.

    Returns
    -------
    tuple of (str, str)
        ``(name, source)`` pairs.
    """
    names = [n for n in names if isinstance(n, str) and n not in LAWS and n in law_names()]
    return tuple((n, get_law(n).source or "registered in Python, no source") for n in names)


def ensure_laws(names: Sequence[str], sources: Sequence[tuple[str, str]]) -> tuple[tuple[str, str], ...]:
    """Register, from ``sources``, those of ``names`` this process lacks (a campaign worker).

    Each file is checked to still have its hash.

    Parameters
    ----------
    names : sequence of str
        Law names.
    sources : sequence of (str, str)
        ``(name, source)`` pairs, as :func:`law_sources` gives them.

    Returns
    -------
    tuple of (str, str)
        :func:`law_sources` of ``names``.

    Raises
    ------
    ConfigError
        If a source cannot be re-loaded (a law registered in Python) or its file changed.
    """
    given, have = dict(sources), dict(law_sources(names))
    for n in names:
        src = given.get(n)
        if src is None or have.get(n) == src:
            continue
        m = _SOURCE_RE.fullmatch(src)
        if m is None:
            raise ConfigError(
                f"guidance law {n!r} ({src}) cannot be re-loaded in this process: give it as FILE.py:NAME, "
                f"or register it at the top level of the script that runs the campaign"
            )
        got = load_law(m["spec"], name=n, replace=n in law_names())
        if get_law(got).source != src:
            raise ConfigError(
                f"guidance law {n!r}: its code changed since the campaign started ({src} then, "
                f"{get_law(got).source} now); run the campaign again"
            )
    return law_sources(names)


def identity_sources(sources: Sequence[tuple[str, str]]) -> dict[str, str]:
    """The user laws' part of a campaign identity: NAME and file hash of each law, not its folder.

    A law moved with its file is the same law; a changed file is another.

    Parameters
    ----------
    sources : sequence of (str, str)
        ``(name, source)`` pairs (:func:`law_sources`).

    Returns
    -------
    dict of str to str
        Law name -> ``<file name or module>:NAME sha256=<hash>`` (a source in another form as it is).
    """
    out = {}
    for n, src in sources:
        m = _SOURCE_RE.fullmatch(src)
        out[n] = (
            f"{Path(m['spec']).name if _is_file(m['spec'].rpartition(':')[0]) else m['spec']} sha256={m['sha']}"
            if m
            else src
        )
    return out


def check_laws(names: Sequence[str], cfg: Config) -> None:
    """Build each user law of ``names`` for ``cfg`` and evaluate it at the initial state (t = 0, r0, v0, m0).

    Built-in laws and laws that are not functions are left alone.

    Parameters
    ----------
    names : sequence of str
        Registered law names.
    cfg : Config
        The run's configuration.

    Raises
    ------
    ConfigError
        Naming the law, its source and what is wrong: its form, an exception, a non-finite a_cmd.
    """
    for n in names:
        law = get_law(n)
        if n in LAWS or law.function is None:
            continue
        where = f"guidance law {n!r} ({law.source or 'registered in Python'})"
        sc = cfg.scenario
        try:  # t_f = "auto" is chosen per run: the form is checked at the paper's 100 s
            fn = guidance_function(n, cfg if not isinstance(sc.t_f, str) else cfg.with_(scenario={"t_f": 100.0}))
            with law_code():  # a casadi.Callback in the law runs Python
                a = fn(0.0, ca.DM(sc.r0), ca.DM(sc.v0), cfg.vehicle.m0)[0]
        except ConfigError:
            raise
        except Exception as exc:  # CasADi or the user's code
            text = raised(exc).splitlines()[0][:300]
            raise ConfigError(f"{where}: evaluating it at the initial state raised {text}; fix the law") from None
        values = [float(x) for x in ca.DM(a).full().ravel()]
        if not all(math.isfinite(x) for x in values):
            raise ConfigError(
                f"{where}: a_cmd = {values} at the initial state (t = 0, r0 = {list(sc.r0)}, "
                f"v0 = {list(sc.v0)}, m0 = {cfg.vehicle.m0:g}) is not finite; the command must be "
                f"finite there (look for a division by zero or a norm of a zero vector)"
            )


def register_laws_table() -> None:
    """Let :func:`mss_casadi.model.config.load_config` read a TOML file's ``[laws]`` table (the package's
    ``__init__`` calls it)."""
    register_table_loader("laws", load_table)
