"""The Task Robot Library: learned tasks in one SQLite file (paper section 4).

.. code-block:: python

    with lfd.TaskLibrary("~/.lfd/library.sqlite") as lib:
        version = lib.add(task)                 # relearning a name adds a version
        task = lib.get("stack")                 # latest version; get("stack", 1) for an older one

Storage, with no pickles anywhere:

- ``meta``: ``schema_version`` (a file written by a newer lfd is refused with
  a clear :class:`LibraryError`, never misread) and the creating lfd version;
- ``tasks``: one row per (name, version): creation time, lfd version, counts,
  and as JSON the actions, the provenance, the labels and the action points
  (schema versions and migrations: :mod:`lfd.io.library_schema`);
- ``objects``: the labelled objects, poses and sizes as ``.npy`` bytes;
- ``shapes``: the distinct perceived objects (centre, size) in plain columns,
  so that matching reads one small table and deserialises no trajectory;
- ``arms``: per arm the mixture model and the learned trajectory with its
  covariance, as ``.npy`` bytes (exact float64 round trip).

Every write is one ``BEGIN IMMEDIATE`` transaction; the file is in WAL mode
with a busy timeout, so concurrent writers (processes of a sweep) queue
instead of failing, and each new version number is taken inside the writer's
transaction. Provenance must be JSON-serialisable (numpy scalars and arrays
are converted to numbers and lists; tuples come back as lists).
"""

from __future__ import annotations

import builtins
import json
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import NamedTuple

import numpy as np

from lfd._version import __version__
from lfd.errors import LibraryError
from lfd.geometry import distinct_objects
from lfd.io import library_schema as schema
from lfd.io.library_schema import SCHEMA_VERSION, array, npy
from lfd.types import (
    Action,
    ArmModel,
    Candidate,
    LearnedTrajectory,
    MixtureModel,
    ObjectObservation,
    StoredObject,
    Task,
)

__all__ = ["SCHEMA_VERSION", "BUSY_TIMEOUT_S", "TaskSummary", "TaskLibrary"]

BUSY_TIMEOUT_S = 60.0
_TASK_COLUMNS = "id, version, actions, provenance, labels, action_points"


class TaskSummary(NamedTuple):
    """One row of :meth:`TaskLibrary.list`."""

    name: str
    version: int
    created: str
    n_objects: int
    n_actions: int
    arms: tuple[str, ...]


class TaskLibrary:
    """The task library in the SQLite file ``path`` (created when absent).

    Parameters
    ----------
    path : str or Path
    timeout_s : float
        How long a writer waits for another writer before giving up.
    """

    def __init__(self, path: str | Path, timeout_s: float = BUSY_TIMEOUT_S) -> None:
        self.path = Path(path).expanduser()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._conn = sqlite3.connect(str(self.path), timeout=timeout_s, isolation_level=None)
        try:
            self._conn.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
            self._wal(timeout_s)
            self._init_schema()
        except sqlite3.DatabaseError as exc:
            self._conn.close()
            raise LibraryError(
                f"Cannot open the task library {str(self.path)!r}: expected an lfd task library (SQLite), "
                f"received a file SQLite cannot read ({exc}). Move the file away or point paths.library "
                "at another file; a new library is created where none exists."
            ) from exc
        except LibraryError:
            self._conn.close()
            raise

    def _wal(self, timeout_s: float) -> None:
        schema.enable_wal(self._conn, timeout_s)

    def _init_schema(self) -> None:
        with self._write() as cur:
            schema.check_or_create(cur, self.path, f"lfd {__version__}")

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Cursor]:
        """One transaction holding the write lock from its start (no lock upgrade deadlocks)."""
        self._writes = getattr(self, "_writes", 0) + 1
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
    def add(self, task: Task) -> int:
        """Store ``task`` as the next version of its name; return that version (1, 2, ...)."""

        try:
            provenance = schema.to_json(task.provenance)
        except (TypeError, ValueError) as exc:
            raise LibraryError(
                f"Task {task.name!r} cannot be stored: expected a JSON-serialisable provenance, received a "
                f"value of type {exc}. Convert it to str, numbers, lists or dicts before adding the task."
            ) from exc
        actions = json.dumps([[a.kind, a.arm, a.object_id, int(a.start), int(a.stop)] for a in task.actions])
        created = datetime.now(UTC).isoformat(timespec="microseconds")
        with self._write() as cur:
            (latest,) = cur.execute(
                "SELECT COALESCE(MAX(version), 0) FROM tasks WHERE name = ?", (task.name,)
            ).fetchone()
            version = int(latest) + 1
            cur.execute(
                "INSERT INTO tasks (name, version, created, lfd_version, n_objects, n_actions, arms, "
                "actions, provenance, labels, action_points) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    task.name,
                    version,
                    created,
                    __version__,
                    len(task.objects),
                    len(task.actions),
                    json.dumps(list(task.arms)),
                    actions,
                    provenance,
                    json.dumps(task.labels),
                    schema.action_points_json(task.action_points),
                ),
            )
            tid = cur.lastrowid
            cur.executemany(
                "INSERT INTO objects VALUES (?, ?, ?, ?, ?)",
                [(tid, i, o.name, npy(o.pose), npy(o.size)) for i, o in enumerate(task.objects)],
            )
            cur.executemany(
                "INSERT INTO shapes VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (tid, i, s.perceived, "\n".join(s.labels), *map(float, s.position), *map(float, s.size))
                    for i, s in enumerate(distinct_objects(task.objects, task.labels))
                ],
            )
            cur.executemany(
                "INSERT INTO arms VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        tid,
                        i,
                        arm,
                        npy(m.model.priors),
                        npy(m.model.means),
                        npy(m.model.covariances),
                        npy(m.trajectory.t),
                        npy(m.trajectory.pose),
                        npy(m.trajectory.covariance),
                    )
                    for i, (arm, m) in enumerate(task.arms.items())
                ],
            )
        return version

    def delete(self, name: str, version: int | None = None) -> int:
        """Delete one version of a task, or every version when ``version`` is None; return how many."""
        with self._write() as cur:
            ids = [
                r[0]
                for r in cur.execute(
                    "SELECT id FROM tasks WHERE name = ?" + ("" if version is None else " AND version = ?"),
                    (name,) if version is None else (name, int(version)),
                )
            ]
            if not ids:
                raise LibraryError(schema.missing_task(cur, self.path, name, version, "delete"))
            marks = ",".join("?" * len(ids))
            for table in schema.TABLES:
                cur.execute(f"DELETE FROM {table} WHERE task_id IN ({marks})", ids)
            cur.execute(f"DELETE FROM tasks WHERE id IN ({marks})", ids)
        return len(ids)

    # ------------------------------------------------------------------ reading
    def versions(self, name: str) -> list[int]:
        """The stored versions of ``name``, oldest first (empty when unknown)."""
        return [r[0] for r in self._conn.execute("SELECT version FROM tasks WHERE name = ? ORDER BY version", (name,))]

    def list(self) -> list[TaskSummary]:
        """Every stored task version, by name then version."""
        rows = self._conn.execute(
            "SELECT name, version, created, n_objects, n_actions, arms FROM tasks ORDER BY name, version"
        )
        return [TaskSummary(n, v, c, no, na, tuple(json.loads(a))) for n, v, c, no, na, a in rows]

    def __len__(self) -> int:
        return int(self._conn.execute("SELECT COUNT(*) FROM tasks").fetchone()[0])

    def get(self, name: str, version: int | None = None) -> Task:
        """The task ``name`` at ``version`` (the latest when None)."""
        cur = self._conn.cursor()
        if version is None:
            row = cur.execute(
                f"SELECT {_TASK_COLUMNS} FROM tasks WHERE name = ? ORDER BY version DESC LIMIT 1", (name,)
            ).fetchone()
        else:
            row = cur.execute(
                f"SELECT {_TASK_COLUMNS} FROM tasks WHERE name = ? AND version = ?", (name, int(version))
            ).fetchone()
        if row is None:
            raise LibraryError(schema.missing_task(cur, self.path, name, version, "get"))
        tid, stored_version, actions, provenance, labels, points = row
        objects = tuple(
            ObjectObservation(label, array(p), array(s))
            for label, p, s in cur.execute(
                "SELECT label, pose, size FROM objects WHERE task_id = ? ORDER BY position", (tid,)
            )
        )
        arms = {}
        for arm, pri, mu, cov, t, pose, pcov in cur.execute(
            "SELECT arm, priors, means, covariances, t, pose, covariance FROM arms WHERE task_id = ? ORDER BY position",
            (tid,),
        ):
            arms[arm] = ArmModel(
                MixtureModel(array(pri), array(mu), array(cov)), LearnedTrajectory(array(t), array(pose), array(pcov))
            )
        return Task(
            name=name,
            objects=objects,
            arms=arms,
            actions=tuple(Action(k, a, o, s, e) for k, a, o, s, e in json.loads(actions)),
            provenance=json.loads(provenance),
            version=int(stored_version),
            labels=json.loads(labels),
            action_points=schema.action_points_from_json(points),
        )

    def candidates(self) -> builtins.list[Candidate]:  # builtins: the method list() shadows the type here
        """The latest version of every task as :class:`lfd.types.Candidate` (no trajectory read).

        Kept between calls until this or another connection changes the file
        (SQLite's ``data_version`` and this object's own writes tell).
        """
        key = (self._conn.execute("PRAGMA data_version").fetchone()[0], self._writes)
        if getattr(self, "_cached", (None,))[0] != key:
            self._cached = (key, self._read_candidates())
        return list(self._cached[1])

    def _read_candidates(self) -> builtins.list[Candidate]:
        rows = self._conn.execute(
            "SELECT t.name, t.version, s.task_id, s.perceived, s.labels, s.x, s.y, s.z, s.sx, s.sy, s.sz "
            "FROM shapes s JOIN tasks t ON t.id = s.task_id "
            "JOIN (SELECT name, MAX(version) AS latest FROM tasks GROUP BY name) l "
            "ON l.name = t.name AND l.latest = t.version ORDER BY s.task_id, s.position"
        ).fetchall()
        if not rows:
            return []
        nums = np.array([r[5:] for r in rows], dtype=float)  # one array; the objects hold views of it
        grouped: dict[int, tuple[str, int, list]] = {}
        for i, (name, version, tid, perceived, labels, *_) in enumerate(rows):
            grouped.setdefault(tid, (name, version, []))[2].append(
                StoredObject(tuple(labels.split("\n")), perceived, nums[i, :3], nums[i, 3:])
            )
        return [Candidate(name, version, tuple(objs)) for name, version, objs in grouped.values()]
