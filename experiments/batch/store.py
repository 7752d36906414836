"""The results store of a batch: ``DIR/results.sqlite`` (SQLite in WAL mode) and
``DIR/plans/KEY.json``.

Why SQLite rather than Parquet parts plus a manifest: each finished task is one transaction,
and SQLite's write-ahead log makes a transaction all-or-nothing across a crash, a kill -9 or a
power cut (``synchronous = FULL``): after a crash the log is replayed up to the last complete
commit and a torn tail is discarded, with no manifest of ours to keep consistent with the
parts. The store is one file a user can query with any SQLite client while the batch runs
(readers do not block the writer), and the primary key (the task's hash) makes a duplicate row
impossible. Parquet and CSV are what ``stanceplan experiment report`` writes for analysis.

Safety: the store is opened only if it is a stanceplan store (SQLite header, application id,
schema version, ``PRAGMA quick_check``); anything else raises :class:`StoreError` and the file
is left untouched. One batch process at a time holds ``DIR/.lock`` (released by the kernel if
the process dies). Plan files are written atomically before their row is committed; on
opening, rows of found plans whose file is missing or unreadable are removed — reported, so
those tasks run again — and left-over temporary files are deleted.
"""

from __future__ import annotations

import fcntl
import json
import os
import sqlite3
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .errors import StoreError
from .task import STATUSES, Task

STORE_FILE = "results.sqlite"
PLANS_DIR = "plans"
LOCK_FILE = ".lock"
APPLICATION_ID = 0x53504C4E  # "SPLN"
SCHEMA_VERSION = 2
_HEADER = b"SQLite format 3\x00"

COLUMNS: dict[str, str] = {
    "key": "TEXT PRIMARY KEY", "run_id": "INTEGER", "scenario": "TEXT", "seed": "INTEGER",
    "equilibrium": "TEXT", "planner": "TEXT", "time_limit": "REAL", "settings": "TEXT",
    "verify": "INTEGER", "timeout": "REAL", "code_version": "TEXT",
    "status": f"TEXT NOT NULL CHECK (status IN ({', '.join(repr(s) for s in STATUSES)}))",
    "message": "TEXT", "error": "TEXT", "time_s": "REAL", "wall_s": "REAL",
    "validity_checks": "INTEGER", "validity_time_s": "REAL", "cm_queries": "INTEGER",
    "socps": "INTEGER", "hits": "INTEGER", "equilibrium_time_s": "REAL",
    "socps_per_query": "REAL", "hit_rate": "REAL", "nodes_expanded": "INTEGER",
    "transitions_tried": "INTEGER", "one_step_time_s": "REAL", "stance_changes": "INTEGER",
    "configurations": "INTEGER", "plan_path": "TEXT", "verified": "INTEGER",
    "not_in_equilibrium": "INTEGER", "collisions": "INTEGER", "verify_time_s": "REAL",
    "host": "TEXT", "worker": "TEXT", "finished_at": "REAL", "profile": "TEXT",
}
"""One row per task: parameters, outcome, timings (s), counts, plan file (relative path),
``profile``: JSON of the search's seconds per stage (:mod:`planner.profile`)."""

ADDED_COLUMNS: dict[str, int] = {"profile": 2}
"""Columns added after schema 1, with the schema that added them: a store of an older schema
gets them (NULL in its old rows) when a writer opens it; a reader sees them as None."""

_RUN_COLUMNS = ("run_id INTEGER PRIMARY KEY AUTOINCREMENT, started_at REAL, finished_at REAL, "
                "batch_path TEXT, batch_name TEXT, batch_text TEXT, code_version TEXT, "
                "executor TEXT, task_keys TEXT, tasks_total INTEGER, tasks_skipped INTEGER, "
                "state TEXT")


def _check_existing(path: Path) -> None:
    """Refuse a file that is not an SQLite database, before SQLite touches it."""
    try:
        with open(path, "rb") as f:
            head = f.read(len(_HEADER))
    except OSError as exn:
        raise StoreError(f"cannot read the results store: {exn.strerror or exn}",
                         path=str(path)) from None
    if (head and head != _HEADER[:len(head)]) or 0 < len(head) < len(_HEADER):
        raise StoreError("not an SQLite database, so not a results store (it was not "
                         "modified): move it away or choose another --out", path=str(path))


class ResultsStore:
    """Open (or create) the store in ``folder``.

    Args:
        folder: the batch's output folder.
        writer: take the folder's lock and repair what a crash can leave (the batch
            process); readers (the report) take no lock.
    """

    def __init__(self, folder: str | Path, *, writer: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / STORE_FILE
        self.plans = self.folder / PLANS_DIR
        self.repairs: list[str] = []
        self._lock_fd: int | None = None
        self._absent: set[str] = set()
        if writer:
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                self.plans.mkdir(exist_ok=True)
            except OSError as exn:
                raise StoreError(f"cannot create folder: {exn.strerror or exn}",
                                 path=str(self.folder)) from None
            self._lock()
        elif not self.path.exists():
            raise StoreError("no results store here (run `stanceplan experiment run` first)",
                             path=str(self.folder))
        existed = self.path.exists() and self.path.stat().st_size > 0
        if existed:
            _check_existing(self.path)
        try:
            self.db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self.db.row_factory = sqlite3.Row
            self._validate(existed, writer)
        except StoreError:
            self.close()
            raise
        except sqlite3.OperationalError as exn:
            self.close()
            text = str(exn)
            if "readonly" in text or "unable to open" in text or "disk I/O" in text \
                    or "locked" in text:
                raise StoreError(f"cannot use the results store ({text}): check the folder's "
                                 "permissions and free space", path=str(self.path)) from None
            raise StoreError(f"corrupt results store ({exn}); it was not modified: move it "
                             "away (and re-run) or restore it from a copy",
                             path=str(self.path)) from None
        except sqlite3.DatabaseError as exn:
            self.close()
            raise StoreError(f"corrupt results store ({exn}); it was not modified: move it "
                             "away (and re-run) or restore it from a copy",
                             path=str(self.path)) from None
        if writer:
            self._repair()

    # -- opening ---------------------------------------------------------------------------
    def _lock(self) -> None:
        try:
            fd = os.open(self.folder / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exn:
            raise StoreError(f"cannot lock the folder: {exn.strerror or exn}",
                             path=str(self.folder / LOCK_FILE)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise StoreError("another batch process is writing to this folder",
                             path=str(self.folder)) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._lock_fd = fd

    def _validate(self, existed: bool, writer: bool) -> None:
        db = self.db
        if existed and not db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0] \
                and db.execute("PRAGMA application_id").fetchone()[0] == 0:
            existed = False  # created, then killed before its first commit: nothing to keep
        if existed:
            check = [r[0] for r in db.execute("PRAGMA quick_check").fetchall()]
            if check != ["ok"]:
                raise sqlite3.DatabaseError("; ".join(check[:3]))
            app = db.execute("PRAGMA application_id").fetchone()[0]
            if app != APPLICATION_ID:
                raise StoreError("an SQLite database, but not a stanceplan results store (it "
                                 "was not modified): move it away or choose another --out",
                                 path=str(self.path))
            schema = db.execute("PRAGMA user_version").fetchone()[0]
            if schema > SCHEMA_VERSION:
                raise StoreError(f"written by a newer stanceplan (schema {schema} > "
                                 f"{SCHEMA_VERSION})", path=str(self.path))
            tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master "
                                               "WHERE type = 'table'")}
            if not {"tasks", "runs"} <= tables:
                raise sqlite3.DatabaseError("tables 'tasks' and 'runs' missing")
            cols = {r[1] for r in db.execute("PRAGMA table_info(tasks)")}
            missing = set(COLUMNS) - cols
            added = {c for c in missing if ADDED_COLUMNS.get(c, 0) > schema}
            if missing - added:
                raise sqlite3.DatabaseError(f"columns missing: {sorted(missing - added)}")
            if added and writer:
                db.execute("BEGIN IMMEDIATE")
                for c in sorted(added):
                    db.execute(f"ALTER TABLE tasks ADD COLUMN {c} {COLUMNS[c]}")
                db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                db.execute("COMMIT")
            elif added:
                self._absent = added
        if writer:
            db.execute("PRAGMA journal_mode = WAL")
            db.execute("PRAGMA synchronous = FULL")
        if not existed:
            if not writer:  # pragma: no cover - readers need an existing store
                raise StoreError("empty results store", path=str(self.path))
            db.execute("BEGIN IMMEDIATE")
            db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            db.execute("CREATE TABLE tasks (" + ", ".join(
                f"{k} {v}" for k, v in COLUMNS.items()) + ")")
            db.execute(f"CREATE TABLE runs ({_RUN_COLUMNS})")
            db.execute("COMMIT")

    def _repair(self) -> None:
        for tmp in self.plans.glob("*.tmp"):
            tmp.unlink(missing_ok=True)
        bad = []
        for key, rel in self.db.execute("SELECT key, plan_path FROM tasks WHERE status = "
                                        "'found'").fetchall():
            path = self.folder / rel if rel else None
            try:
                if path is None:
                    raise OSError("no plan file recorded")
                json.loads(path.read_text())
            except (OSError, ValueError):
                bad.append(key)
        if bad:
            self.db.execute("BEGIN")
            self.db.executemany("DELETE FROM tasks WHERE key = ?", [(k,) for k in bad])
            self.db.execute("COMMIT")
            self.repairs.append(f"{len(bad)} found task(s) had a missing or unreadable plan "
                                "file: they will run again")

    # -- writing ---------------------------------------------------------------------------
    def begin_run(self, *, batch_path: str, batch_name: str, batch_text: str,
                  code_version: str, executor: str, keys: list[str], skipped: int) -> int:
        """Record a batch invocation; its id."""
        cur = self.db.execute(
            "INSERT INTO runs (started_at, batch_path, batch_name, batch_text, code_version, "
            "executor, task_keys, tasks_total, tasks_skipped, state) VALUES "
            "(?, ?, ?, ?, ?, ?, ?, ?, ?, 'running')",
            (time.time(), batch_path, batch_name, batch_text, code_version, executor,
             json.dumps(keys), len(keys), skipped))
        return int(cur.lastrowid or 0)

    def end_run(self, run_id: int, state: str) -> None:
        """Mark a batch invocation complete / interrupted."""
        self.db.execute("UPDATE runs SET finished_at = ?, state = ? WHERE run_id = ?",
                        (time.time(), state, run_id))

    def record(self, task: Task, row: dict[str, Any], run_id: int) -> None:
        """Store a finished task (its plan file first, atomically; then its row in one
        transaction)."""
        key = task.key
        values: dict[str, Any] = {c: row.get(c) for c in COLUMNS}
        plan_json = row.get("plan_json")
        if plan_json:
            final = self.plans / f"{key}.json"
            tmp = final.with_name(final.name + ".tmp")
            try:
                tmp.write_text(plan_json)
                tmp.replace(final)
            except OSError as exn:
                raise StoreError(f"cannot write a plan file: {exn.strerror or exn}",
                                 path=str(final)) from None
            values["plan_path"] = f"{PLANS_DIR}/{key}.json"
        else:
            values["plan_path"] = None
        values.update(key=key, run_id=run_id, scenario=task.scenario, seed=task.seed,
                      equilibrium=task.equilibrium, planner=task.planner,
                      time_limit=task.time_limit, settings=json.dumps(task.settings,
                                                                      sort_keys=True),
                      verify=int(task.verify), timeout=task.timeout, finished_at=time.time())
        for c in ("verified",):
            if values[c] is not None:
                values[c] = int(bool(values[c]))
        cols = list(values)
        self.db.execute("BEGIN IMMEDIATE")
        try:
            self.db.execute(f"INSERT OR REPLACE INTO tasks ({', '.join(cols)}) VALUES "
                            f"({', '.join('?' for _ in cols)})", [values[c] for c in cols])
            self.db.execute("COMMIT")
        except BaseException:
            if self.db.in_transaction:
                self.db.execute("ROLLBACK")
            raise

    def forget(self, keys: Iterable[str]) -> int:
        """Remove rows (``--rerun`` / ``--retry-failed``); how many."""
        keys = list(keys)
        self.db.execute("BEGIN IMMEDIATE")
        n = 0
        for k in keys:
            n += self.db.execute("DELETE FROM tasks WHERE key = ?", (k,)).rowcount
        self.db.execute("COMMIT")
        return n

    # -- reading ---------------------------------------------------------------------------
    def statuses(self) -> dict[str, str]:
        """key → status of every stored task."""
        return dict(self.db.execute("SELECT key, status FROM tasks").fetchall())

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """Stored task rows (all, or those of ``keys``), in insertion order."""
        rows = [dict(r) for r in self.db.execute("SELECT * FROM tasks ORDER BY rowid")]
        for r in rows:
            for c in self._absent:
                r[c] = None
        if keys is not None:
            wanted = set(keys)
            rows = [r for r in rows if r["key"] in wanted]
        for r in rows:
            r["settings"] = json.loads(r["settings"]) if r["settings"] else {}
            if r["verified"] is not None:
                r["verified"] = bool(r["verified"])
            r["verify"] = bool(r["verify"])
        return rows

    def runs(self) -> list[dict[str, Any]]:
        """Batch invocations, oldest first."""
        out = []
        for r in self.db.execute("SELECT * FROM runs ORDER BY run_id"):
            d = dict(r)
            d["task_keys"] = json.loads(d["task_keys"] or "[]")
            out.append(d)
        return out

    def close(self) -> None:
        """Close the database and release the folder's lock."""
        db = getattr(self, "db", None)
        if db is not None:
            db.close()
            self.db = None  # type: ignore[assignment]
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
