"""The Task Robot Library (lfd/io/library.py) on real SQLite files: round trip, versions, errors, concurrency,
matching a scene against it (lfd.online.matching.match)."""

from __future__ import annotations

import multiprocessing
import sqlite3
from pathlib import Path

import numpy as np
import pytest

import lfd
from lfd.errors import LibraryError, NoMatchError
from lfd.io.library import SCHEMA_VERSION, TaskLibrary
from lfd.online.matching import match

HERE = Path(__file__).resolve().parent


def action_points_json(task):
    return {arm: [p.to_json() for p in points] for arm, points in task.action_points.items()}


def assert_same_task(a, b):
    assert (a.name, a.actions, a.provenance) == (b.name, b.actions, b.provenance)
    # what the segmenter found (provenance["labels"] / ["action_points"] before they had fields of their own)
    assert a.labels == b.labels and action_points_json(a) == action_points_json(b)
    assert [o.name for o in a.objects] == [o.name for o in b.objects]
    for x, y in zip(a.objects, b.objects):
        np.testing.assert_array_equal(x.pose, y.pose)
        np.testing.assert_array_equal(x.size, y.size)
    assert list(a.arms) == list(b.arms)
    for arm in a.arms:
        ma, mb = a.arms[arm], b.arms[arm]
        for field in ("priors", "means", "covariances"):
            np.testing.assert_array_equal(getattr(ma.model, field), getattr(mb.model, field))
        for field in ("t", "pose", "covariance"):
            np.testing.assert_array_equal(getattr(ma.trajectory, field), getattr(mb.trajectory, field))


def test_round_trip_is_exact(tmp_path, assembly):
    with lfd.TaskLibrary(tmp_path / "lib.sqlite") as lib:
        version = lib.add(assembly)
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:  # a fresh connection reads it back
        back = lib.get(assembly.name)
    assert version == back.version == 1
    assert_same_task(assembly, back)
    assert back.arms["left"].trajectory.pose.dtype == np.float64


def test_relearning_adds_versions_and_keeps_the_old_ones(tmp_path, synth, assembly):
    other = synth.task(seed=1)
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        assert lib.add(assembly) == 1
        assert lib.add(other) == 2
        assert lib.versions("assembly") == [1, 2]
        assert lib.get("assembly").version == 2
        assert_same_task(lib.get("assembly", 1), assembly)
        assert_same_task(lib.get("assembly", 2), other)
        rows = lib.list()
        assert [(r.name, r.version, r.n_objects, r.n_actions, r.arms) for r in rows] == [
            ("assembly", 1, 4, 10, ("left", "right")),
            ("assembly", 2, 4, 10, ("left", "right")),
        ]
        assert lib.delete("assembly", 2) == 1
        assert lib.versions("assembly") == [1] and lib.get("assembly").version == 1
        assert lib.delete("assembly") == 1 and len(lib) == 0


def test_unknown_task_and_version(tmp_path, assembly):
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        lib.add(assembly)
        with pytest.raises(
            LibraryError,
            match=r"Cannot get task 'asembly': expected one of the stored tasks "
            r"\['assembly'\].*Did you mean 'assembly'\?",
        ):
            lib.get("asembly")
        with pytest.raises(
            LibraryError,
            match=r"Cannot get task 'assembly' version 7: expected one of its "
            r"versions \[1\] in '.*lib\.sqlite', received 7",
        ):
            lib.get("assembly", 7)
        with pytest.raises(LibraryError, match=r"Cannot delete task 'nothing'"):
            lib.delete("nothing")


def test_a_newer_schema_is_refused(tmp_path):
    path = tmp_path / "lib.sqlite"
    TaskLibrary(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    with pytest.raises(
        LibraryError,
        match=rf"written by a newer lfd: expected schema version <= {SCHEMA_VERSION}, "
        rf"received schema version {SCHEMA_VERSION + 1}. Upgrade lfd",
    ):
        TaskLibrary(path)


def test_a_corrupt_file_is_refused(tmp_path):
    path = tmp_path / "lib.sqlite"
    path.write_bytes(b"this is not a database, " * 100)
    with pytest.raises(
        LibraryError,
        match=r"Cannot open the task library .*: expected an lfd task library "
        r"\(SQLite\), received a file SQLite cannot read",
    ):
        TaskLibrary(path)


def test_another_sqlite_file_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE people (name TEXT)")
    with pytest.raises(
        LibraryError,
        match=r"is an SQLite file but not an lfd task library: expected a 'meta' "
        r"table, received tables \['people'\]",
    ):
        TaskLibrary(path)


def test_provenance_must_be_json(tmp_path, assembly):
    import dataclasses

    task = dataclasses.replace(assembly, provenance={"when": object()})
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        with pytest.raises(
            LibraryError,
            match=r"cannot be stored: expected a JSON-serialisable provenance, "
            r"received a value of type .*object",
        ):
            lib.add(task)
        assert len(lib) == 0  # nothing half-written


def test_concurrent_writer_processes_lose_nothing(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))
    import _library_worker

    path = str(tmp_path / "shared.sqlite")
    workers, n = 4, 5
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(workers) as pool:
        results = pool.starmap(_library_worker.add_tasks, [(path, w, n) for w in range(workers)])
    with TaskLibrary(path) as lib:
        for w in range(workers):
            assert lib.versions(f"worker-{w}") == list(range(1, n + 1))
        assert lib.versions("shared") == list(range(1, workers * n + 1))
        returned = sorted(v for res in results for name, v in res if name == "shared")
        assert returned == list(range(1, workers * n + 1))  # every writer got a distinct version
        stored = sorted(
            (t.provenance["worker"], t.provenance["i"]) for t in (lib.get("shared", v) for v in lib.versions("shared"))
        )
        assert stored == sorted((w, i) for w in range(workers) for i in range(n))


def test_match_returns_the_stored_task(tmp_path, synth, assembly):
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        lib.add(synth.simple_task("tower", [synth.box("A", (0.2, 0.2)), synth.box("C", (0.4, 0.2))]))
        lib.add(assembly)
        result = match(lib, synth.scene(0.02, seed=3))
        assert (result.task, result.version) == ("assembly", 1)
        assert 0.0 < result.score < 1.0
        assert_same_task(result.loaded, assembly)
        assert result.assignment == {"left_pick_1": "A", "left_place_1": "C", "right_pick_1": "B", "right_place_1": "C"}
        # Boxes 30 cm off match since issue 25 (position is a score); an explicit position gate still refuses.
        assert match(lib, synth.scene(0.3, seed=3)).score < result.score
        with pytest.raises(NoMatchError, match=r"Nearest candidates: 'assembly' v1"):
            match(lib, synth.scene(0.3, seed=3), position_tolerance_m=0.1)


def test_matching_sees_tasks_added_by_another_connection(tmp_path, synth, assembly):
    path = tmp_path / "lib.sqlite"
    with TaskLibrary(path) as reader, TaskLibrary(path) as writer:
        writer.add(synth.simple_task("tower", [synth.box("A"), synth.box("C")]))
        assert match(reader, synth.scene(0.0)).task == "tower"  # the summary is now cached
        writer.add(assembly)  # explains the whole scene: must win once the reader notices the change
        assert match(reader, synth.scene(0.0)).task == "assembly"
        reader.delete("assembly")
        assert match(reader, synth.scene(0.0)).task == "tower"
