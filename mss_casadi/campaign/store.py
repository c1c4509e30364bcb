"""Embedded SQLite store of Monte Carlo campaigns: one row per run, written as runs finish.

A file holds exactly one campaign, named by the hash of its configuration
(:attr:`mss_casadi.campaign.spec.CampaignConfig.campaign_id`); opening it with a
different configuration is a :class:`~mss_casadi.errors.ConfigError` that
names the settings that differ (each key of the model configuration, e.g.
``scenario.thrust_error: true (store) vs false (this run)``). A file of
several campaigns (the gain sweep's) is opened with ``multi=True``, one
:class:`RunStore` per campaign: its ``meta`` table names the owner
:data:`MULTI_OWNER` instead of a campaign id, and the table ``sweep_points``
lists each campaign id with its identity; rows, rejected draws and
resumption work as in a single-campaign file, keyed by the campaign id. The
two kinds of file refuse each other. The database runs in WAL mode and every
finished task is committed at once, so a Ctrl-C, a killed worker or a killed
process loses no finished run; :meth:`RunStore.done_keys` tells a resumed
campaign what is already there.

**A file is checked when it is opened** and refused in one line (a
ConfigError naming the file and the fix) when it is empty (0 bytes), not a
SQLite database, damaged (``PRAGMA quick_check``), a SQLite database that
is not a store (no ``meta`` table: nothing is written to it), or a store
with a damaged ``meta`` table, an identity that no longer hashes to its
campaign id (:func:`~mss_casadi.campaign.spec.identity_id`: an edited one),
a missing or altered table, or a cell of the wrong type (also a status that
is no outcome, a controller record that is no JSON object; the message names
the first such row and the SQL that deletes them, so that their runs are
computed again). A new store is written under a temporary name and linked into
place complete, so a store file never lacks its tables or its meta. A read
or write that fails later is a ConfigError too, saying that the runs stored
so far are kept in the file.

**Several processes may share a store** (same machine: SQLite's WAL mode
needs shared memory). A process claims runs (table ``claims``, one row per
run, in an immediate transaction) before it computes them and drops the
claim when it stores the row; runs that are stored or claimed by another
live process are skipped. A claim of a process that has died (its pid is
gone, or is now another process's) is void, so a killed process's runs are
taken over.

Floats are stored as SQLite REALs (IEEE doubles, exact round trip); NaN is
stored as NULL and read back as NaN.

**Every SQL statement of mss-casadi is in this module.** The statistics read
the runs through the aggregate methods of :class:`RunStore`
(:meth:`~RunStore.column_blocks`, :meth:`~RunStore.status_counts`,
:meth:`~RunStore.terrain_contacts`, :meth:`~RunStore.stored_laws`,
:meth:`~RunStore.stored_cases`), which return plain Python values. Other parts
of mss-casadi keep their own data in a store file as a :class:`RecordTable`:
a table of records by key with its layout version in the table
``<name>_meta`` (e.g. the gap study's references, tables ``gap_references``
and ``gap_references_meta``). The store knows no such table by name: a file
of record tables alone (each beside its ``_meta`` table) is made a store when
opened.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import socket
import sqlite3
import time
import tomllib
from collections.abc import Iterator, Sequence
from contextlib import closing, contextmanager
from pathlib import Path

from mss_casadi.campaign.rows import RunRow
from mss_casadi.campaign.spec import identity_id
from mss_casadi.errors import ConfigError
from mss_casadi.status import FLIGHT_OUTCOMES

__all__ = [
    "RunStore",
    "RecordTable",
    "RUN_COLUMNS",
    "REJECTION_COLUMNS",
    "SCHEMA_VERSION",
    "MULTI_OWNER",
    "RECORD_META_SUFFIX",
]

SCHEMA_VERSION = 3  # 2: min_thrust_n, max_thrust_tilt_deg (thrust limits, issue 12); 3: t_f_s, controller_stats
#: Owner tag in the ``meta`` table of a file of several campaigns (``RunStore(..., multi=True)``).
MULTI_OWNER = "sweep"
#: Seconds after which a claim of a process on another host counts as void (one host is the rule).
FOREIGN_CLAIM_S = 600.0

_R, _I, _T, _J = "REAL", "INTEGER NOT NULL", "TEXT NOT NULL", "TEXT"  # _J: JSON text or NULL
#: (column, SQL type) of the runs table, in order.
RUN_COLUMNS = (
    ("campaign_id", _T),
    ("law", _T),
    ("case_name", _T),
    ("idx", _I),
    ("seed", _I),
    ("x0", _R),
    ("y0", _R),
    ("z0", _R),
    ("vx0", _R),
    ("vy0", _R),
    ("vz0", _R),
    ("status", _T),
    ("reason", _T),
    ("fuel_used_kg", _R),
    ("touchdown_time_s", _R),
    ("xf", _R),
    ("yf", _R),
    ("zf", _R),
    ("vxf", _R),
    ("vyf", _R),
    ("vzf", _R),
    ("miss_distance_m", _R),
    ("horizontal_miss_m", _R),
    ("min_terrain_clearance_m", _R),
    ("min_step_clearance_m", _R),
    ("terrain_violated", _I),
    ("peak_thrust_n", _R),
    ("min_thrust_n", _R),
    ("max_thrust_tilt_deg", _R),
    ("wall_time_s", _R),
    ("t_f_s", _R),
    ("controller_stats", _J),
)
#: (column, SQL type) of the rejected_draws table, in order.
REJECTION_COLUMNS = (
    ("campaign_id", _T),
    ("draw", _I),
    ("x0", _R),
    ("y0", _R),
    ("z0", _R),
    ("vx0", _R),
    ("vy0", _R),
    ("vz0", _R),
    ("reason", _T),
)
_NAMES = tuple(c for c, _ in RUN_COLUMNS)
_KEY = "campaign_id = ? AND law = ? AND case_name = ? AND idx = ?"
_SCALARS = (
    "fuel_used_kg",
    "touchdown_time_s",
    "miss_distance_m",
    "horizontal_miss_m",
    "min_terrain_clearance_m",
    "min_step_clearance_m",
    "peak_thrust_n",
    "min_thrust_n",
    "max_thrust_tilt_deg",
    "wall_time_s",
    "t_f_s",
)
_SQLITE_HEADER = b"SQLite format 3\x00"
#: Suffix of the table that holds a :class:`RecordTable`'s layout version (``<name>_meta``: key, value rows).
RECORD_META_SUFFIX = "_meta"
#: The store's own tables (no :class:`RecordTable` may take their names).
_STORE_TABLES = frozenset({"meta", "runs", "rejected_draws", "claims", "sweep_points"})
_MOVE_AWAY = "move it away and run again to start a new store there, or give another --store"


def _real(x) -> float:
    return math.nan if x is None else float(x)


def _flatten(row: RunRow) -> tuple:
    """The runs-table record of a row, in column order (:data:`RUN_COLUMNS`)."""
    r0, v0 = row.r0, row.v0
    rf, vf = row.final_position_m, row.final_velocity_mps
    flat = {
        "campaign_id": row.campaign_id,
        "law": row.law,
        "case_name": row.case,
        "idx": int(row.idx),
        "seed": int(row.seed),
        "x0": r0[0],
        "y0": r0[1],
        "z0": r0[2],
        "vx0": v0[0],
        "vy0": v0[1],
        "vz0": v0[2],
        "status": row.status,
        "reason": row.reason or "",
        "xf": rf[0],
        "yf": rf[1],
        "zf": rf[2],
        "vxf": vf[0],
        "vyf": vf[1],
        "vzf": vf[2],
        "terrain_violated": int(bool(row.terrain_violated)),
        "controller_stats": row.controller_stats,
    }
    for k in _SCALARS:
        flat[k] = float(getattr(row, k))
    return tuple(flat[c] for c in _NAMES)


def _unflatten(rec: Sequence) -> RunRow:
    """The row of a runs-table record (NULL reals: NaN)."""
    d = dict(zip(_NAMES, rec))
    return RunRow(
        campaign_id=d["campaign_id"],
        law=d["law"],
        case=d["case_name"],
        idx=int(d["idx"]),
        seed=int(d["seed"]),
        r0=(_real(d["x0"]), _real(d["y0"]), _real(d["z0"])),
        v0=(_real(d["vx0"]), _real(d["vy0"]), _real(d["vz0"])),
        status=d["status"],
        reason=d["reason"],
        final_position_m=(_real(d["xf"]), _real(d["yf"]), _real(d["zf"])),
        final_velocity_mps=(_real(d["vxf"]), _real(d["vyf"]), _real(d["vzf"])),
        terrain_violated=bool(d["terrain_violated"]),
        controller_stats=d["controller_stats"],
        **{k: _real(d[k]) for k in _SCALARS},
    )


def _column(name: str) -> str:
    """``name`` if it is a column of the runs table, else a ValueError (a name goes into SQL text)."""
    if name not in _NAMES:
        raise ValueError(f"{name!r} is not a column of the runs table; choose from {list(_NAMES)}")
    return name


# ------------------------------------------------------------ identity
def _shown(d: dict, key: str) -> str:
    return json.dumps(d[key]) if key in d else "(absent)"


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def identity_differences(stored: dict, current: dict) -> list[str]:
    """``key: value (store) vs value (this run)`` for each setting that differs; the model configuration
    (the identity's TOML text ``config``) key by key, e.g. ``scenario.thrust_error: true (store) vs false
    (this run)``."""
    lines = [
        f"{k}: {_shown(stored, k)} (store) vs {_shown(current, k)} (this run)"
        for k in sorted(set(stored) | set(current))
        if k != "config" and stored.get(k) != current.get(k)
    ]
    if stored.get("config") != current.get("config"):
        try:
            a, b = (_flat(tomllib.loads(d.get("config") or "")) for d in (stored, current))
        except (tomllib.TOMLDecodeError, TypeError):
            a = b = {}
        keys = [k for k in sorted(set(a) | set(b)) if a.get(k, a) != b.get(k, b)]
        lines += [f"{k}: {_shown(a, k)} (store) vs {_shown(b, k)} (this run)" for k in keys]
        if not keys:
            lines.append("the model/scenario configuration differs")
    return lines


# ---------------------------------------------------------- file checks
class _NotAStore(Exception):
    """A SQLite database without the store's meta table (its set of tables is the argument)."""


def _refusal(path: Path, what: str, fix: str = _MOVE_AWAY) -> ConfigError:
    return ConfigError(f"store {str(path)!r} {what}; {fix}")


#: What a cell of these columns must hold beyond its SQL type (the ``(...)`` of a damaged store's message).
_CELL_RULES = {
    "status": "an outcome: " + ", ".join(FLIGHT_OUTCOMES),
    "controller_stats": "a JSON object or NULL",
}
#: The columns that name a row of each table in messages.
_ROW_NAMES = {"runs": ("law", "case_name", "idx"), "rejected_draws": ("draw",)}


def _wrong_type(column: str, sql_type: str) -> str:
    """SQL true where a cell of ``column`` has a storage class its declared type does not allow, or a value its
    rule (:data:`_CELL_RULES`) does not: a status that is no outcome, a controller record that is no JSON object."""
    if sql_type.startswith("REAL"):
        return f"typeof({column}) IN ('text', 'blob')"
    if sql_type == _J:  # json_type of a valid text only (json_type of malformed JSON is an SQL error)
        valid = f"CASE WHEN json_valid({column}) THEN {column} ELSE 'null' END"
        return (
            f"(typeof({column}) IN ('integer', 'real', 'blob') OR "
            f"(typeof({column}) = 'text' AND json_type({valid}) IS NOT 'object'))"
        )
    wrong = f"typeof({column}) != '{sql_type.split()[0].lower()}'"  # INTEGER / TEXT NOT NULL
    if column == "status":
        wrong = f"({wrong} OR {column} NOT IN ({', '.join(repr(s) for s in FLIGHT_OUTCOMES)}))"
    return wrong


def _bad_cells(db: sqlite3.Connection, table: str, columns, campaign_id: str) -> tuple[list[tuple[str, int]], str, str]:
    """(column, bad cells) of the campaign's rows of ``table`` (:func:`_wrong_type`), the first such row (its key
    columns, :data:`_ROW_NAMES`) and the SQL condition of the bad rows; one pass, counted only when found."""
    wrong = [_wrong_type(c, t) for c, t in columns]
    where = f"campaign_id = ? AND ({' OR '.join(wrong)})"
    keys = _ROW_NAMES[table]
    first = db.execute(f"SELECT {', '.join(keys)} FROM {table} WHERE {where} LIMIT 1", (campaign_id,)).fetchone()
    if first is None:
        return [], "", ""
    counts = db.execute(
        f"SELECT {', '.join(f'SUM({w})' for w in wrong)} FROM {table} WHERE {where}", (campaign_id,)
    ).fetchone()
    bad = [(c, int(k)) for (c, _), k in zip(columns, counts) if k]
    row = ", ".join(f"{k} {v!r}" for k, v in zip(keys, first))
    cond = " OR ".join(w for (c, _), w in zip(columns, wrong) if any(c == b for b, _ in bad))
    return bad, row, cond


def _edited_identity(meta: dict, db: sqlite3.Connection, tables: set[str]) -> str | None:
    """The campaign id whose stored identity no longer hashes to it (:func:`~mss_casadi.campaign.spec.identity_id`):
    the file's campaign, or in a file of several campaigns a ``sweep_points`` entry; None if each does."""
    if meta["campaign_id"] != MULTI_OWNER:
        entries = [(meta["campaign_id"], meta["identity"])]
    elif "sweep_points" in tables:
        entries = db.execute("SELECT campaign_id, identity FROM sweep_points").fetchall()
    else:
        entries = []
    for cid, text in entries:
        try:
            if identity_id(json.loads(text)) != cid:
                return cid
        except (ValueError, TypeError):
            return cid
    return None


def _damage(db: sqlite3.Connection, campaign_id: str) -> tuple[str, str] | None:
    """What is wrong with an opened store file and its fix (None: it is a sound store), ``campaign_id``'s rows of a
    file of several campaigns for the cells. Only reads."""
    found = [r[0] for r in db.execute("PRAGMA quick_check(1)").fetchall()]
    if found != ["ok"]:
        return f"is damaged (quick_check: {' '.join(' '.join(found).split())[:200]})", _MOVE_AWAY
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if "meta" not in tables:
        raise _NotAStore(tables)
    meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
    for key in ("campaign_id", "identity", "schema_version"):
        if key not in meta:
            return f"is damaged (its meta table has no {key!r})", _MOVE_AWAY
    if meta["schema_version"] != str(SCHEMA_VERSION):
        return (
            f"has schema version {meta['schema_version']!r}; this mss-casadi reads version {SCHEMA_VERSION}",
            _MOVE_AWAY,
        )
    try:
        if not isinstance(json.loads(meta["identity"]), dict):
            raise ValueError("not an object")
    except ValueError as exc:
        return f"is damaged (the identity in its meta table is not valid JSON: {exc})", _MOVE_AWAY
    edited = _edited_identity(meta, db, tables)
    if edited is not None:
        where = "its meta table" if edited == meta["campaign_id"] else "its table sweep_points"
        return (
            f"is damaged (the identity of campaign {edited} in {where} no longer hashes to that id: it was edited)",
            f"undo the edit, or {_MOVE_AWAY}",
        )
    for table, columns in (("runs", RUN_COLUMNS), ("rejected_draws", REJECTION_COLUMNS)):
        if table not in tables:
            return f"is damaged (its table {table} is missing)", _MOVE_AWAY
        names = tuple(r[1] for r in db.execute(f"PRAGMA table_info({table})"))
        if names != tuple(c for c, _ in columns):
            return f"is damaged (its table {table} has the columns {list(names)}, not the store's)", _MOVE_AWAY
        bad, row, cond = _bad_cells(db, table, columns, campaign_id)
        if bad:
            shown = ", ".join(
                f"{k} in column {c}" + (f" (must be {_CELL_RULES[c]})" if c in _CELL_RULES else "") for c, k in bad
            )
            return (
                f"is damaged (cells of the wrong type in table {table}: {shown}; the first in the row {row})",
                f'delete those rows and run again to compute them again (sqlite3 FILE "DELETE FROM {table} WHERE '
                f'{cond}"), or {_MOVE_AWAY}',
            )
    return None


def _record_tables_only(tables: set[str]) -> bool:
    """Whether every table of ``tables`` is a :class:`RecordTable`'s: one beside its ``_meta`` table, or that one."""
    k = len(RECORD_META_SUFFIX)
    return all(
        t + RECORD_META_SUFFIX in tables or (t.endswith(RECORD_META_SUFFIX) and t[:-k] in tables) for t in tables
    )


def _open_existing(path: Path, meta: list[tuple[str, str]], campaign_id: str) -> sqlite3.Connection:
    """A connection to the store file ``path``, checked (module docstring), else a ConfigError. A file of
    record tables alone (:class:`RecordTable`, each beside its ``_meta`` table) becomes a store with ``meta``."""
    if not path.is_file():
        raise _refusal(path, "is not a file", "give a file path as --store")
    if path.stat().st_size == 0:
        raise _refusal(
            path,
            "is empty (0 bytes): it holds no campaign (a truncated copy?)",
            "delete it to start a new store there, or give another --store",
        )
    with open(path, "rb") as f:
        if f.read(len(_SQLITE_HEADER)) != _SQLITE_HEADER:
            raise _refusal(path, "is not a SQLite database (no SQLite header)", "give a store or a new file as --store")
    try:
        db = sqlite3.connect(path.resolve().as_uri() + "?mode=rw", uri=True, timeout=30.0)
    except sqlite3.Error as exc:
        raise _refusal(
            path, f"cannot be opened for writing ({exc})", "check its permissions, or give another --store"
        ) from None
    try:
        problem = _damage(db, campaign_id)
    except sqlite3.DatabaseError as exc:
        problem = f"is damaged ({exc})", _MOVE_AWAY
    except _NotAStore as exc:
        tables = exc.args[0]
        if tables and _record_tables_only(tables):
            _initialize(db, meta)
            return db
        db.close()
        raise _refusal(
            path,
            f"is a SQLite database but not a mss-casadi store (tables: {', '.join(sorted(tables)) or 'none'})",
            "nothing was written to it: give a new file or a store as --store",
        ) from None
    if problem is None:
        return db
    db.close()
    what, fix = problem
    raise _refusal(path, what, fix.replace("FILE", repr(str(path))))


def _initialize(db: sqlite3.Connection, meta: list[tuple[str, str]]) -> None:
    """Make ``db`` a store: its tables and ``meta``, in one transaction."""
    cols = ", ".join(f"{c} {t}" for c, t in RUN_COLUMNS)
    rejected = ", ".join(f"{c} {t}" for c, t in REJECTION_COLUMNS)
    db.execute("BEGIN IMMEDIATE")
    try:
        db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        db.execute(f"CREATE TABLE runs ({cols}, PRIMARY KEY (campaign_id, law, case_name, idx))")
        db.execute(f"CREATE TABLE rejected_draws ({rejected}, PRIMARY KEY (campaign_id, draw))")
        _create_claims(db)
        db.executemany("INSERT INTO meta (key, value) VALUES (?, ?)", meta)
        db.commit()
    except BaseException:
        db.rollback()
        raise


def _create_claims(db: sqlite3.Connection) -> None:
    db.execute(
        "CREATE TABLE IF NOT EXISTS claims (campaign_id TEXT NOT NULL, law TEXT NOT NULL, case_name TEXT NOT NULL, "
        "idx INTEGER NOT NULL, owner TEXT NOT NULL, claimed REAL NOT NULL, "
        "PRIMARY KEY (campaign_id, law, case_name, idx))"
    )


def _meta_rows(owner: str, identity_text: str) -> list[tuple[str, str]]:
    return [
        ("campaign_id", owner),
        ("identity", identity_text),
        ("schema_version", str(SCHEMA_VERSION)),
        ("created", time.strftime("%Y-%m-%dT%H:%M:%S%z")),
    ]


def _create_file(path: Path, meta: list[tuple[str, str]]) -> None:
    """Write a new store under a temporary name and link it into place complete (another process that
    creates ``path`` first wins: its file is opened and checked like any other)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(
            f"cannot create the folder of store {str(path)!r}: {exc.strerror}; choose another --store"
        ) from None
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    try:
        db = sqlite3.connect(tmp)
        try:
            db.execute("PRAGMA journal_mode=WAL")  # kept by the file
            _initialize(db, meta)
        finally:
            db.close()
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links
            if not path.exists():
                os.replace(tmp, path)
    except (OSError, sqlite3.Error) as exc:
        raise ConfigError(f"cannot create store {str(path)!r} ({exc}); choose another --store") from None
    finally:
        for leftover in (tmp, tmp.with_name(tmp.name + "-wal"), tmp.with_name(tmp.name + "-shm")):
            leftover.unlink(missing_ok=True)


# --------------------------------------------------------------- claims
def _process_start(pid: int) -> str:
    """Start time of process ``pid`` (Linux: clock ticks after boot; "" where unknown); "Z" for a zombie."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return ""
    return "Z" if fields[0] in ("Z", "X") else fields[19]


def _owner_alive(owner: str, claimed: float) -> bool:
    """Whether the process that wrote claim ``owner`` (host:pid:start:token) still runs."""
    host, pid, start, _ = owner.rsplit(":", 3)
    if host != socket.gethostname():
        return time.time() - claimed < FOREIGN_CLAIM_S
    if os.name != "posix":
        return True  # no harmless way to ask; claims of a dead process stay until the store is closed by it
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    now = _process_start(int(pid))
    return now != "Z" and (not start or not now or now == start)


# ----------------------------------------------------------------- store
_MULTI_KIND = {"kind": "gain sweep, one campaign per grid point (table sweep_points)"}
_AGAIN = "then run the same command again to resume"
_RESUME = f"check it (sqlite3 FILE 'PRAGMA integrity_check'), {_AGAIN}"


def _owner_label(owner: str) -> str:
    host, pid, _, _ = owner.rsplit(":", 3)
    return pid if host == socket.gethostname() else f"{pid} on {host}"


class RunStore:
    """One campaign in a SQLite file.

    Parameters
    ----------
    path : str or Path or None
        The SQLite file; None: an in-memory database.
    campaign : CampaignConfig
        A :class:`~mss_casadi.campaign.spec.CampaignConfig` (anything with ``campaign_id`` and ``identity()``).
    multi : bool, optional
        The file holds several campaigns (module docstring); open one store per campaign. Default False.

    Raises
    ------
    ConfigError
        The file is not a sound store (module docstring).
    """

    def __init__(self, path: str | Path | None, campaign, *, multi: bool = False):
        self.path = Path(path) if path else None
        self.name = str(self.path) if self.path else ":memory:"
        self.multi = bool(multi)
        self.campaign_id = campaign.campaign_id
        identity = campaign.identity()
        #: This store's claims are written under ``host:pid:process start:token``.
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{_process_start(os.getpid())}:{secrets.token_hex(4)}"
        if self.multi:
            meta = _meta_rows(MULTI_OWNER, json.dumps(_MULTI_KIND))
        else:
            meta = _meta_rows(self.campaign_id, json.dumps(identity, sort_keys=True))
        if self.path is None:
            self.db = sqlite3.connect(":memory:")
            _initialize(self.db, meta)
        else:
            if not os.path.lexists(self.path):
                _create_file(self.path, meta)
            self.db = _open_existing(self.path, meta, self.campaign_id)
        try:
            with self._guard("opening", "give another --store"):
                self.db.execute("PRAGMA journal_mode=WAL")
                self.db.execute("PRAGMA synchronous=NORMAL")  # WAL + NORMAL: durable against process crashes
                with self.db:
                    _create_claims(self.db)  # stores written before claims existed lack the table
            if self.multi:
                self._join(identity)
            else:
                self._check_owner(identity)
        except BaseException:
            self.db.close()
            raise

    @contextmanager
    def _guard(self, doing: str, fix: str = _RESUME) -> Iterator[None]:
        """A failing read or write of the file as a one-line ConfigError that says the stored runs are kept."""
        try:
            yield
        except ConfigError:
            raise
        except (sqlite3.Error, ValueError, TypeError) as exc:
            raise ConfigError(
                f"{doing} store {self.name!r} failed ({type(exc).__name__}: {exc}); the runs stored so far are kept "
                f"in the file; {fix.replace('FILE', self.name)}"
            ) from None

    def _meta(self) -> dict:
        return dict(self.db.execute("SELECT key, value FROM meta").fetchall())

    def _check_owner(self, identity: dict) -> None:
        """Check that the file is this campaign's."""
        meta = self._meta()
        if meta["campaign_id"] == MULTI_OWNER:
            raise ConfigError(
                f"store {self.name!r} belongs to campaign {MULTI_OWNER}: it holds a gain sweep (several "
                f"campaigns), not one Monte Carlo campaign; give another --store file"
            )
        if meta["campaign_id"] != self.campaign_id:
            shown = "; ".join(identity_differences(json.loads(meta["identity"]), identity))
            raise ConfigError(
                f"store {self.name!r} belongs to campaign {meta['campaign_id']} but this configuration is "
                f"campaign {self.campaign_id} ({shown}); give another --store file, or the stored campaign's settings "
                f"to resume it"
            )

    def _join(self, identity: dict) -> None:
        """Add this campaign to a file of several campaigns."""
        owner = self._meta()["campaign_id"]
        if owner != MULTI_OWNER:
            raise ConfigError(
                f"store {self.name!r} holds the Monte Carlo campaign {owner}, not a sweep; give another --store file"
            )
        with self._guard("writing to"), self.db:
            self.db.execute(
                "CREATE TABLE IF NOT EXISTS sweep_points (campaign_id TEXT PRIMARY KEY, identity TEXT NOT NULL)"
            )
            self.db.execute(
                "INSERT OR IGNORE INTO sweep_points VALUES (?, ?)",
                (self.campaign_id, json.dumps(identity, sort_keys=True)),
            )

    # --------------------------------------------------------------- access
    def done_keys(self) -> set[tuple[str, str, int]]:
        """(law, case, index) of every stored run."""
        with self._guard("reading"):
            cur = self.db.execute("SELECT law, case_name, idx FROM runs WHERE campaign_id = ?", (self.campaign_id,))
            return {(law, case, int(i)) for law, case, i in cur}

    def add_rows(self, rows: Sequence[RunRow]) -> None:
        """Insert finished runs (dropping their claims) and commit at once."""
        recs = [_flatten(r) for r in rows]
        for r in rows:
            if r.campaign_id != self.campaign_id:
                raise ValueError(f"row of campaign {r.campaign_id} offered to store of {self.campaign_id}")
        marks = ", ".join("?" for _ in _NAMES)
        keys = [(self.campaign_id, r.law, r.case, int(r.idx)) for r in rows]
        with self._guard("writing runs to", f"free disk space or repair it, {_AGAIN}"), self.db:
            self.db.executemany(f"INSERT OR REPLACE INTO runs ({', '.join(_NAMES)}) VALUES ({marks})", recs)
            self.db.executemany(f"DELETE FROM claims WHERE {_KEY}", keys)

    def claim(self, keys: Sequence[tuple[str, str, int]]) -> set[tuple[str, str, int]]:
        """Claim the runs ``keys`` ((law, case, index) triples) for this store: those neither stored nor
        claimed (by this store, or by another process that still runs); returns the keys claimed now.

        One immediate transaction: two processes never claim one run."""
        mine: set[tuple[str, str, int]] = set()
        if not keys:
            return mine
        alive: dict[str, bool] = {}
        with self._guard("claiming runs in"):
            self.db.commit()
            self.db.execute("BEGIN IMMEDIATE")
            try:
                for key in keys:
                    args = (self.campaign_id, key[0], key[1], int(key[2]))
                    if self.db.execute(f"SELECT 1 FROM runs WHERE {_KEY}", args).fetchone():
                        continue
                    held = self.db.execute(f"SELECT owner, claimed FROM claims WHERE {_KEY}", args).fetchone()
                    if held is not None and (held[0] == self.owner or alive.setdefault(held[0], _owner_alive(*held))):
                        continue
                    self.db.execute(
                        "INSERT OR REPLACE INTO claims VALUES (?, ?, ?, ?, ?, ?)", (*args, self.owner, time.time())
                    )
                    mine.add(key)
                self.db.commit()
            except BaseException:
                self.db.rollback()
                raise
        return mine

    def release(self) -> None:
        """Drop this store's claims of runs not stored (at :meth:`close`: an interrupted campaign's)."""
        with self._guard("writing to"), self.db:
            self.db.execute("DELETE FROM claims WHERE campaign_id = ? AND owner = ?", (self.campaign_id, self.owner))

    def selection_status(self, laws: Sequence[str], cases: Sequence[str], n: int) -> tuple[int, dict[str, int]]:
        """(stored runs, {process: runs it has claimed}) of the selection laws x cases x first ``n``
        states; the processes are other live ones (their pid, with the host when it is another)."""
        where = (
            f"campaign_id = ? AND idx < ? AND law IN ({', '.join('?' * len(laws))}) "
            f"AND case_name IN ({', '.join('?' * len(cases))})"
        )
        args = (self.campaign_id, int(n), *laws, *cases)
        with self._guard("reading"):
            stored = int(self.db.execute(f"SELECT COUNT(*) FROM runs WHERE {where}", args).fetchone()[0])
            held = self.db.execute(
                f"SELECT owner, MAX(claimed), COUNT(*) FROM claims WHERE {where} AND owner != ? GROUP BY owner",
                (*args, self.owner),
            ).fetchall()
        others: dict[str, int] = {}
        for owner, claimed, count in held:
            if _owner_alive(owner, claimed):
                others[_owner_label(owner)] = others.get(_owner_label(owner), 0) + int(count)
        return stored, others

    def record_rejections(self, rejected) -> None:
        """Store the rejected initial-state draws (:class:`~mss_casadi.campaign.states.Rejection`)."""
        with self._guard("writing rejected draws to"), self.db:
            self.db.executemany(
                "INSERT OR IGNORE INTO rejected_draws VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(self.campaign_id, r.draw, *r.r0, *r.v0, r.reason) for r in rejected],
            )

    def rejections(self) -> list[dict]:
        with self._guard("reading"):
            cur = self.db.execute(
                "SELECT draw, x0, y0, z0, vx0, vy0, vz0, reason FROM rejected_draws WHERE campaign_id = ? ORDER BY draw",
                (self.campaign_id,),
            )
            return [{"draw": d, "r0": [x, y, z], "v0": [a, b, c], "reason": why} for d, x, y, z, a, b, c, why in cur]

    def rows(
        self, laws: Sequence[str] | None = None, cases: Sequence[str] | None = None, n: int | None = None
    ) -> list[RunRow]:
        """Stored rows, optionally restricted, ordered by case, law (in the given orders) and index."""
        with self._guard("reading the runs back from"):
            cur = self.db.execute(f"SELECT {', '.join(_NAMES)} FROM runs WHERE campaign_id = ?", (self.campaign_id,))
            rows = [_unflatten(rec) for rec in cur]
        if laws is not None:
            rows = [r for r in rows if r.law in laws]
        if cases is not None:
            rows = [r for r in rows if r.case in cases]
        if n is not None:
            rows = [r for r in rows if r.idx < n]
        law_order = {x: i for i, x in enumerate(laws or sorted({r.law for r in rows}))}
        case_order = {x: i for i, x in enumerate(cases or sorted({r.case for r in rows}))}
        rows.sort(key=lambda r: (case_order[r.case], law_order[r.law], r.idx))
        return rows

    def commit(self) -> None:
        """End the connection's open transaction, if any (every write method commits on its own)."""
        self.db.commit()

    def count(self) -> int:
        with self._guard("reading"):
            return int(
                self.db.execute("SELECT COUNT(*) FROM runs WHERE campaign_id = ?", (self.campaign_id,)).fetchone()[0]
            )

    # ----------------------------------------------------------- aggregates
    def _selection(
        self,
        law: str,
        case: str,
        n: int | None,
        status: str | None = None,
        exclude_status: str | None = None,
        not_null: Sequence[str] = (),
    ) -> tuple[str, tuple]:
        """SQL condition and arguments of this campaign's runs of one law and case (:meth:`column_blocks`)."""
        where, args = "campaign_id = ? AND law = ? AND case_name = ?", [self.campaign_id, law, case]
        for cond, value in (("idx < ?", n), ("status = ?", status), ("status != ?", exclude_status)):
            if value is not None:
                where += f" AND {cond}"
                args.append(int(value) if cond == "idx < ?" else value)
        for c in not_null:
            where += f" AND {_column(c)} IS NOT NULL"
        return where, tuple(args)

    def column_blocks(
        self,
        columns: Sequence[str],
        law: str,
        case: str,
        *,
        n: int | None = None,
        status: str | None = None,
        exclude_status: str | None = None,
        not_null: Sequence[str] = (),
        block: int = 10_000,
    ) -> Iterator[list[tuple]]:
        """The values of ``columns`` of the runs of one law and case, by index, ``block`` rows at a time.

        Nothing but the asked columns of one block of runs is held at once (the statistics of a campaign
        of any size, :mod:`mss_casadi.campaign.storestats`).

        Parameters
        ----------
        columns : sequence of str
            Columns of the runs table (:data:`RUN_COLUMNS`), e.g. ``("idx", "fuel_used_kg")``.
        law, case : str
            The law and the case.
        n : int or None, optional
            Only the runs of index below ``n``; None: every stored one.
        status : str or None, optional
            Only the runs of this outcome (e.g. ``"landed"``); None: any.
        exclude_status : str or None, optional
            Leave out the runs of this outcome (e.g. ``"failed"``); None: none.
        not_null : sequence of str, optional
            Only the runs where these columns are not NULL (e.g. ``("controller_stats",)``).
        block : int, optional
            Rows per block; default 10,000.

        Yields
        ------
        list of tuple
            One tuple of the ``columns`` values per run (NULL: None), in the order of the runs' index.

        Raises
        ------
        ValueError
            For a name that is not a column of the runs table.
        ConfigError
            If the file cannot be read.
        """
        cols = ", ".join(_column(c) for c in columns)
        where, args = self._selection(law, case, n, status, exclude_status, not_null)
        with self._guard("reading"):
            cur = self.db.execute(f"SELECT {cols} FROM runs WHERE {where} ORDER BY idx", args)
            while rows := cur.fetchmany(block):
                yield rows

    def controller_records(self, law: str, case: str, *, n: int | None = None, block: int = 10_000) -> Iterator[dict]:
        """The re-plan records (column ``controller_stats``, JSON text) of the runs of one law and case that
        have one, decoded one at a time, by index (:mod:`mss_casadi.campaign.controllerstats`).

        Parameters
        ----------
        law, case : str
            The law and the case.
        n : int or None, optional
            Only the runs of index below ``n``; None: every stored one.
        block : int, optional
            Rows fetched at a time; default 10,000.

        Yields
        ------
        dict
            One run's record (:attr:`mss_casadi.integrate.results.Summary.controller_stats`).

        Raises
        ------
        ConfigError
            If the file cannot be read or a record is not valid JSON.
        """
        col = ("controller_stats",)
        with self._guard("reading"):
            for rows in self.column_blocks(col, law, case, n=n, not_null=col, block=block):
                yield from (json.loads(text) for (text,) in rows)

    def status_counts(self, law: str, case: str, *, n: int | None = None) -> dict[str, int]:
        """The number of runs of each outcome of one law and case (a SQL ``GROUP BY``: no run is read).

        Parameters
        ----------
        law, case : str
            The law and the case.
        n : int or None, optional
            Only the runs of index below ``n``; None: every stored one.

        Returns
        -------
        dict
            ``{status: runs}``, the statuses in the order of their first run's index (only those found).

        Raises
        ------
        ConfigError
            If the file cannot be read.
        """
        where, args = self._selection(law, case, n)
        with self._guard("reading"):
            found = self.db.execute(
                f"SELECT status, COUNT(*) FROM runs WHERE {where} GROUP BY status ORDER BY MIN(idx)", args
            ).fetchall()
        return {status: int(count) for status, count in found}

    def terrain_contacts(self, law: str, case: str, *, n: int | None = None, exclude_status: str | None = None) -> int:
        """The number of runs of one law and case that violated the terrain (a SQL ``SUM``: no run is read).

        Parameters
        ----------
        law, case : str
            The law and the case.
        n : int or None, optional
            Only the runs of index below ``n``; None: every stored one.
        exclude_status : str or None, optional
            Leave out the runs of this outcome (e.g. ``"failed"``); None: none.

        Returns
        -------
        int
            Runs with ``terrain_violated`` set.

        Raises
        ------
        ConfigError
            If the file cannot be read.
        """
        where, args = self._selection(law, case, n, exclude_status=exclude_status)
        with self._guard("reading"):
            hits = self.db.execute(
                f"SELECT COALESCE(SUM(terrain_violated != 0), 0) FROM runs WHERE {where}", args
            ).fetchone()[0]
        return int(hits)

    def _distinct(self, column: str) -> list[str]:
        """The values of ``column`` among this campaign's runs, sorted."""
        with self._guard("reading"):
            cur = self.db.execute(
                f"SELECT DISTINCT {column} FROM runs WHERE campaign_id = ? ORDER BY {column}", (self.campaign_id,)
            )
            return [r[0] for r in cur]

    def stored_laws(self) -> list[str]:
        """The laws of the stored runs, sorted.

        Returns
        -------
        list of str
            Each law with at least one stored run.
        """
        return self._distinct("law")

    def stored_cases(self) -> list[str]:
        """The cases of the stored runs, sorted.

        Returns
        -------
        list of str
            Each case with at least one stored run.
        """
        return self._distinct("case_name")

    def close(self) -> None:
        """Drop this store's open claims and close the file (a failure to drop them is harmless: claims of a
        process that has ended are void)."""
        try:
            self.release()
        except ConfigError:
            pass
        self.db.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------- record tables
def _check_header(path: Path) -> None:
    """A ConfigError unless ``path`` is missing, empty or starts with the SQLite header."""
    try:
        with open(path, "rb") as f:
            head = f.read(len(_SQLITE_HEADER))
    except FileNotFoundError:
        return
    except OSError as exc:
        raise ConfigError(f"{str(path)!r} cannot be read ({exc.strerror}); give another --store path") from None
    if head and head != _SQLITE_HEADER:
        raise ConfigError(
            f"{str(path)!r} is not a SQLite database (no SQLite header); give a store or a new file as --store"
        )


class RecordTable:
    """A table of records by key in a SQLite file, alone or beside a store's tables (which it does not touch).

    The way a part of mss-casadi keeps its own data in a campaign's store file (e.g. the gap study's
    references, :class:`mss_casadi.analyses.gap.references.ReferenceCache`): the table ``name`` of the
    caller's columns, the first of them the key, and the table ``<name>_meta`` (:data:`RECORD_META_SUFFIX`)
    that holds the layout version (its row ``schema_version``). Opening checks the file as :class:`RunStore`
    does its own tables: a SQLite file that passes SQLite's ``quick_check``, a table ``name`` of these
    columns and the version ``schema_version`` (a table of these columns without its ``_meta`` table, written
    before the version was recorded, is that version and gets the record). Missing tables are created in
    one immediate transaction, so several processes may open one file at once.

    Parameters
    ----------
    path : str or Path or None
        The SQLite file (its folder is created); None: an in-memory database.
    name : str
        The table; not one of the store's own (``meta``, ``runs``, ``rejected_draws``, ``claims``,
        ``sweep_points``).
    columns : sequence of tuple of str
        ``(column, SQL type)`` of the table, in order; the first is the key, e.g. ``("key", "TEXT PRIMARY KEY")``.
    schema_version : int
        Version of the layout, recorded in ``<name>_meta``.
    noun : str, optional
        What the records are, in messages (e.g. ``"references"``); default ``"records"``.

    Raises
    ------
    ValueError
        For a ``name`` that is not an identifier or is a store table's, or no ``columns``.
    ConfigError
        If the folder cannot be created, the file is not a usable SQLite database, or its table ``name``
        has another layout (other columns or another schema version); nothing is written to it then.
    """

    def __init__(
        self,
        path: str | Path | None,
        name: str,
        columns: Sequence[tuple[str, str]],
        *,
        schema_version: int,
        noun: str = "records",
    ):
        if not name.isidentifier() or name in _STORE_TABLES or name.endswith(RECORD_META_SUFFIX):
            raise ValueError(f"record table name {name!r} must be an identifier, not a store table's or a *_meta")
        if not columns or not all(c.isidentifier() for c, _ in columns):
            raise ValueError(f"record table {name}: columns {list(columns)} must be (identifier, SQL type) pairs")
        self.name, self.columns = name, tuple((c, t) for c, t in columns)
        self.schema_version, self.noun = int(schema_version), noun
        self.path = Path(path) if path else None
        if self.path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(
                    f"cannot create the folder of {str(self.path)!r}: {exc.strerror}; choose another --store"
                ) from None
            _check_header(self.path)
        target = str(self.path) if self.path else ":memory:"
        try:
            self.db = sqlite3.connect(target, timeout=30.0)
        except sqlite3.Error as exc:
            raise ConfigError(f"{target!r} cannot be opened ({exc}); give another --store path") from None
        try:
            problem = self._layout_problem()
        except sqlite3.DatabaseError as exc:
            problem = f"is not a usable SQLite database ({exc})"
        if problem:
            self.db.close()
            raise ConfigError(
                f"{target!r} {problem}; nothing was written to it: move it away or give another --store path"
            )

    def _layout_problem(self) -> str | None:
        """What is wrong with the file's tables of this record table (None: usable; missing tables are created)."""
        db, name, meta_table = self.db, self.name, self.name + RECORD_META_SUFFIX
        names = [c for c, _ in self.columns]
        found = [r[0] for r in db.execute("PRAGMA quick_check(1)").fetchall()]
        if found != ["ok"]:
            return f"is damaged (quick_check: {' '.join(found)[:200]})"
        db.execute("PRAGMA journal_mode=WAL")
        with closing(db.cursor()) as cur, db:
            cur.execute("BEGIN IMMEDIATE")  # one writer creates the tables; others wait and then check them
            tables = {r[0] for r in cur.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if name in tables:
                have = tuple(r[1] for r in cur.execute(f"PRAGMA table_info({name})"))
                if have != tuple(names):
                    return f"has a table {name} with the columns {list(have)}, not this version's {names}"
            else:
                cur.execute(f"CREATE TABLE {name} ({', '.join(f'{c} {t}' for c, t in self.columns)})")
            if meta_table in tables:
                meta = dict(cur.execute(f"SELECT key, value FROM {meta_table}").fetchall())
                if meta.get("schema_version") != str(self.schema_version):
                    return (
                        f"holds {self.noun} of schema version {meta.get('schema_version')!r}; this mss-casadi reads "
                        f"version {self.schema_version}"
                    )
            else:
                cur.execute(f"CREATE TABLE {meta_table} (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
                cur.execute(f"INSERT INTO {meta_table} VALUES ('schema_version', ?)", (str(self.schema_version),))
        return None

    def records(self, keys: Sequence, columns: Sequence[str] | None = None) -> dict:
        """The stored records of ``keys`` (those found).

        Parameters
        ----------
        keys : sequence
            Values of the key column.
        columns : sequence of str or None, optional
            The columns to read; None: every column but the key.

        Returns
        -------
        dict
            ``{key: tuple of the columns' values}`` for each key found.

        Raises
        ------
        ValueError
            For a name that is not a column of the table.
        """
        names = [c for c, _ in self.columns]
        wanted = names[1:] if columns is None else list(columns)
        if not set(wanted) <= set(names):
            raise ValueError(f"record table {self.name} has the columns {names}, not {wanted}")
        sql = f"SELECT {', '.join(wanted)} FROM {self.name} WHERE {names[0]} = ?"
        out = {}
        for k in keys:
            rec = self.db.execute(sql, (k,)).fetchone()
            if rec is not None:
                out[k] = tuple(rec)
        return out

    def scan(self, columns: Sequence[str], block: int = 10_000) -> Iterator[tuple]:
        """Every stored record's key and ``columns``, ``block`` records fetched at a time (a check of the whole table).

        Parameters
        ----------
        columns : sequence of str
            The columns to read after the key.
        block : int, optional
            Records fetched at a time; default 10,000.

        Yields
        ------
        tuple
            ``(key, *values of columns)`` per record, in key order.

        Raises
        ------
        ValueError
            For a name that is not a column of the table.
        """
        names = [c for c, _ in self.columns]
        if not set(columns) <= set(names):
            raise ValueError(f"record table {self.name} has the columns {names}, not {list(columns)}")
        cur = self.db.execute(f"SELECT {', '.join([names[0], *columns])} FROM {self.name} ORDER BY {names[0]}")
        while rows := cur.fetchmany(block):
            yield from (tuple(r) for r in rows)

    def put(self, rows: Sequence[tuple]) -> None:
        """Store ``rows`` (one value per column, in order) in one transaction, replacing those of equal keys.

        Parameters
        ----------
        rows : sequence of tuple
            The records.
        """
        marks = ", ".join("?" for _ in self.columns)
        with self.db:
            self.db.executemany(f"INSERT OR REPLACE INTO {self.name} VALUES ({marks})", rows)

    def count(self) -> int:
        """Number of records stored.

        Returns
        -------
        int
            Rows of the table.
        """
        return int(self.db.execute(f"SELECT COUNT(*) FROM {self.name}").fetchone()[0])

    def close(self) -> None:
        """Close the connection."""
        self.db.close()
