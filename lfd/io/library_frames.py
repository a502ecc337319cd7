"""The task library's ``arm_frames`` table (schema 4): a task-parameterised arm model's frames.

A :class:`~lfd.maths.tp.FramedMixture` (``gmm=tpgmm``) is stored as its plain ``world`` mixture in
``arms`` (so that an older lfd, or a reader that ignores frames, sees the GMM it always saw) and, in one
``arm_frames`` row keyed by ``(task_id, position)`` of that arm, its frames: ``frame_names`` as a JSON list,
``frame_means`` (K, F, 8), ``frame_covariances`` (K, F, 8, 8) and ``reference_frames`` (F, 7) as ``.npy``
bytes (no pickle). A task of a plain backend has no row; a library of schema 3 or older has no table, and
its tasks are read as plain mixtures.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd.io import library_schema as schema
from lfd.maths.tp import FramedMixture
from lfd.types import ArmModel, Task

__all__ = ["insert_frames", "read_frames", "with_frames"]

FIRST_VERSION = 4  # the schema version that has the table (its DDL: :data:`lfd.io.library_schema.FRAMES_DDL`)


def insert_frames(cur: sqlite3.Cursor, task_id: int | None, arms: Mapping[str, ArmModel]) -> None:
    """An ``arm_frames`` row for every arm whose model is a FramedMixture (inside the caller's transaction)."""
    cur.executemany(
        "INSERT INTO arm_frames VALUES (?, ?, ?, ?, ?, ?)",
        [
            (task_id, i, json.dumps(list(m.model.frame_names)))
            + tuple(map(schema.npy, (m.model.frame_means, m.model.frame_covariances, m.model.reference_frames)))
            for i, m in enumerate(arms.values())
            if isinstance(m.model, FramedMixture)
        ],
    )


def read_frames(cur: sqlite3.Cursor, task_id: int, version: int) -> list[tuple[Any, ...]]:
    """The rows ``(arm, position, frame_names, frame_means, frame_covariances, reference_frames)`` of a task.

    ``arm`` is None for a row whose position names no arm of the task (a damaged row). Empty for a
    library older than schema 4 (opened read-only, not migrated).
    """
    if version < FIRST_VERSION:
        return []
    return cur.execute(
        "SELECT a.arm, f.position, f.frame_names, f.frame_means, f.frame_covariances, f.reference_frames "
        "FROM arm_frames f LEFT JOIN arms a ON a.task_id = f.task_id AND a.position = f.position "
        "WHERE f.task_id = ? ORDER BY f.position",
        (task_id,),
    ).fetchall()


def _floats(blob: Any, what: str, shape: tuple[int, ...]) -> np.ndarray:
    values = schema.array(blob, f"the frames' {what}")
    if values.dtype.kind != "f" or values.shape != shape or not np.isfinite(values).all():
        raise ValueError(
            f"the frames' {what} is an array of {values.dtype} {values.shape}: expected finite floats of shape {shape}"
        )
    return values


def with_frames(task: Task, rows: Sequence[Sequence[Any]]) -> Task:
    """``task`` with each framed arm's model a FramedMixture; ``ValueError`` naming what is wrong in a row."""
    if not rows:
        return task
    arms = dict(task.arms)
    for arm, position, names, means, covs, reference in rows:
        if arm is None or str(arm) not in arms:
            raise ValueError(f"an arm_frames row has the arm position {position!r}, which is no arm of the task")
        plain = arms[str(arm)].model
        frame_names = json.loads(names) if isinstance(names, str) else None
        if not (isinstance(frame_names, list) and frame_names and all(isinstance(n, str) for n in frame_names)):
            raise ValueError(f"arm {arm!r}: the frame names {names!r:.80} are not a JSON list of names")
        k, f = plain.n_components, len(frame_names)
        if plain.means.shape[1:] != (8,):
            raise ValueError(f"arm {arm!r}: its mixture has means {plain.means.shape}, expected (K, 8) with frames")
        arms[str(arm)] = dataclasses.replace(
            arms[str(arm)],
            model=FramedMixture(
                plain.priors,
                plain.means,
                plain.covariances,
                frame_means=_floats(means, "means", (k, f, 8)),
                frame_covariances=_floats(covs, "covariances", (k, f, 8, 8)),
                frame_names=tuple(frame_names),
                reference_frames=_floats(reference, "reference frames", (f, 7)),
            ),
        )
    return dataclasses.replace(task, arms=arms)
