"""Library files lfd did not write, odd paths, damaged schemas and rows (lfd/io/library_open.py, library_schema.py,
library_rows.py): each a clear LibraryError, and a file lfd did not create is left byte for byte untouched, with
not even a ``-wal`` or ``-shm`` file beside it."""

from __future__ import annotations

import hashlib
import os
import sqlite3
from pathlib import Path

import pytest

from lfd.errors import LibraryError
from lfd.io.library import SCHEMA_VERSION, TaskLibrary
from lfd.online.matching import match


def fingerprint(folder: Path) -> dict[str, str]:
    """Every file in ``folder`` and its SHA-256."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir()) if p.is_file()}


def sqlite_file(path: Path, *statements: str, wal: bool = False) -> Path:
    conn = sqlite3.connect(path, isolation_level=None)
    if wal:
        conn.execute("PRAGMA journal_mode = WAL")
    for statement in statements:
        conn.execute(statement)
    conn.close()
    return path


FOREIGN = {
    "another application's tables": (
        ["CREATE TABLE people (name TEXT)", "INSERT INTO people VALUES ('ada')"],
        r"is an SQLite file but not an lfd task library: expected a 'meta' table, received tables \['people'\]",
    ),
    "a meta table of its own": (
        ["CREATE TABLE meta (k TEXT, v TEXT)", "INSERT INTO meta VALUES ('schema_version', '2')"],
        r"not an lfd task library: expected lfd's 'meta' table \(key, value\), received a 'meta' table that differs",
    ),
    "a key/value meta without lfd's rows": (
        ["CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)", "INSERT INTO meta VALUES ('owner', 'me')"],
        r"not an lfd task library: expected a schema_version in its 'meta' table, received none",
    ),
    "a schema_version but created by someone else": (
        [
            "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)",
            "INSERT INTO meta VALUES ('schema_version', '2'), ('created_by', 'my app 1.0')",
        ],
        r"not an lfd task library: expected meta\.created_by = 'lfd <version>', received 'my app 1\.0'",
    ),
    "no tables but a header": (
        ["PRAGMA user_version = 7"],
        r"not an lfd task library: expected lfd's tables, received an SQLite database without any table",
    ),
}


@pytest.mark.parametrize("wal", [False, True], ids=["rollback", "wal"])
@pytest.mark.parametrize("kind", list(FOREIGN))
def test_a_foreign_sqlite_file_is_refused_and_left_untouched(tmp_path, kind, wal):
    statements, pattern = FOREIGN[kind]
    path = sqlite_file(tmp_path / "their.sqlite", *statements, wal=wal)
    before = fingerprint(tmp_path)
    for read_only in (None, True, False):
        with pytest.raises(LibraryError, match=pattern + r".*lfd left it unchanged"):
            TaskLibrary(path, read_only=read_only)
    assert fingerprint(tmp_path) == before  # the same bytes, and no -wal/-shm/-journal beside it


@pytest.mark.parametrize(
    "content", [b"this is not a database, " * 100, b"SQLite format 3\x00" + bytes(84), b"\x00" * 4096]
)
def test_a_file_that_is_not_sqlite_is_refused_and_left_untouched(tmp_path, content):
    path = tmp_path / "notes.sqlite"
    path.write_bytes(content)
    with pytest.raises(LibraryError, match=r"Cannot open the task library .*: expected an lfd task library \(SQLite\)"):
        TaskLibrary(path)
    assert path.read_bytes() == content and [p.name for p in tmp_path.iterdir()] == ["notes.sqlite"]


def test_paths_that_are_not_files(tmp_path):
    (tmp_path / "folder").mkdir()
    with pytest.raises(
        LibraryError, match=r"'.*folder': expected an SQLite file, received a directory.*/library\.sqlite"
    ):
        TaskLibrary(tmp_path / "folder")
    os.mkfifo(tmp_path / "pipe")
    with pytest.raises(LibraryError, match=r"'.*pipe': expected an SQLite file, received a FIFO \(named pipe\)"):
        TaskLibrary(tmp_path / "pipe")  # must not block
    os.symlink(tmp_path / "loop-b", tmp_path / "loop-a")
    os.symlink(tmp_path / "loop-a", tmp_path / "loop-b")
    with pytest.raises(
        LibraryError, match=r"'.*loop-a': expected a path to an SQLite file, received a path that cannot be "
    ):
        TaskLibrary(tmp_path / "loop-a")
    (tmp_path / "a-file").write_text("x")
    with pytest.raises(LibraryError, match=r"'.*a-file/lib\.sqlite'.*cannot be resolved \(Not a directory\)"):
        TaskLibrary(tmp_path / "a-file" / "lib.sqlite")
    with pytest.raises(LibraryError, match=r"expected an SQLite file, received a device or other special file"):
        TaskLibrary("/dev/null")


def lfd_library(path: Path, synth, versions: int = 1) -> Path:
    with TaskLibrary(path) as lib:
        for seed in range(versions):
            lib.add(synth.task(seed=seed))
    return path


@pytest.mark.parametrize(
    ("value", "pattern"),
    [
        ("abc", rf"its schema_version: expected an integer in \[1, {SCHEMA_VERSION}\], received 'abc'"),
        ("-1", r"received '-1'"),
        ("0", r"received '0'"),
        ("2.0", r"received '2\.0'"),
        ("", r"received ''"),
        ("99999999999999999999999", r"received '99999999999999999999999'"),
        (b"\x02", r"received b'\\x02'"),
        (-5, r"received '-5'"),  # TEXT affinity
    ],
)
def test_odd_schema_versions_are_refused_without_a_change(tmp_path, synth, value, pattern):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (value,))
    conn.close()
    before = fingerprint(tmp_path)
    with pytest.raises(LibraryError, match=r"is damaged or was edited by hand: .*" + pattern + r".*left it unchanged"):
        TaskLibrary(path)
    assert fingerprint(tmp_path) == before


def test_huge_but_numeric_schema_versions_are_newer(tmp_path, synth):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE meta SET value = '999999999' WHERE key = 'schema_version'")
    conn.close()
    with pytest.raises(
        LibraryError, match=rf"newer lfd: expected schema version <= {SCHEMA_VERSION}, received schema "
    ):
        TaskLibrary(path, read_only=True)


@pytest.mark.parametrize(
    ("statement", "pattern"),
    [
        ("DROP TABLE arms", r"tables are missing: expected the tables \[.*\], received none named \['arms'\]"),
        ("DROP TABLE names", r"received none named \['names'\]"),
        ("DROP TABLE tasks", r"received none named \['tasks'\]"),
        ("ALTER TABLE tasks DROP COLUMN labels", r"the table 'tasks' lacks columns"),
        ("ALTER TABLE names RENAME COLUMN active_version TO chosen", r"the table 'names' lacks columns"),
    ],
)
def test_missing_tables_and_columns(tmp_path, synth, statement, pattern):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute(statement)
    conn.close()
    before = fingerprint(tmp_path)
    with pytest.raises(LibraryError, match=r"is damaged or was edited by hand: .*" + pattern):
        TaskLibrary(path)
    assert fingerprint(tmp_path) == before


TAMPERED = {
    "actions not JSON": ("UPDATE tasks SET actions = '[[1,'", "get", r"JSONDecodeError"),
    "actions of the wrong shape": ("UPDATE tasks SET actions = '[[1, 2]]'", "get", r"ValueError"),
    "provenance a list": ("UPDATE tasks SET provenance = '[]'", "get", r"expected a JSON dict, received list"),
    "labels a number": ("UPDATE tasks SET labels = '5'", "get", r"expected a JSON dict, received int"),
    "action points nonsense": (
        "UPDATE tasks SET action_points = '{\"left\": [1]}'",
        "get",
        r"(TypeError|AttributeError)",
    ),
    "an array that is not npy": ("UPDATE arms SET means = x'00010203'", "get", r"is not a readable \.npy array"),
    "an array of text": ("UPDATE arms SET t = 'text'", "get", r"is not \.npy bytes"),
    "a pose of the wrong shape": ("UPDATE objects SET pose = size", "get", r"wrong shape"),
    "a version that is text": ("UPDATE tasks SET version = 'v2'", "get-1", r"Cannot get task 'assembly' version 1"),
    "a shape that is text": ("UPDATE shapes SET x = 'left'", "match", r"could not convert string to float: 'left'"),
    "shape labels as bytes": ("UPDATE shapes SET labels = x'0a'", "match", r"labels or perceived name is not text"),
    "counts that are text": ("UPDATE tasks SET n_objects = 'many'", "list", r"ValueError"),
    "arms not JSON": ("UPDATE tasks SET arms = '{'", "list", r"JSONDecodeError"),
}


@pytest.mark.parametrize("kind", list(TAMPERED))
def test_tampered_rows_give_a_clear_error(tmp_path, synth, kind):
    statement, action, pattern = TAMPERED[kind]
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute(statement)
    conn.close()
    with TaskLibrary(path) as lib, pytest.raises(LibraryError, match=pattern) as info:
        if action == "get":
            lib.get("assembly")
        elif action == "get-1":
            lib.get("assembly", 1)
        elif action == "match":
            match(lib, synth.scene(0.0))
        else:
            lib.list()
    if action != "get-1":
        assert "holds a damaged row" in str(info.value) and str(path) in str(info.value)


def test_huge_versions(tmp_path, synth, assembly):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with TaskLibrary(path) as lib:
        for bad in (10**30, -1, 0, True, "2", 2.5):
            with pytest.raises(
                LibraryError, match=r"A task version must be a whole number in \[1, 4611686018427387904\]"
            ):
                lib.get("assembly", bad)
        with pytest.raises(LibraryError, match=r"A task version must be a whole number"):
            lib.delete("assembly", 10**30)
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE names SET last_version = 9223372036854775807")
    conn.close()
    with TaskLibrary(path) as lib:
        with pytest.raises(LibraryError, match=r"holds the version counters \[1, 9223372036854775807\] for it"):
            lib.add(assembly)
        assert lib.versions("assembly") == [1]  # nothing half-written


def test_read_only_opening_reads_and_refuses_every_write(tmp_path, synth, assembly):
    path = lfd_library(tmp_path / "lib.sqlite", synth, versions=2)
    before = fingerprint(tmp_path)
    with TaskLibrary(path, read_only=True) as lib:
        assert lib.read_only
        assert [(r.version, r.active) for r in lib.list()] == [(1, False), (2, True)]
        assert lib.get("assembly").version == 2 and match(lib, synth.scene(0.0)).version == 2
        for write in (lambda: lib.add(assembly), lambda: lib.delete("assembly"), lambda: lib.activate("assembly", 1)):
            with pytest.raises(
                LibraryError,
                match=r"Cannot (store|delete|activate) task 'assembly'.*: the task library '.*lib\.sqlite' is open "
                r"read-only \(opened with read_only=True\).*make the file and its folder writable",
            ):
                write()
        assert lib.versions("assembly") == [1, 2]
    after = fingerprint(tmp_path)
    assert after["lib.sqlite"] == before["lib.sqlite"]
    with pytest.raises(
        LibraryError, match=r"No task library at '.*nothing\.sqlite'.*read-only opening creates nothing"
    ):
        TaskLibrary(tmp_path / "nothing.sqlite", read_only=True)
    assert not (tmp_path / "nothing.sqlite").exists()


def test_sqlite_errors_during_use_are_library_errors(tmp_path, synth, assembly):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with TaskLibrary(path, timeout_s=0.1) as lib, sqlite3.connect(path, isolation_level=None) as other:
        other.execute("BEGIN IMMEDIATE")  # another writer holds the lock
        with pytest.raises(
            LibraryError, match=r"cannot store task 'assembly'.*database is locked.*Another process held"
        ):
            lib.add(assembly)
        other.execute("ROLLBACK")
        assert lib.add(assembly) == 2


def test_reading_a_library_leaves_its_bytes_as_they_are(tmp_path, synth):
    """Opening for writing and only reading writes nothing: not even a header whose page count is off."""
    path = lfd_library(tmp_path / "lib.sqlite", synth, versions=2)
    data = bytearray(path.read_bytes())
    data[28:32] = bytes(4)  # "in-header database size" 0: SQLite rewrites it on any write transaction
    path.write_bytes(bytes(data))
    for read_only in (None, False):
        with TaskLibrary(path, read_only=read_only) as lib:
            assert [r.version for r in lib.list()] == [1, 2] and lib.get("assembly").version == 2
            match(lib, synth.scene(0.0))
        assert path.read_bytes() == bytes(data)


def test_a_rollback_journal_library_moves_to_wal_at_its_first_write(tmp_path, synth, assembly):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    sqlite3.connect(path).execute("PRAGMA journal_mode = DELETE").fetchone()  # e.g. copied by a tool that did this
    before = path.read_bytes()
    with TaskLibrary(path) as lib:
        lib.list()
        assert path.read_bytes() == before
        lib.add(assembly)
    assert path.read_bytes()[18:20] == b"\x02\x02"  # WAL


@pytest.mark.parametrize(
    ("statement", "pattern"),
    [
        (
            "UPDATE tasks SET version = 1.5 WHERE version = 1",
            r"task 'assembly' version 1\.5 cannot be read \(listing\)",
        ),
        (
            "UPDATE tasks SET version = 9223372036854775807 WHERE version = 2",
            r"task 'assembly' version 9223372036854775807 cannot be read.*Restore the library from a backup",
        ),
        (
            "UPDATE tasks SET name = CAST(x'ff' AS TEXT)",
            r"a task row cannot be read \(listing\).*Could not decode to UTF-8 column 'name'",
        ),
    ],
)
def test_versions_and_names_lfd_never_writes(tmp_path, synth, statement, pattern):
    path = lfd_library(tmp_path / "lib.sqlite", synth, versions=2)
    with sqlite3.connect(path) as conn:
        conn.execute(statement)
    conn.close()
    with (
        TaskLibrary(path) as lib,
        pytest.raises(LibraryError, match=r"'.*lib\.sqlite' holds a damaged row: " + pattern),
    ):
        lib.list()


def test_an_empty_file_is_refused_and_a_new_library_appears_complete(tmp_path, assembly):
    (tmp_path / "touched.sqlite").touch()
    with pytest.raises(LibraryError, match=r"'.*touched\.sqlite': expected an lfd task library or no file at all, "):
        TaskLibrary(tmp_path / "touched.sqlite")
    assert (tmp_path / "touched.sqlite").read_bytes() == b""
    with TaskLibrary(tmp_path / "new" / "lib.sqlite") as lib:
        assert lib.list() == [] and len(lib) == 0 and lib.candidates() == []
        lib.add(assembly)
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["lib.sqlite"]  # no temp file left


@pytest.mark.parametrize(
    ("statement", "pattern"),
    [
        ("UPDATE objects SET size = ?", r"object.*is not all finite floats|not all finite floats"),
        ("UPDATE arms SET means = ?", r"not all finite floats"),
    ],
)
def test_non_finite_arrays_are_damaged_rows(tmp_path, synth, statement, pattern):
    import numpy as np

    from lfd.io.library_schema import npy

    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute(statement, (npy(np.full((3,) if "size" in statement else (1, 8), np.nan)),))
    conn.close()
    with (
        TaskLibrary(path) as lib,
        pytest.raises(LibraryError, match=r"holds a damaged row: task 'assembly'.*" + pattern),
    ):
        lib.get("assembly")


def test_a_name_that_is_not_text_does_not_break_the_missing_task_message(tmp_path, synth):
    path = lfd_library(tmp_path / "lib.sqlite", synth)
    with sqlite3.connect(path) as conn:
        conn.execute(
            "INSERT INTO tasks SELECT NULL, x'00ff', 1, created, lfd_version, n_objects, n_actions, arms, "
            "actions, provenance, labels, action_points FROM tasks"
        )
    conn.close()
    with TaskLibrary(path) as lib, pytest.raises(LibraryError, match=r"Cannot get task 'tower': expected one of the"):
        lib.get("tower")
