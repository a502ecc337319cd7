"""Library schemas: labels and action points are columns (2), names and active versions (3); older files migrate."""

from __future__ import annotations

import io
import json
import sqlite3

import numpy as np
import pytest

from lfd.errors import LibraryError
from lfd.io.library import TaskLibrary
from lfd.io.library_schema import SCHEMA_VERSION

# lfd 0.1's tables, as its library wrote them
_V1 = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE tasks (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL, version INTEGER NOT NULL,
    created TEXT NOT NULL, lfd_version TEXT NOT NULL, n_objects INTEGER NOT NULL, n_actions INTEGER NOT NULL,
    arms TEXT NOT NULL, actions TEXT NOT NULL, provenance TEXT NOT NULL, UNIQUE (name, version));
CREATE TABLE objects (task_id INTEGER NOT NULL, position INTEGER NOT NULL, label TEXT NOT NULL,
    pose BLOB NOT NULL, size BLOB NOT NULL, PRIMARY KEY (task_id, position));
CREATE TABLE shapes (task_id INTEGER NOT NULL, position INTEGER NOT NULL, perceived TEXT NOT NULL,
    labels TEXT NOT NULL, x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL, sx REAL NOT NULL, sy REAL NOT NULL,
    sz REAL NOT NULL, PRIMARY KEY (task_id, position));
CREATE TABLE arms (task_id INTEGER NOT NULL, position INTEGER NOT NULL, arm TEXT NOT NULL, priors BLOB NOT NULL,
    means BLOB NOT NULL, covariances BLOB NOT NULL, t BLOB NOT NULL, pose BLOB NOT NULL, covariance BLOB NOT NULL,
    PRIMARY KEY (task_id, arm));
"""
_POINT = {
    "grasp": 1,
    "release": 3,
    "pick": "left_pick_1",
    "place": "left_place_1",
    "per_recording": {"grasp": [1, 2], "release": [3, 3]},
    "grasp_offset": [0, 0, 0.03, 1, 0, 0, 0],
    "release_offset": [0, 0, 0.09, 1, 0, 0, 0],
    "placed_offset": [0, 0, 0.06, 0, 0, 0, 1],
    "relation": "on",
}


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(a, float), allow_pickle=False)
    return buf.getvalue()


def _schema_1_library(path) -> None:
    conn = sqlite3.connect(path)
    conn.executescript(_V1)
    conn.execute("INSERT INTO meta VALUES ('schema_version', '1'), ('created_by', 'lfd 0.1.0')")
    provenance = {
        "labels": {"left_pick_1": "A", "left_place_1": "C"},
        "action_points": {"left": [_POINT]},
        "recordings": ["r0", "r1"],
    }
    actions = [["grasp", "left", "left_pick_1", 1, 2], ["release", "left", "left_place_1", 3, 4]]
    conn.execute(
        "INSERT INTO tasks VALUES (1, 'assembly', 1, '2026-01-01', '0.1.0', 2, 2, ?, ?, ?)",
        (json.dumps(["left"]), json.dumps(actions), json.dumps(provenance)),
    )
    for i, (label, pos, size) in enumerate(
        [("left_pick_1", [0.6, 0.3, 0.78], [0.06] * 3), ("left_place_1", [0.75, 0.0, 0.78], [0.12, 0.12, 0.06])]
    ):
        conn.execute("INSERT INTO objects VALUES (1, ?, ?, ?, ?)", (i, label, _npy([*pos, 0, 0, 0, 1]), _npy(size)))
        conn.execute("INSERT INTO shapes VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?, ?)", (i, "AC"[i], label, *pos, *size))
    t = np.linspace(0, 1, 5)
    conn.execute(
        "INSERT INTO arms VALUES (1, 0, 'left', ?, ?, ?, ?, ?, ?)",
        (
            _npy(np.ones(1)),
            _npy(np.zeros((1, 8))),
            _npy(np.eye(8)[None]),
            _npy(t),
            _npy(np.tile([0, 0, 0, 0, 0, 0, 1.0], (5, 1))),
            _npy(np.tile(np.eye(7), (5, 1, 1))),
        ),
    )
    conn.commit()
    conn.close()


def test_schema_1_file_is_migrated_and_keeps_its_task(tmp_path):
    path = tmp_path / "old.sqlite"
    _schema_1_library(path)
    with TaskLibrary(path) as lib:
        task = lib.get("assembly")
    assert task.labels == {"left_pick_1": "A", "left_place_1": "C"}
    (point,) = task.action_points["left"]
    assert (point.grasp, point.release, point.relation) == (1, 3, "on")
    assert point.grasp_per_recording == (1, 2) and point.release_per_recording == (3, 3)
    np.testing.assert_array_equal(point.placed_offset, [0, 0, 0.06, 0, 0, 0, 1])
    assert task.provenance == {"recordings": ["r0", "r1"]}  # the typed fields moved out of it
    assert [a.kind for a in task.actions] == ["grasp", "release"]
    row = sqlite3.connect(path).execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    assert row == (str(SCHEMA_VERSION),)


def test_labels_and_action_points_round_trip(tmp_path):
    path = tmp_path / "old.sqlite"
    _schema_1_library(path)
    with TaskLibrary(path) as lib:
        task = lib.get("assembly")
        version = lib.add(task)
        again = lib.get("assembly", version)
    assert version == 2
    assert again.labels == task.labels
    assert again.action_points["left"][0].to_json() == task.action_points["left"][0].to_json()


def test_newer_schema_is_refused(tmp_path):
    path = tmp_path / "new.sqlite"
    with TaskLibrary(path):
        pass
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    conn.commit()
    conn.close()
    with pytest.raises(LibraryError, match=rf"written by a newer lfd: expected schema version <= {SCHEMA_VERSION}"):
        TaskLibrary(path)
