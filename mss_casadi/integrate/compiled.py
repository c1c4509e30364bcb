"""Compilation of CasADi functions into shared libraries cached on disk (the campaign integrator's C code).

CasADi's code generator writes the C source of a function; it is compiled once with the system C compiler (flags:
-O1, no fast-math, no FMA contraction: :data:`_CFLAGS`) into a shared library in the cache folder (``MSS_CASADI_CACHE``, default
``~/.cache/mss-casadi``), named by a hash of the source, the flags and CasADi's version: a changed model or
integrator gets a new library, and every process loads the cached one. Without a compiler (or with
``MSS_CASADI_NO_COMPILE=1``) the function itself is returned (CasADi's virtual machine: slower, same model).
Before compiling, a line on stderr says how many models and about how long (``MSS_CASADI_QUIET=1``: silent).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

from mss_casadi.errors import ConfigError

__all__ = ["compile_function", "compile_functions", "compiled_available", "OPT_LEVEL_ENV"]


def _cache_dir() -> Path:
    return Path(os.environ.get("MSS_CASADI_CACHE") or Path.home() / ".cache" / "mss-casadi")


def _compiler() -> str | None:
    if os.environ.get("MSS_CASADI_NO_COMPILE", "") not in ("", "0"):
        return None
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def compiled_available() -> bool:
    """True when a C compiler is found (and compilation is not turned off)."""
    return _compiler() is not None


#: The compiler's flags. -O1, not -O2: the generated period functions are long straight-line code, which -O1 compiles
#: 30-45 % faster at the same speed of the compiled code (period functions of MSS-OTALG, aug. OSG and OGL, 0.4-0.7
#: million characters, on a free core: 8.6 / 5.2 / 3.1 s at -O1 against 12.3 / 8.2 / 5.7 s at -O2, each call within
#: 10 % of -O2's, ``benchmarks/bench_compile.py``). Without fast-math and FMA contraction the optimisation level
#: does not change the arithmetic (x86-64's SSE2 floating point): the same bits at -O0, -O1 and -O2, tested. -O0
#: compiles 3-5x faster again but its code runs 3x slower.
_CFLAGS = ("-O1", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off")
#: Environment variable: the optimisation level, 0-3 (unset: :data:`_CFLAGS`' 1). "2" compiles as before this
#: version (the baseline of ``benchmarks/bench_compile.py``). The level is part of a library's name in the cache,
#: so libraries of different levels sit side by side.
OPT_LEVEL_ENV = "MSS_CASADI_OPT_LEVEL"
#: Compile time at each level relative to -O1 (measured on MSS-OTALG's period function; -O3 taken as -O2).
_LEVEL_COST = {"0": 2.6 / 8.6, "1": 1.0, "2": 12.3 / 8.6, "3": 12.3 / 8.6}


def _level() -> str:
    """The optimisation level: :data:`OPT_LEVEL_ENV`, else 1."""
    level = os.environ.get(OPT_LEVEL_ENV, "").strip()
    if level in ("", "1"):
        return "1"
    if level not in _LEVEL_COST:
        raise ConfigError(
            f"{OPT_LEVEL_ENV} = {level!r} is not an optimisation level; give 0, 1, 2 or 3 (or unset it for 1)"
        )
    return level


def _cflags() -> tuple[str, ...]:
    """The compiler's flags: :data:`_CFLAGS` at the level of :func:`_level`."""
    return (f"-O{_level()}", *_CFLAGS[1:])


def compile_function(fun: ca.Function) -> tuple[ca.Function, bool]:
    """``(function, compiled)``: ``fun`` as a compiled shared library, or ``fun`` itself as fallback.

    The C source from CasADi's code generator is hashed (with the compiler flags and CasADi's version) to name
    the library in the cache folder, so a library is compiled once per model and reused by every process.
    Contraction into fused multiply-adds is off so that results do not depend on the CPU's instruction set.

    Parameters
    ----------
    fun : casadi.Function
        The function to compile.

    Returns
    -------
    tuple of (casadi.Function, bool)
    """
    return compile_functions([fun])[0]


def compile_functions(funs: Sequence[ca.Function], jobs: int | None = None) -> list[tuple[ca.Function, bool]]:
    """:func:`compile_function` of several functions; the missing libraries are compiled side by side.

    The C sources are generated one after another (CasADi's code generator), the compilers run side by side.

    Parameters
    ----------
    funs : sequence of casadi.Function
        The functions to compile.
    jobs : int or None, optional
        Compilers at most at once (None: the number of cores).

    Returns
    -------
    list of tuple of (casadi.Function, bool)
        One ``(function, compiled)`` per function, in order.
    """
    cc = _compiler()
    if cc is None:
        return [(f, False) for f in funs]
    libs = [_library(f) for f in funs]
    todo = {str(lib): (f.name(), src, lib) for f, (src, lib) in zip(funs, libs) if not lib.exists()}
    n_jobs = max(1, min(len(todo), jobs or os.cpu_count() or 1))
    t0 = time.perf_counter()
    if todo:
        _say(
            f"compiling {len(todo)} model{'s' if len(todo) > 1 else ''} of the campaign integrator into "
            f"{_cache_dir()} (first run only, about {_estimate_s(todo.values(), n_jobs):.0f} s on {n_jobs} "
            f"core{'s' if n_jobs > 1 else ''}) ..."
        )
    with ThreadPoolExecutor(max_workers=n_jobs) as pool:
        errors = dict(zip(todo, pool.map(lambda job: _build(cc, *job), todo.values())))
    if todo:
        _say(f"compiled {len(todo)} model{'s' if len(todo) > 1 else ''} in {time.perf_counter() - t0:.0f} s")
    out = []
    for f, (_, lib) in zip(funs, libs):
        if errors.get(str(lib)):
            warnings.warn(
                f"compiling the campaign integrator failed ({errors[str(lib)]}); "
                f"falling back to CasADi's virtual machine (slower, same model)",
                RuntimeWarning,
                stacklevel=3,
            )
            out.append((f, False))
        else:
            out.append((ca.external(f.name(), str(lib)), True))
    return out


#: Seconds of compiling per character of generated C code at :data:`_CFLAGS` on one core (measured: a 690,939-character
#: period function of MSS-OTALG compiles in 8.6 s at -O1 on a free core of this project's 2-core machine).
_SECONDS_PER_CHAR = 8.6 / 690_939
#: The same for the lines of numeric literals (an elevation map's interpolant table, most of a map model's source),
#: which the compiler only parses: MSS-OTALG's period function over a 1001 x 1001 map (871,160 characters of code,
#: 24,690,115 of table, :func:`_source_chars`) compiles in 13.3 s on a free core, 1.3 s more than its code alone.
_SECONDS_PER_DATA_CHAR = 1.3 / 24_690_000
_DATA_LINE = re.compile(r"[\s{}]*[-+]?[0-9][0-9eE.+\-, {}]*[,;]?\s*")


def _source_chars(src: str) -> tuple[int, int]:
    """(characters of code, characters of numeric-literal lines) of a generated C source."""
    data = sum(len(line) for line in src.splitlines() if len(line) > 40 and _DATA_LINE.fullmatch(line))
    return len(src) - data, data


def _estimate_s(jobs, n_jobs: int) -> float:
    """About how long compiling ``jobs`` ((name, source, library) each) takes on ``n_jobs`` cores."""
    total = 0.0
    for _, src, _ in jobs:
        code, data = _source_chars(src)
        total += code * _SECONDS_PER_CHAR * _LEVEL_COST[_level()] + data * _SECONDS_PER_DATA_CHAR
    return total / n_jobs


def _say(text: str) -> None:
    """A line on stderr (what a first run waits for), unless ``MSS_CASADI_QUIET`` is set."""
    if os.environ.get("MSS_CASADI_QUIET", "") in ("", "0"):
        print(text, file=sys.stderr, flush=True)


def _library(fun: ca.Function) -> tuple[str, Path]:
    """(C source, library path in the cache) of ``fun``."""
    name = fun.name()
    cg = ca.CodeGenerator(name + ".c", {"with_header": False})
    cg.add(fun)
    src = cg.dump()
    key = hashlib.sha256((src + " ".join(_cflags()) + ca.__version__).encode()).hexdigest()[:20]  # type: ignore[attr-defined]
    return src, _cache_dir() / f"{name}_{key}.so"


def _build(cc: str, name: str, src: str, lib: Path) -> str:
    """Compile ``src`` into ``lib``; "" on success, else what went wrong."""
    try:
        lib.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
            c_file = Path(tmp) / f"{name}.c"
            c_file.write_text(src)
            so_tmp = Path(tmp) / f"{name}.so"
            subprocess.run([cc, *_cflags(), "-o", str(so_tmp), str(c_file), "-lm"], check=True, capture_output=True)
            os.replace(so_tmp, lib)  # atomic: concurrent builders of the same key agree
    except (OSError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, "stderr", b"") or b""
        return f"{exc}; {detail.decode(errors='replace')[:200]}"
    return ""
