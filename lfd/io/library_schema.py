"""The task library's SQLite schema, its migrations, and the encodings of its columns (``.npy`` bytes, JSON).

Schema versions
---------------
1. lfd 0.1: the segmenter's labels and action points inside the provenance JSON.
2. ``tasks.labels`` (label -> perceived object) and ``tasks.action_points``
   (arm -> list of :meth:`lfd.types.ActionPoint.to_json` records) are columns of
   their own. A version-1 file is migrated in place, in one transaction, when it
   is opened: the two keys move out of the provenance; nothing else changes.
"""

from __future__ import annotations

import io
import json
import sqlite3
import time
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import LibraryError
from lfd.types import ActionPoint

__all__ = [
    "SCHEMA_VERSION",
    "TABLES",
    "create",
    "migrate",
    "npy",
    "array",
    "to_json",
    "action_points_json",
    "action_points_from_json",
]

SCHEMA_VERSION = 2
TABLES = ("objects", "shapes", "arms")  # the tables of a task's rows besides ``tasks``

_DDL = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE tasks (
    id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL, version INTEGER NOT NULL,
    created TEXT NOT NULL, lfd_version TEXT NOT NULL, n_objects INTEGER NOT NULL,
    n_actions INTEGER NOT NULL, arms TEXT NOT NULL, actions TEXT NOT NULL, provenance TEXT NOT NULL,
    labels TEXT NOT NULL DEFAULT '{}', action_points TEXT NOT NULL DEFAULT '{}',
    UNIQUE (name, version));
CREATE TABLE objects (
    task_id INTEGER NOT NULL, position INTEGER NOT NULL, label TEXT NOT NULL,
    pose BLOB NOT NULL, size BLOB NOT NULL, PRIMARY KEY (task_id, position));
CREATE TABLE shapes (
    task_id INTEGER NOT NULL, position INTEGER NOT NULL, perceived TEXT NOT NULL, labels TEXT NOT NULL,
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL, sx REAL NOT NULL, sy REAL NOT NULL, sz REAL NOT NULL,
    PRIMARY KEY (task_id, position));
CREATE TABLE arms (
    task_id INTEGER NOT NULL, position INTEGER NOT NULL, arm TEXT NOT NULL,
    priors BLOB NOT NULL, means BLOB NOT NULL, covariances BLOB NOT NULL,
    t BLOB NOT NULL, pose BLOB NOT NULL, covariance BLOB NOT NULL, PRIMARY KEY (task_id, arm));
"""


def create(cur: sqlite3.Cursor, created_by: str) -> None:
    """The tables of a new library, inside the caller's transaction (executescript would commit it)."""
    for statement in filter(str.strip, _DDL.split(";")):
        cur.execute(statement)
    cur.execute("INSERT INTO meta VALUES ('schema_version', ?), ('created_by', ?)", (str(SCHEMA_VERSION), created_by))


def enable_wal(conn: sqlite3.Connection, timeout_s: float) -> None:
    """Switch to WAL; the switch needs a brief exclusive lock, so several processes opening a new file retry."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            conn.execute("PRAGMA journal_mode = WAL")
            return
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or time.monotonic() > deadline:
                raise
            time.sleep(0.05)


def check_or_create(cur: sqlite3.Cursor, path: Path, created_by: str) -> None:
    """Create the tables of an empty file, migrate an older library, refuse anything else (inside a transaction)."""
    tables = {r[0] for r in cur.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if tables and "meta" not in tables:
        raise LibraryError(
            f"{str(path)!r} is an SQLite file but not an lfd task library: expected a 'meta' table, "
            f"received tables {sorted(tables)}. Point paths.library at another file."
        )
    if not tables:
        create(cur, created_by)
        return
    row = cur.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    if row is None:
        raise LibraryError(
            f"{str(path)!r} is an SQLite file but not an lfd task library: expected a schema_version in "
            "its 'meta' table, received none. Point paths.library at another file."
        )
    if int(row[0]) < SCHEMA_VERSION:
        migrate(cur, int(row[0]))
    elif int(row[0]) > SCHEMA_VERSION:
        raise LibraryError(
            f"The task library {str(path)!r} was written by a newer lfd: expected schema version "
            f"<= {SCHEMA_VERSION}, received schema version {int(row[0])}. Upgrade lfd "
            "(pip install -U lfd) or use another library file."
        )


def migrate(cur: sqlite3.Cursor, from_version: int) -> None:
    """Bring a library of schema ``from_version`` to :data:`SCHEMA_VERSION`, inside the caller's transaction."""
    if from_version < 2:
        cur.execute("ALTER TABLE tasks ADD COLUMN labels TEXT NOT NULL DEFAULT '{}'")
        cur.execute("ALTER TABLE tasks ADD COLUMN action_points TEXT NOT NULL DEFAULT '{}'")
        for tid, text in cur.execute("SELECT id, provenance FROM tasks").fetchall():
            provenance = json.loads(text)
            labels = provenance.pop("labels", None) or {}
            points = {
                arm: [ActionPoint.from_json(p).to_json() for p in records]
                for arm, records in (provenance.pop("action_points", None) or {}).items()
            }
            cur.execute(
                "UPDATE tasks SET provenance = ?, labels = ?, action_points = ? WHERE id = ?",
                (json.dumps(provenance), json.dumps(labels), json.dumps(points), tid),
            )
    cur.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))


def missing_task(cur: sqlite3.Cursor, path: Path, name: str, version: int | None, verb: str) -> str:
    """The message for a task (or task version) that ``verb`` cannot find: what is stored, and how to list it."""
    import difflib

    names = sorted({r[0] for r in cur.execute("SELECT name FROM tasks")})
    if name in names:
        have = [r[0] for r in cur.execute("SELECT version FROM tasks WHERE name = ? ORDER BY version", (name,))]
        return (
            f"Cannot {verb} task {name!r} version {version}: expected one of its versions {have}, "
            f"received {version}. Choose a stored version (library.version=<n>) "
            "or leave it out for the latest."
        )
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    return (
        f"Cannot {verb} task {name!r}: expected one of the stored tasks {names} in {str(path)!r}, "
        f"received {name!r}.{hint} List them with python -m lfd stage=library library.action=list."
    )


def npy(arr: np.ndarray) -> bytes:
    """``.npy`` bytes of an array (exact float64 round trip, no pickle)."""
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


def array(blob: bytes) -> np.ndarray:
    return np.load(io.BytesIO(blob), allow_pickle=False)


def to_json(value: Any) -> str:
    """JSON text of plain data; numpy scalars and arrays become numbers and lists, paths strings."""
    return json.dumps(value, default=_json_default)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value).__name__)


def action_points_json(points: dict[str, tuple[ActionPoint, ...]]) -> str:
    return json.dumps({arm: [p.to_json() for p in records] for arm, records in points.items()})


def action_points_from_json(text: str) -> dict[str, tuple[ActionPoint, ...]]:
    return {arm: tuple(ActionPoint.from_json(p) for p in records) for arm, records in json.loads(text).items()}
