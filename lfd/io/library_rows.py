"""The task library's rows: written from lfd's types, and read back with one clear error for a damaged row.

A row edited by hand or damaged on disk (JSON that does not parse, a BLOB that is
not ``.npy``, a number where a list belongs, an array of the wrong shape) raises
:class:`LibraryError` naming the library, the task and the version, and how to get
rid of it, never a raw ``JSONDecodeError``, ``TypeError`` or ``np.load`` error.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from lfd._version import __version__
from lfd.errors import LfdError, LibraryError
from lfd.geometry import distinct_objects
from lfd.io import library_schema as schema
from lfd.io.library_frames import insert_frames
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

__all__ = [
    "TaskSummary",
    "CHOSEN",
    "MAX_LABEL",
    "check_references",
    "damaged",
    "decoding",
    "decode_task",
    "decode_candidates",
    "decode_summary",
    "insert_task",
    "next_version",
    "version_arg",
]

# Per task name the version matching uses: the active one where it is set and stored, else the newest.
CHOSEN = (
    "SELECT t.name AS name, COALESCE((SELECT n.active_version FROM names n WHERE n.name = t.name AND EXISTS "
    "(SELECT 1 FROM tasks x WHERE x.name = n.name AND x.version = n.active_version)), MAX(t.version)) AS version "
    "FROM tasks t GROUP BY t.name"
)
CHOSEN_WITHOUT_NAMES = "SELECT name, MAX(version) AS version FROM tasks GROUP BY name"  # schema 2, read-only
_DAMAGE = (LfdError, ValueError, TypeError, KeyError, AttributeError, IndexError, RecursionError, OverflowError)


class TaskSummary(NamedTuple):
    """One row of :meth:`TaskLibrary.list`; ``active``: matching uses this version of the name."""

    name: str
    version: int
    created: str
    n_objects: int
    n_actions: int
    arms: tuple[str, ...]
    active: bool = False


def damaged(path: Path, task: str, exc: BaseException, name: Any = None, version: Any = None) -> LibraryError:
    which = f"task {name!r} version {version}" if name is not None else "a task row"
    deletable = name is not None and type(version) is int and 1 <= version <= schema.MAX_VERSION
    fix = (
        f"Delete it (python -m lfd stage=library library.action=delete library.task={name} library.version={version})"
        if deletable
        else "Restore the library from a backup"
    )
    return LibraryError(
        f"The task library {str(path)!r} holds a damaged row: {which} cannot be read ({task}): expected the rows "
        f"lfd writes, received {type(exc).__name__}: {str(exc)[:300]}. {fix}, or move the library away to start "
        "a new one."
    )


@contextmanager
def decoding(path: Path, task: str, name: Any = None, version: Any = None) -> Iterator[None]:
    """Turn every damage of a row into :func:`damaged` (and SQLite's errors into LibraryError)."""
    try:
        yield
    except LibraryError:
        raise
    except (*_DAMAGE, sqlite3.DatabaseError) as exc:
        raise damaged(path, task, exc, name, version) from exc


def _json(text: Any, kind: type) -> Any:
    if not isinstance(text, str):
        raise TypeError(f"expected JSON text, received {type(text).__name__}")
    value = json.loads(text)
    if not isinstance(value, kind):
        raise TypeError(f"expected a JSON {kind.__name__}, received {type(value).__name__}")
    return value


def decode_task(
    name: str,
    row: Sequence[Any],
    objects: Sequence[Sequence[Any]],
    arms: Sequence[Sequence[Any]],
) -> Task:
    """The :class:`Task` from its ``tasks`` row ``(id, version, actions, provenance, labels, action_points)``."""
    _tid, stored_version, actions, provenance, labels, points = row
    if type(stored_version) is not int or not 1 <= stored_version <= schema.MAX_VERSION:
        raise ValueError(f"the version is {stored_version!r}, not an integer in [1, {schema.MAX_VERSION}]")

    def array(blob: Any) -> np.ndarray:
        values = schema.array(blob)
        if values.dtype.kind != "f" or not np.isfinite(values).all():
            raise ValueError(f"an array of {values.dtype} {values.shape} is not all finite floats")
        return values

    arm_models = {}
    for arm, pri, mu, cov, t, pose, pcov in arms:
        arm_models[str(arm)] = ArmModel(
            MixtureModel(array(pri), array(mu), array(cov)), LearnedTrajectory(array(t), array(pose), array(pcov))
        )
    task = Task(
        name=name,
        objects=tuple(ObjectObservation(_label(label), array(p), array(s)) for label, p, s in objects),
        arms=arm_models,
        actions=tuple(Action(str(k), str(a), str(o), int(s), int(e)) for k, a, o, s, e in _json(actions, list)),
        provenance=_json(provenance, dict),
        version=stored_version,
        labels=_json(labels, dict),
        action_points=schema.action_points_from_json(points),
    )
    check_references(task)
    return task


#: the longest object label lfd reads back (the segmenter writes ``<arm>_pick_<k>``, a few characters)
MAX_LABEL = 200


def _label(value: Any) -> str:
    """A stored object label: non-empty printable text (``\\n`` separates labels in the shapes table)."""
    if not isinstance(value, str) or not value or not value.isprintable() or len(value) > MAX_LABEL:
        raise ValueError(
            f"the object label {value!r:.80} is not a label lfd writes (printable text of 1 to {MAX_LABEL} "
            "characters, e.g. 'left_pick_1')"
        )
    return value


def check_references(task: Task) -> None:
    """Every object label, arm and action the task refers to is one of its own (a hand-edited row may break this).

    Raises ``ValueError`` naming the label (turned into a damaged-row :class:`LibraryError` by :func:`decoding`).
    """
    labels = [o.name for o in task.objects]
    repeated = sorted({x for x in labels if labels.count(x) > 1})
    if repeated:
        raise ValueError(f"the object labels {labels} repeat {repeated}: expected each label once")
    known = set(labels)
    refs = [(f"its {a.kind} action of arm {a.arm!r}", a.object_id) for a in task.actions]
    refs += [
        (f"an action point of arm {arm!r}", x)
        for arm, pts in task.action_points.items()
        for p in pts
        for x in (p.pick, p.place)
    ]
    refs += [("its labels (label -> perceived object)", x) for x in task.labels]
    for what, label in refs:
        if label not in known:
            raise ValueError(
                f"{what} names the object label {label!r:.80}, which is not one of its stored object labels "
                f"{sorted(known)}"
            )
    arms = sorted({a.arm for a in task.actions} - set(task.arms))
    if arms:
        raise ValueError(f"its actions name the arms {arms}, which have no stored model (arms {list(task.arms)})")


def decode_candidates(rows: Sequence[Sequence[Any]]) -> list[Candidate]:
    """Candidates from ``(name, version, task_id, perceived, labels, x, y, z, sx, sy, sz)`` rows."""
    if not rows:
        return []
    nums = np.array([r[5:] for r in rows], dtype=float)  # one array; the objects hold views of it
    if nums.shape[1:] != (6,) or not np.isfinite(nums).all():
        raise ValueError("the shapes table holds a non-number or a non-finite centre or size")
    grouped: dict[int, tuple[str, int, list]] = {}
    for i, (name, version, tid, perceived, labels, *_) in enumerate(rows):
        if not isinstance(labels, str) or not isinstance(perceived, str):
            raise TypeError(f"task {name!r} version {version}: a shape's labels or perceived name is not text")
        grouped.setdefault(tid, (name, version, []))[2].append(
            StoredObject(tuple(labels.split("\n")), perceived, nums[i, :3], nums[i, 3:])
        )
    return [Candidate(name, version, tuple(objs)) for name, version, objs in grouped.values()]


def decode_summary(row: Sequence[Any], active: bool) -> TaskSummary:
    name, version, created, n_objects, n_actions, arms = row
    if type(version) is not int or not 1 <= version <= schema.MAX_VERSION:
        raise ValueError(f"the version is {version!r}, not an integer in [1, {schema.MAX_VERSION}]")
    arm_names = tuple(map(str, _json(arms, list)))
    return TaskSummary(str(name), int(version), str(created), int(n_objects), int(n_actions), arm_names, active)


def next_version(cur: sqlite3.Cursor, path: Path, name: str, activate: bool) -> int:
    """Take the next version number of ``name`` (inside the caller's write transaction) and set its active marker.

    ``activate=False`` pins what matching used so far (the active version, or the newest),
    so that the new version does not replace it.
    """
    (newest,) = cur.execute("SELECT MAX(version) FROM tasks WHERE name = ?", (name,)).fetchone()
    row = cur.execute("SELECT last_version, active_version FROM names WHERE name = ?", (name,)).fetchone()
    last, active = row if row is not None else (None, None)
    counters = [v for v in (newest, last) if v is not None]
    if not all(type(v) is int and 0 <= v < schema.MAX_VERSION for v in counters):
        raise LibraryError(
            f"Cannot store task {name!r}: the task library {str(path)!r} holds the version counters {counters} "
            f"for it: expected integers below {schema.MAX_VERSION}, received values lfd never writes (the file "
            "was edited by hand). Restore it from a backup or use another library."
        )
    version = max(counters, default=0) + 1
    if (
        active is not None
        and not cur.execute("SELECT 1 FROM tasks WHERE name = ? AND version = ?", (name, active)).fetchone()
    ):
        active = None  # a marker of a deleted version: the newest is what matching used
    if activate:
        active = version
    elif active is None:
        active = newest
    cur.execute(
        "INSERT INTO names (name, last_version, active_version) VALUES (?, ?, ?) ON CONFLICT (name) "
        "DO UPDATE SET last_version = excluded.last_version, active_version = excluded.active_version",
        (name, version, active),
    )
    return version


def insert_task(cur: sqlite3.Cursor, task: Task, version: int, created: str, actions: str, prov: str) -> None:
    """The rows of ``task`` as ``version`` (inside the caller's transaction)."""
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
            prov,
            json.dumps(task.labels),
            schema.action_points_json(task.action_points),
        ),
    )
    tid = cur.lastrowid
    cur.executemany(
        "INSERT INTO objects VALUES (?, ?, ?, ?, ?)",
        [(tid, i, o.name, schema.npy(o.pose), schema.npy(o.size)) for i, o in enumerate(task.objects)],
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
            (tid, i, arm, *map(schema.npy, (m.model.priors, m.model.means, m.model.covariances)))
            + tuple(map(schema.npy, (m.trajectory.t, m.trajectory.pose, m.trajectory.covariance)))
            for i, (arm, m) in enumerate(task.arms.items())
        ],
    )
    insert_frames(cur, tid, task.arms)  # positions as in ``arms``


def version_arg(version: object, path: Path) -> int | None:
    """A version as given by a caller (``library.version``): None or an int in [1, MAX_VERSION]."""
    if version is None:
        return None
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= schema.MAX_VERSION:
        raise LibraryError(
            f"A task version must be a whole number in [1, {schema.MAX_VERSION}]: expected e.g. library.version=2, "
            f"received {version!r:.60} (task library {str(path)!r}). List the versions with stage=library "
            "library.action=list."
        )
    return version
