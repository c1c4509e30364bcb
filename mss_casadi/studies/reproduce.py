"""One command reproduces the paper: every step writes its figures and tables under one folder.

Steps (run in order, each timed): the nominal example, the comparison in both
perturbation cases, the Monte Carlo campaign, the fuel-optimality gap study,
the symbolic checks, the realism study (every law under sampled guidance,
navigation errors and thrust limits), the terrain study (every law over synthetic maps and a real DEM) and, beyond the paper, the nominal state flown with the final time
chosen automatically and with the convex reference re-solved in the loop, and the final-time rules side by side. A step reuses finished results (the campaign store), so an
interrupted reproduction resumes. A manifest (``manifest.json`` and
``config.toml``) records package versions, seeds, the configuration and the
wall time of each step.
"""

from __future__ import annotations

import importlib.metadata
import json
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from mss_casadi import validate
from mss_casadi.errors import ConfigError
from mss_casadi.model.config import Config, config_to_toml
from mss_casadi.outputs import jsonable
from mss_casadi.studies import get_study

__all__ = ["Step", "STEPS", "RunOptions", "reproduce", "package_versions", "campaign_store"]


#: Monte Carlo states of the full and the quick reproduction, of the quick gap study and of the quick
#: realism study (per condition).
FULL_N, QUICK_N, QUICK_GAP_N, QUICK_REALISM_N = 300, 30, 10, 4
#: Seeds of the steps that draw, unless ``reproduce(seed=...)`` gives one seed for all: the campaign
#: (initial states and thrust errors of the Monte Carlo and gap steps) and the symbolic checks' random
#: points (the README's numbers are at these seeds). The nominal and comparison runs use the
#: configuration's ``scenario.seed``.
CAMPAIGN_SEED, CHECKS_SEED = 0, 6


@dataclass(frozen=True)
class RunOptions:
    """What a reproduction was asked for; every step's options are derived from it."""

    out: Path
    """Folder every step writes into."""
    quick: bool = False
    """Small campaigns and fewer check points."""
    workers: int | None = None
    """Processes of the campaign steps: 0 runs in this process, None all cores."""
    progress: bool = True
    """Show progress bars on stderr."""
    seed: int | None = None
    """One seed for every step that draws (None: :data:`CAMPAIGN_SEED`, :data:`CHECKS_SEED` and the
    configuration's ``scenario.seed``)."""
    store_dir: Path | None = None
    """Folder of the campaign steps' stores (None: ``out``); the command line's default is the commands' own,
    ``results/``, so that ``montecarlo``, ``gap`` and ``realism`` find the reproduction's runs."""
    cfg: Config = field(default_factory=Config)
    """Configuration of every step (its campaign names the store, :func:`campaign_store`)."""

    @property
    def stores(self) -> Path:
        """Folder of the stores: ``store_dir``, else ``out``."""
        return self.out if self.store_dir is None else Path(self.store_dir)

    @property
    def campaign_seed(self) -> int:
        """Seed of the Monte Carlo, gap and realism steps: ``seed``, else :data:`CAMPAIGN_SEED`."""
        return CAMPAIGN_SEED if self.seed is None else self.seed

    @property
    def checks_seed(self) -> int:
        """Seed of the symbolic checks' random points: ``seed``, else :data:`CHECKS_SEED`."""
        return CHECKS_SEED if self.seed is None else self.seed


def _campaign(cfg: Config, n: int, seed: int = CAMPAIGN_SEED):
    from mss_casadi.campaign.spec import CampaignConfig

    return CampaignConfig(n=n, seed=seed, base=cfg)


#: Name of the campaign store in a reproduction's folder before the store was named by its campaign id; a folder
#: that holds one keeps using it.
LEGACY_STORE = "campaign.sqlite"


def campaign_store(run: RunOptions) -> Path:
    """The store of the Monte Carlo and gap steps: the campaign's own in :attr:`RunOptions.stores`.

    That is :meth:`~mss_casadi.campaign.spec.CampaignConfig.default_store` of the campaign (``montecarlo-<campaign
    id>.sqlite``), the file ``mss-casadi montecarlo`` and ``gap`` open for the same campaign, unless the folder
    holds a :data:`LEGACY_STORE` of an earlier reproduction.

    Parameters
    ----------
    run : RunOptions
        The reproduction's options (configuration, seed, folders).

    Returns
    -------
    pathlib.Path
        The store's path.
    """
    legacy = run.stores / LEGACY_STORE
    if legacy.exists():
        return legacy
    return _campaign(run.cfg, QUICK_N if run.quick else FULL_N, run.campaign_seed).default_store(run.stores)


def _progress_options(run: RunOptions) -> dict:
    return {"progress": run.progress}


def _montecarlo_options(run: RunOptions) -> dict:
    return dict(
        n=QUICK_N if run.quick else FULL_N,
        seed=run.campaign_seed,
        store=campaign_store(run),
        workers=run.workers,
        progress=run.progress,
    )


def _gap_options(run: RunOptions) -> dict:
    return dict(
        n=QUICK_GAP_N if run.quick else FULL_N,
        seed=run.campaign_seed,
        store=campaign_store(run),
        workers=run.workers,
        progress=run.progress,
    )


def _realism_options(run: RunOptions) -> dict:
    from mss_casadi.analyses.realism import DEFAULT_STORE, QUICK_GRID, RealismGrid

    grid = QUICK_GRID.with_(n=QUICK_REALISM_N) if run.quick else RealismGrid(n=FULL_N)
    return dict(
        grid=grid.with_(seed=run.campaign_seed),
        store=run.stores / DEFAULT_STORE.name,  # the realism command's store when run.stores is results/
        workers=run.workers,
        progress=run.progress,
    )


def _terrain_options(run: RunOptions) -> dict:
    from mss_casadi.analyses.terrain import DEFAULT_STORE, QUICK_GRID, TerrainGrid

    grid = QUICK_GRID if run.quick else TerrainGrid()
    return dict(
        grid=grid.with_(seed=run.campaign_seed),
        store=run.stores / DEFAULT_STORE.name,  # the terrain command's store when run.stores is results/
        workers=run.workers,
        progress=run.progress,
    )


def _tfrules_options(run: RunOptions) -> dict:
    from mss_casadi.studies.tfrules import DEFAULT_STORE

    return dict(
        quick=run.quick,
        seed=run.campaign_seed,
        store=run.stores / DEFAULT_STORE.name,  # the tfrules command's store when run.stores is results/
        workers=run.workers,
        progress=run.progress,
    )


def _checks_options(run: RunOptions) -> dict:
    return dict(
        samples=500 if run.quick else 2000, n_states=2 if run.quick else 6, seed=run.checks_seed, progress=run.progress
    )


@dataclass(frozen=True)
class Step:
    """One step of the reproduction: a study of :mod:`mss_casadi.studies` and its options."""

    name: str
    """The study's name (:data:`mss_casadi.studies.STUDIES`)."""
    options: Callable[[RunOptions], dict]
    """options(run) -> keyword arguments of the study's ``run``."""

    def run(self, cfg: Config, run: RunOptions) -> dict:
        """Run, write and report the study: ``{"files": [...], "numbers": {...}, "markdown": str}``."""
        study = get_study(self.name)
        result = study.run(cfg, **self.options(run))
        files = study.write(result, run.out)
        return {"files": [str(f) for f in files], "numbers": result.to_dict(), "markdown": study.report(result)}


STEPS: list[Step] = [
    Step("nominal", _progress_options),
    Step("compare", _progress_options),
    Step("montecarlo", _montecarlo_options),
    Step("gap", _gap_options),
    Step("checks", _checks_options),
    Step("realism", _realism_options),
    Step("terrain", _terrain_options),
    Step("beyond", _progress_options),
    Step("tfrules", _tfrules_options),
]


#: Names standing for several steps in ``steps`` (``reproduce --steps paper``): ``paper``, the paper's own figures and
#: tables (Figs. bigPlot to landingDispersion, Tables 2-3, the checks of its theorems), without the studies beyond it.
STEP_GROUPS: dict[str, tuple[str, ...]] = {"paper": ("nominal", "compare", "montecarlo", "checks")}


def expand_steps(steps: list[str] | None) -> list[str] | None:
    """``steps`` with each group of :data:`STEP_GROUPS` replaced by its steps, in :data:`STEPS` order, each once.

    Parameters
    ----------
    steps : list of str or None
        Step and group names; None: every step.

    Returns
    -------
    list of str or None
        Step names (None for None).

    Raises
    ------
    ConfigError
        For a name that is neither a step nor a group (the message lists both).

    Examples
    --------
    >>> expand_steps(["paper"])
    ['nominal', 'compare', 'montecarlo', 'checks']
    >>> expand_steps(["terrain", "nominal"])
    ['nominal', 'terrain']
    """
    if steps is None:
        return None
    names = [s.name for s in STEPS]
    wanted = set()
    for name in steps:
        if name in STEP_GROUPS:
            wanted.update(STEP_GROUPS[name])
        elif name in names:
            wanted.add(name)
        else:
            raise ConfigError(f"unknown step {name!r}; choose from {names} or the group {list(STEP_GROUPS)}")
    return [n for n in names if n in wanted]


def package_versions() -> dict[str, str]:
    """Versions of Python and of the installed packages the manifest records.

    Returns
    -------
    dict of str to str
        ``"python"`` and each of mss-casadi, casadi, numpy, scipy, matplotlib, cvxpy, clarabel, dask and
        distributed that is installed.
    """
    out = {"python": platform.python_version()}
    for name in ("mss-casadi", "casadi", "numpy", "scipy", "matplotlib", "cvxpy", "clarabel", "dask", "distributed"):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            pass
    return out


def reproduce(
    cfg: Config | None = None,
    out: str | Path = "results",
    *,
    quick: bool = False,
    workers: int | None = None,
    progress: bool = True,
    steps: list[str] | None = None,
    seed: int | None = None,
    store_dir: str | Path | None = None,
    announce: bool = True,
) -> dict:
    """Run every step (or ``steps``) into ``out``; write ``report.md``, ``manifest.json`` and ``config.toml``.

    ``steps`` reruns some steps and keeps the other steps' sections of the run already in ``out``; it
    is refused when that run had other options (``quick``, ``seed``, the configuration), since one
    folder's ``manifest.json`` and ``config.toml`` describe one run.

    Parameters
    ----------
    cfg : Config or None, optional
        Configuration of every step; None for ``Config()``, the paper's model.
    out : str or pathlib.Path, optional
        Output folder (default ``results``; created if needed).
    quick : bool, optional
        Small campaigns and fewer check points (default False: the full reproduction).
    workers : int or None, optional
        Processes of the campaign steps: 0 runs in this process, W >= 1 a pool of W; None for all cores.
    progress : bool, optional
        Show the steps' progress bars and lines on stderr (default True).
    steps : list of str or None, optional
        Names of the steps to run (of :data:`STEPS`, or a group of :data:`STEP_GROUPS` such as ``"paper"``); None for
        every step.
    seed : int or None, optional
        One seed for every step that draws (:class:`RunOptions`); None for each step's own seed.
    store_dir : str or pathlib.Path or None, optional
        Folder of the campaign steps' stores (:func:`campaign_store`, ``realism.sqlite``); None (default): ``out``.
    announce : bool, optional
        Print each step on stderr as it starts and ends (``step 3/7 montecarlo ...``, ``... done in 132 s``).

    Returns
    -------
    dict
        The manifest as written to ``manifest.json``: ``quick``, ``versions``, ``seed``, ``seeds``,
        ``config_toml`` and, per step, its wall time, files, numbers and Markdown section.

    Raises
    ------
    ConfigError
        If a step name is unknown, ``seed`` is not a non-negative integer, or ``steps`` is given
        for a folder that holds a run with other options.
    """
    cfg = cfg or Config()
    steps = expand_steps(steps)
    if seed is not None:
        seed = validate.integer("seed", seed, 0, "must be a non-negative integer; e.g. 0")
        cfg = cfg.with_(scenario={"seed": seed})
    stores = None if store_dir is None else Path(store_dir)
    run = RunOptions(Path(out), quick=quick, workers=workers, progress=progress, seed=seed, store_dir=stores, cfg=cfg)
    toml = config_to_toml(cfg)
    manifest = {
        "quick": quick,
        "versions": package_versions(),
        "seed": cfg.scenario.seed,
        "seeds": _seeds(cfg, run),
        "steps": {},
    }
    previous = _previous_manifest(run.out) if steps else None
    if previous:  # a partial run keeps the other steps' results of the same run, and only of the same run
        _check_same_run(run.out, steps, previous, manifest, toml)
        manifest["steps"] = {k: v for k, v in previous["steps"].items() if k not in steps}
    run.out.mkdir(parents=True, exist_ok=True)
    (run.out / "config.toml").write_text(toml)
    manifest["config_toml"] = toml
    _run_steps([step for step in STEPS if not steps or step.name in steps], cfg, run, manifest, announce)
    (run.out / "report.md").write_text(_report(manifest, quick))
    return manifest


def _run_steps(todo: list[Step], cfg: Config, run: RunOptions, manifest: dict, announce: bool) -> None:
    """Run ``todo`` in turn into ``manifest["steps"]``, writing ``manifest.json`` after each; announce each on stderr."""
    for k, step in enumerate(todo, 1):
        if announce:
            print(f"step {k}/{len(todo)} {step.name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        res = step.run(cfg, run)
        manifest["steps"][step.name] = {"wall_time_s": time.perf_counter() - t0, **res}
        (run.out / "manifest.json").write_text(json.dumps(jsonable(manifest), indent=2))
        if announce:
            took = manifest["steps"][step.name]["wall_time_s"]
            print(f"step {k}/{len(todo)} {step.name} done in {took:.0f} s ({len(res['files'])} files)", file=sys.stderr)


def _seeds(cfg: Config, run: RunOptions) -> dict:
    """The seed of each step that draws."""
    return {
        "nominal": cfg.scenario.seed,
        "compare": cfg.scenario.seed,
        "montecarlo": run.campaign_seed,
        "gap": run.campaign_seed,
        "checks": run.checks_seed,
        "realism": run.campaign_seed,
        "terrain": run.campaign_seed,
        "beyond": cfg.scenario.seed,
        "tfrules": run.campaign_seed,
    }


def _report(manifest: dict, quick: bool) -> str:
    report = ["# mss-casadi reproduction of Basar & Ghosh, MSS-OTALG", ""]
    seeds = ", ".join(f"{k} {v}" for k, v in manifest["seeds"].items())
    report.append(
        "Each section puts a figure or table of the paper, by its label, next to the project's; "
        "the deviations from the paper are listed in the documentation (docs/deviations.md). "
        f"{'Quick run (small Monte Carlo campaign).' if quick else 'Full run.'} Seeds: {seeds}."
    )
    order = [s.name for s in STEPS if s.name in manifest["steps"]]
    report += ["", *(manifest["steps"][k]["markdown"] for k in order)]
    report += ["", "## Wall time of each step", "", "| step | wall time [s] |", "|---|---|"]
    report += [f"| {k} | {manifest['steps'][k]['wall_time_s']:.1f} |" for k in order]
    return "\n".join(report) + "\n"


def _previous_manifest(out: Path) -> dict | None:
    try:
        prev = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    return prev if isinstance(prev, dict) and isinstance(prev.get("steps"), dict) and prev["steps"] else None


def _check_same_run(out: Path, steps: list[str], prev: dict, now: dict, toml: str) -> None:
    """Refuse ``--steps`` into a folder whose run had other options, naming them and the fix."""
    diffs = []
    if prev.get("quick") != now["quick"]:
        diffs.append(
            f"it is a {'quick' if prev.get('quick') else 'full'} run (--quick "
            f"{'given' if prev.get('quick') else 'not given'}), this one is "
            f"{'quick' if now['quick'] else 'full'}"
        )
    # manifests written before the seeds were recorded used the fixed seeds of that time
    prev_seeds = prev.get("seeds") or {
        "nominal": prev.get("seed"),
        "compare": prev.get("seed"),
        "montecarlo": CAMPAIGN_SEED,
        "gap": CAMPAIGN_SEED,
        "checks": CHECKS_SEED,
    }
    # a step added since that run (no seed recorded for it) does not make it another run
    prev_seeds = {k: v for k, v in prev_seeds.items() if k in now["seeds"]}
    if prev_seeds != {k: v for k, v in now["seeds"].items() if k in prev_seeds}:
        diffs.append(f"its seeds are {prev_seeds}, this run's {now['seeds']} (--seed)")
    if not _same_config(prev.get("config_toml") or "", toml):
        diffs.append(f"its configuration differs ({_config_diff(prev.get('config_toml') or '', toml)})")
    if diffs:
        kept = sorted(set(prev["steps"]) - set(steps))
        raise ConfigError(
            f"--steps {' '.join(steps)}: {str(out)!r} holds another run, whose sections {kept} would be kept next to "
            f"this one's: {'; '.join(diffs)}; rerun with that run's options, or without --steps, or into another --out"
        )


def _same_config(old_toml: str, new_toml: str) -> bool:
    """Whether two configuration TOML texts describe the same configuration (unreadable text compares as text)."""
    import tomllib

    from mss_casadi.model.config import config_from_dict

    if old_toml == new_toml:
        return True
    try:  # as configurations: a key added to the package since the earlier run, at its default, is the same run
        return config_from_dict(tomllib.loads(old_toml)) == config_from_dict(tomllib.loads(new_toml))
    except (tomllib.TOMLDecodeError, ConfigError, TypeError, ValueError):
        return False


def _config_diff(old_toml: str, new_toml: str, limit: int = 4) -> str:
    """The settings that differ between two configuration TOML texts, e.g. ``scenario.seed 0 -> 5``."""
    import tomllib

    try:
        old = tomllib.loads(old_toml)
    except tomllib.TOMLDecodeError:
        return "unreadable config_toml in manifest.json"
    new = tomllib.loads(new_toml)
    keys = sorted({(s, k) for d in (old, new) for s, t in d.items() for k in t})

    def shown(table: dict, s: str, k: str) -> str:
        return json.dumps(table[s][k]) if k in table.get(s, {}) else "(unset)"

    diffs = [
        f"{s}.{k} {shown(old, s, k)} -> {shown(new, s, k)}"
        for s, k in keys
        if old.get(s, {}).get(k) != new.get(s, {}).get(k)
    ]
    return ", ".join(diffs[:limit]) + (f" and {len(diffs) - limit} more" if len(diffs) > limit else "")
