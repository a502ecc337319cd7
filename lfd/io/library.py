"""The Task Robot Library: learned tasks in one SQLite file (paper section 4).

.. code-block:: python

    with lfd.TaskLibrary("~/.lfd/library.sqlite") as lib:
        version = lib.add(task)                 # relearning a name adds a version, and makes it the active one
        task = lib.get("stack")                 # the active version; get("stack", 1) for another one
        lib.activate("stack", 1)                # matching (lfd.online.matching.match) now uses version 1

Versions: each name's versions are numbered 1, 2, ... and a number is never
given twice, even after a delete (``names.last_version``). Matching considers one
version per name, the *active* one: the version the last normal run stored, or
the one :meth:`TaskLibrary.activate` chose (``python -m lfd stage=library
library.action=activate library.task=<name> library.version=<n>``); a name without
an active marker (or whose active version was deleted) uses its newest version.
``add(task, activate=False)`` (what the jobs of a ``-m`` sweep do) stores a version
without changing what matching uses.

Storage, with no pickles anywhere: the tables of :mod:`lfd.io.library_schema`.

Every write is one ``BEGIN IMMEDIATE`` transaction; the file is in WAL mode
with a busy timeout, so concurrent writers (processes of a sweep) queue
instead of failing, and each new version number is taken inside the writer's
transaction. A file is inspected read-only before anything is written
(:mod:`lfd.io.library_open`): a file lfd did not create is never changed, and a
library that cannot be written (a read-only file or folder) opens read-only, for
listing, showing and matching. Provenance must be JSON-serialisable (numpy
scalars and arrays are converted to numbers and lists; tuples come back as lists).
"""

from __future__ import annotations

import builtins
import json
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from lfd._version import __version__
from lfd.errors import LibraryError
from lfd.io import library_schema as schema
from lfd.io.library_frames import read_frames, with_frames
from lfd.io.library_open import enable_wal, open_library
from lfd.io.library_rows import (
    CHOSEN,
    CHOSEN_WITHOUT_NAMES,
    TaskSummary,
    check_references,
    damaged,
    decode_candidates,
    decode_summary,
    decode_task,
    decoding,
    insert_task,
    next_version,
    version_arg,
)
from lfd.io.library_schema import SCHEMA_VERSION
from lfd.types import Candidate, Task

__all__ = ["SCHEMA_VERSION", "BUSY_TIMEOUT_S", "TaskSummary", "TaskLibrary"]

BUSY_TIMEOUT_S = 60.0
_TASK_COLUMNS = "id, version, actions, provenance, labels, action_points"


class TaskLibrary:
    """The task library in the SQLite file ``path`` (created when absent).

    Parameters
    ----------
    path : str or Path
    timeout_s : float
        How long a writer waits for another writer before giving up.
    read_only : bool or None
        True: never write (add, delete and activate raise LibraryError). None (the
        default): read-only when the file or its folder is not writable.
    """

    def __init__(self, path: str | Path, timeout_s: float = BUSY_TIMEOUT_S, read_only: bool | None = None) -> None:
        self.path = Path(path).expanduser()
        self._writes, self._wal, self._timeout_s = 0, False, timeout_s
        self._conn, self._version, self._read_only = open_library(self.path, timeout_s, read_only, f"lfd {__version__}")

    @property
    def read_only(self) -> bool:
        """True when this library was opened read-only (see ``read_only``)."""
        return bool(self._read_only)

    @contextmanager
    def _sqlite(self, action: str) -> Iterator[None]:
        """SQLite's own errors (locked for too long, a disk I/O error, a malformed file) as LibraryError."""
        try:
            yield
        except UnicodeDecodeError as exc:  # a text column that is not UTF-8
            raise damaged(self.path, action, exc) from exc
        except sqlite3.Error as exc:
            hint = (
                "another process held the write lock for longer than timeout_s; try again"
                if "locked" in str(exc)
                else "check the disk and the file's permissions, or restore the library from a backup"
            )
            raise LibraryError(
                f"The task library {str(self.path)!r} cannot {action}: expected SQLite to complete it, received "
                f"{type(exc).__name__}: {exc}. {hint.capitalize()}."
            ) from exc

    @contextmanager
    def _write(self, action: str) -> Iterator[sqlite3.Cursor]:
        """One transaction holding the write lock from its start (no lock upgrade deadlocks)."""
        if self._read_only:
            raise LibraryError(
                f"Cannot {action}: the task library {str(self.path)!r} is open read-only ({self._read_only}): "
                "expected a writable library, received a read-only one. Listing, showing and matching work; to "
                "learn, delete or activate, make the file and its folder writable or point paths.library elsewhere."
            )
        self._writes += 1
        with self._sqlite(action):
            if not self._wal:  # the first write of this connection: the library's file moves to WAL if it is not yet
                enable_wal(self._conn, self._timeout_s)
                self._wal = True
            cur = self._conn.cursor()
            cur.execute("BEGIN IMMEDIATE")
            try:
                yield cur
            except BaseException:
                cur.execute("ROLLBACK")
                raise
            cur.execute("COMMIT")

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> TaskLibrary:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"TaskLibrary({str(self.path)!r})"

    # ------------------------------------------------------------------ writing
    def add(self, task: Task, activate: bool = True) -> int:
        """Store ``task`` as the next version of its name; return that version (1, 2, ...).

        ``activate=False`` keeps what matching uses for the name (a sweep job's result).
        """
        try:
            check_references(task)
        except ValueError as exc:  # it could be stored, but never read back
            raise LibraryError(
                f"Task {task.name!r} cannot be stored: {exc}. Expected a task whose actions, action points and "
                "labels name its own objects and arms, as the segmenter builds it."
            ) from exc
        try:
            provenance = schema.to_json(task.provenance)
        except (TypeError, ValueError) as exc:
            raise LibraryError(
                f"Task {task.name!r} cannot be stored: expected a JSON-serialisable provenance, received a "
                f"value of type {exc}. Convert it to str, numbers, lists or dicts before adding the task."
            ) from exc
        actions = json.dumps([[a.kind, a.arm, a.object_id, int(a.start), int(a.stop)] for a in task.actions])
        created = datetime.now(UTC).isoformat(timespec="microseconds")
        with self._write(f"store task {task.name!r}") as cur:
            version = next_version(cur, self.path, task.name, activate)
            insert_task(cur, task, version, created, actions, provenance)
        return version

    def delete(self, name: str, version: int | None = None) -> int:
        """Delete one version of a task, or every version when ``version`` is None; return how many.

        The numbers stay taken. Deleting the active version makes the newest remaining one active.
        """
        version = version_arg(version, self.path)
        with self._write(f"delete task {name!r}") as cur:
            ids = [
                r[0]
                for r in cur.execute(
                    "SELECT id FROM tasks WHERE name = ?" + ("" if version is None else " AND version = ?"),
                    (name,) if version is None else (name, version),
                )
            ]
            if not ids:
                raise LibraryError(schema.missing_task(cur, self.path, name, version, "delete"))
            marks = ",".join("?" * len(ids))
            for table in schema.TABLES:
                cur.execute(f"DELETE FROM {table} WHERE task_id IN ({marks})", ids)
            cur.execute(f"DELETE FROM tasks WHERE id IN ({marks})", ids)
            cur.execute(
                "UPDATE names SET active_version = NULL WHERE name = ? AND (? IS NULL OR active_version = ?)",
                (name, version, version),
            )
        return len(ids)

    def activate(self, name: str, version: int) -> None:
        """Make ``version`` the one matching uses for ``name`` (it must be stored)."""
        checked = version_arg(version, self.path)
        with self._write(f"activate task {name!r}") as cur:
            stored = cur.execute("SELECT 1 FROM tasks WHERE name = ? AND version = ?", (name, checked)).fetchone()
            if stored is None or checked is None:
                raise LibraryError(schema.missing_task(cur, self.path, name, checked, "activate"))
            cur.execute(
                "INSERT INTO names (name, last_version, active_version) SELECT ?, MAX(version), ? FROM tasks "
                "WHERE name = ? ON CONFLICT (name) DO UPDATE SET active_version = excluded.active_version",
                (name, checked, name),
            )

    # ------------------------------------------------------------------ reading
    def _chosen(self) -> str:
        return CHOSEN if self._version >= 3 else CHOSEN_WITHOUT_NAMES

    def active_version(self, name: str) -> int | None:
        """The version of ``name`` that matching uses (None when no version of it is stored)."""
        with self._sqlite("read the active versions"):
            row = self._conn.execute(f"SELECT version FROM ({self._chosen()}) WHERE name = ?", (name,)).fetchone()
        return None if row is None else int(row[0])

    def versions(self, name: str) -> list[int]:
        """The stored versions of ``name``, oldest first (empty when unknown)."""
        with self._sqlite("list versions"):
            rows = self._conn.execute("SELECT version FROM tasks WHERE name = ? ORDER BY version", (name,)).fetchall()
        return [r[0] for r in rows]

    def list(self) -> list[TaskSummary]:
        """Every stored task version, by name then version; ``active`` marks the version matching uses."""
        with self._sqlite("list its tasks"), decoding(self.path, "listing"):
            active = set(self._conn.execute(self._chosen()).fetchall())
            rows = self._conn.execute(
                "SELECT name, version, created, n_objects, n_actions, arms FROM tasks ORDER BY name, version"
            ).fetchall()
        out = []
        for row in rows:
            with decoding(self.path, "listing", row[0], row[1]):
                out.append(decode_summary(row, (row[0], row[1]) in active))
        return out

    def __len__(self) -> int:
        with self._sqlite("count its tasks"):
            return int(self._conn.execute("SELECT COUNT(*) FROM tasks").fetchone()[0])

    def get(self, name: str, version: int | None = None) -> Task:
        """The task ``name`` at ``version`` (the active version when None: the newest unless another was activated)."""
        version = version_arg(version, self.path)
        with self._sqlite(f"read task {name!r}"):
            cur = self._conn.cursor()
            if version is None:
                row = cur.execute(
                    f"SELECT {_TASK_COLUMNS} FROM tasks WHERE name = ? AND version = "
                    f"(SELECT version FROM ({self._chosen()}) WHERE name = ?)",
                    (name, name),
                ).fetchone()
            else:
                row = cur.execute(
                    f"SELECT {_TASK_COLUMNS} FROM tasks WHERE name = ? AND version = ?", (name, version)
                ).fetchone()
            if row is None:
                raise LibraryError(schema.missing_task(cur, self.path, name, version, "get"))
            objects = cur.execute(
                "SELECT label, pose, size FROM objects WHERE task_id = ? ORDER BY position", (row[0],)
            ).fetchall()
            arms = cur.execute(
                "SELECT arm, priors, means, covariances, t, pose, covariance FROM arms WHERE task_id = ? "
                "ORDER BY position",
                (row[0],),
            ).fetchall()
            frames = read_frames(cur, row[0], self._version)
        with decoding(self.path, "reading it", name, row[1]):
            return with_frames(decode_task(name, row, objects, arms), frames)

    def candidates(self) -> builtins.list[Candidate]:  # builtins: the method list() shadows the type here
        """The active version of every task as :class:`lfd.types.Candidate` (no trajectory read).

        Kept between calls until this or another connection changes the file
        (SQLite's ``data_version`` and this object's own writes tell).
        """
        with self._sqlite("read its tasks for matching"):
            key = (self._conn.execute("PRAGMA data_version").fetchone()[0], self._writes)
            if getattr(self, "_cached", (None,))[0] != key:
                rows = self._conn.execute(
                    "SELECT t.name, t.version, s.task_id, s.perceived, s.labels, s.x, s.y, s.z, s.sx, s.sy, s.sz "
                    f"FROM shapes s JOIN tasks t ON t.id = s.task_id JOIN ({self._chosen()}) c "
                    "ON c.name = t.name AND c.version = t.version ORDER BY s.task_id, s.position"
                ).fetchall()
                with decoding(self.path, "matching"):
                    self._cached = (key, decode_candidates(rows))
        return list(self._cached[1])
