"""The task library's SQLite schema, its migrations, and the encodings of its columns (``.npy`` bytes, JSON).

Tables (no pickles anywhere):

- ``meta``: ``schema_version`` (a file written by a newer lfd is refused with
  a clear :class:`LibraryError`, never misread) and the creating lfd version;
- ``tasks``: one row per (name, version): creation time, lfd version, counts,
  and as JSON the actions, the provenance, the labels and the action points;
- ``names``: per name the highest version ever given and the active version;
- ``objects``: the labelled objects, poses and sizes as ``.npy`` bytes;
- ``shapes``: the distinct perceived objects (centre, size) in plain columns,
  so that matching reads one small table and deserialises no trajectory;
- ``arms``: per arm the mixture model and the learned trajectory with its
  covariance, as ``.npy`` bytes (exact float64 round trip);
- ``arm_frames``: the frames of a task-parameterised arm model (``gmm=tpgmm``).

Schema versions
---------------
1. lfd 0.1: the segmenter's labels and action points inside the provenance JSON.
2. ``tasks.labels`` (label -> perceived object) and ``tasks.action_points``
   (arm -> list of :meth:`lfd.types.ActionPoint.to_json` records) are columns of
   their own. A version-1 file is migrated in place, in one transaction, when it
   is opened: the two keys move out of the provenance; nothing else changes.
3. ``names``: per task name the highest version ever given (``last_version``, so
   that a version number is never given twice, even after a delete) and the
   version matching uses (``active_version``; NULL: the newest stored one). A
   version-2 file is migrated when opened for writing: each name gets its highest
   stored version and no active marker, so matching behaves as before.
4. ``arm_frames``: a task-parameterised arm model's frames (:mod:`lfd.io.library_frames`), one row per
   framed arm keyed by ``(task_id, position)``. A version-3 file is migrated when opened for writing (an
   empty table: its tasks stay plain mixtures); read-only, it is read as it is, without frames.

A file is an lfd library when its ``meta`` table says ``created_by = 'lfd ...'``
and has a ``schema_version``; :func:`identify` checks that, the version, and the
tables and columns that version has, on a read-only connection, before anything
is written (a file lfd did not create is never changed).
"""

from __future__ import annotations

import json
import re
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import LibraryError
from lfd.io.jsonable import dumps
from lfd.io.npy import npy_bytes, read_npy
from lfd.types import ActionPoint

__all__ = [
    "SCHEMA_VERSION",
    "TABLES",
    "MAX_VERSION",
    "create",
    "identify",
    "foreign",
    "migrate",
    "npy",
    "array",
    "to_json",
    "action_points_json",
    "action_points_from_json",
]

SCHEMA_VERSION = 4
TABLES = ("objects", "shapes", "arms", "arm_frames")  # the tables of a task's rows besides ``tasks``
MAX_VERSION = 2**62  # far beyond any real count; SQLite's integers end at 2**63 - 1
_REQUIRED: dict[int, dict[str, set[str]]] = {  # schema version -> the tables and columns it adds
    1: {
        "meta": {"key", "value"},
        "tasks": {
            "id",
            "name",
            "version",
            "created",
            "lfd_version",
            "n_objects",
            "n_actions",
            "arms",
            "actions",
            "provenance",
        },
        "objects": {"task_id", "position", "label", "pose", "size"},
        "shapes": {"task_id", "position", "perceived", "labels", "x", "y", "z", "sx", "sy", "sz"},
        "arms": {"task_id", "position", "arm", "priors", "means", "covariances", "t", "pose", "covariance"},
    },
    2: {"tasks": {"labels", "action_points"}},
    3: {"names": {"name", "last_version", "active_version"}},
    4: {"arm_frames": {"task_id", "position", "frame_names", "frame_means", "frame_covariances", "reference_frames"}},
}
FRAMES_DDL = (
    "CREATE TABLE arm_frames (task_id INTEGER NOT NULL, position INTEGER NOT NULL, frame_names TEXT NOT NULL, "
    "frame_means BLOB NOT NULL, frame_covariances BLOB NOT NULL, reference_frames BLOB NOT NULL, "
    "PRIMARY KEY (task_id, position))"
)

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
CREATE TABLE names (name TEXT PRIMARY KEY, last_version INTEGER NOT NULL, active_version INTEGER);
"""
_DDL += FRAMES_DDL + ";\n"


def create(cur: sqlite3.Cursor, created_by: str) -> None:
    """The tables of a new library, inside the caller's transaction (executescript would commit it)."""
    for statement in filter(str.strip, _DDL.split(";")):
        cur.execute(statement)
    cur.execute("INSERT INTO meta VALUES ('schema_version', ?), ('created_by', ?)", (str(SCHEMA_VERSION), created_by))


def foreign(path: Path, expected: str, received: str) -> LibraryError:
    return LibraryError(
        f"{str(path)!r} is an SQLite file but not an lfd task library: expected {expected}, received {received}. "
        "lfd left it unchanged. Point paths.library at another file (a new library is created where none exists)."
    )


def _tampered(path: Path, what: str, expected: str, received: str) -> LibraryError:
    return LibraryError(
        f"The task library {str(path)!r} is damaged or was edited by hand: {what}: expected {expected}, received "
        f"{received}. lfd left it unchanged. Restore it from a backup, or move it away to start a new library."
    )


def identify(conn: sqlite3.Connection | sqlite3.Cursor, path: Path) -> int | None:
    """The schema version of the lfd library behind ``conn``; None for a database without tables.

    Reads only. Raises :class:`LibraryError` for a file lfd did not create, an odd
    ``schema_version``, a newer schema, or missing tables or columns.
    """
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if not tables:
        return None
    if "meta" not in tables:
        raise foreign(path, "a 'meta' table", f"tables {sorted(tables)[:20]}")
    try:
        meta = dict(conn.execute("SELECT key, value FROM meta WHERE key IN ('schema_version', 'created_by')"))
    except sqlite3.DatabaseError as exc:
        raise foreign(path, "lfd's 'meta' table (key, value)", f"a 'meta' table that differs ({exc})") from exc
    if "schema_version" not in meta:
        raise foreign(path, "a schema_version in its 'meta' table", "none")
    created_by = meta.get("created_by")
    if not (isinstance(created_by, str) and created_by.startswith("lfd")):
        raise foreign(path, "meta.created_by = 'lfd <version>'", repr(created_by)[:80])
    raw = meta["schema_version"]
    text = str(raw).strip() if isinstance(raw, (str, int)) and not isinstance(raw, bool) else ""
    if not re.fullmatch(r"[0-9]{1,18}", text) or int(text) < 1:
        raise _tampered(path, "its schema_version", f"an integer in [1, {SCHEMA_VERSION}]", repr(raw)[:80])
    version = int(text)
    if version > SCHEMA_VERSION:
        raise LibraryError(
            f"The task library {str(path)!r} was written by a newer lfd: expected schema version "
            f"<= {SCHEMA_VERSION}, received schema version {version}. Upgrade lfd "
            "(pip install -U lfd) or use another library file."
        )
    needed: dict[str, set[str]] = {}
    for v in range(1, version + 1):
        for table, columns in _REQUIRED[v].items():
            needed.setdefault(table, set()).update(columns)
    missing = sorted(set(needed) - tables)
    if missing:
        raise _tampered(path, "tables are missing", f"the tables {sorted(needed)}", f"none named {missing}")
    for table, columns in needed.items():
        have = {r[1] for r in conn.execute(f"PRAGMA table_info({table})")}
        if not columns <= have:
            raise _tampered(
                path, f"the table {table!r} lacks columns", f"the columns {sorted(columns)}", f"{sorted(have)}"
            )
    return version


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
    if from_version < 3:
        cur.execute("CREATE TABLE names (name TEXT PRIMARY KEY, last_version INTEGER NOT NULL, active_version INTEGER)")
        cur.execute("INSERT INTO names SELECT name, MAX(version), NULL FROM tasks GROUP BY name")
    if from_version < 4:
        cur.execute(FRAMES_DDL)
    cur.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))


def missing_task(cur: sqlite3.Cursor, path: Path, name: str, version: int | None, verb: str) -> str:
    """The message for a task (or task version) that ``verb`` cannot find: what is stored, and how to list it."""
    import difflib

    names = sorted({r[0] for r in cur.execute("SELECT name FROM tasks")}, key=str)  # str: a tampered BLOB name
    if name in names:
        have = [r[0] for r in cur.execute("SELECT version FROM tasks WHERE name = ? ORDER BY version", (name,))]
        return (
            f"Cannot {verb} task {name!r} version {version}: expected one of its versions {have} in "
            f"{str(path)!r}, received {version}. Choose a stored version (library.version=<n>) "
            "or leave it out for the active one."
        )
    close = difflib.get_close_matches(name, [n for n in names if isinstance(n, str)], n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    return (
        f"Cannot {verb} task {name!r}: expected one of the stored tasks {names} in {str(path)!r}, "
        f"received {name!r}.{hint} List them with python -m lfd stage=library library.action=list."
    )


def npy(arr: np.ndarray) -> bytes:
    """``.npy`` bytes of an array (exact float64 round trip, no pickle)."""
    return npy_bytes(arr)


def array(blob: bytes, what: str = "an array of the task library") -> np.ndarray:
    """The array in ``.npy`` bytes, header checked first (:func:`lfd.io.npy.read_npy`; raises DataError)."""
    if not isinstance(blob, bytes):
        from lfd.errors import DataError

        raise DataError(f"{what} is not .npy bytes: expected a BLOB, received {type(blob).__name__}")
    return read_npy(blob, what)


def to_json(value: Any) -> str:
    """Strict JSON text of plain data (:mod:`lfd.io.jsonable`: NaN as null); another type is a ``TypeError``."""
    return dumps(value, strict=True)


def action_points_json(points: dict[str, tuple[ActionPoint, ...]]) -> str:
    return dumps({arm: [p.to_json() for p in records] for arm, records in points.items()}, strict=True)


def action_points_from_json(text: str) -> dict[str, tuple[ActionPoint, ...]]:
    return {arm: tuple(ActionPoint.from_json(p) for p in records) for arm, records in json.loads(text).items()}
