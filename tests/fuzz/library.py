"""Bad task library files (SQLite): tampered rows, odd schema versions, missing tables, damaged bytes, foreign files.

The base is a real library written by :class:`lfd.TaskLibrary` (three versions of two
tasks), copied byte for byte. Rows are tampered with through SQLite on an in-memory copy
(``Connection.deserialize``), so that the file stays a valid SQLite database whose
*content* is wrong; other generators damage the bytes (SQLite has no checksums: a
flipped bit can read as another value), write SQLite files lfd did not create, or give
paths that are not files.

The reader opens the file with ``lfd.TaskLibrary(path)`` and calls ``list()``, ``get()``
of every listed version and of every name's default version, ``versions()``,
``candidates()`` and ``len()``. Every file must be byte-for-byte unchanged afterwards,
also (above all) the foreign ones lfd refuses.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd.types import Candidate, Task
from tests.fuzz import BYTE_MUTATIONS, Input, Kind, mutate_bytes
from tests.fuzz.files import HUGE, npy_bytes, special_path

Generator = Callable[[np.random.Generator, Path], Input]
PAGE = 4096


@lru_cache(maxsize=1)
def base_library() -> bytes:
    """A library written by lfd: 'assembly' versions 1 and 2 and 'stack' version 1."""
    import tempfile

    from tests.online.synthetic_task import box, simple_task

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "library.sqlite"
        with lfd.TaskLibrary(path) as lib:
            lib.add(simple_task("assembly", [box("A", (0.6, 0.2)), box("C", (0.6, -0.1))]))
            lib.add(simple_task("assembly", [box("A", (0.5, 0.2)), box("C", (0.6, -0.1))]))
            lib.add(simple_task("stack", [box("B", (0.4, 0.0)), box("C", (0.6, 0.1))]))
        return path.read_bytes()


def _write(folder: Path, data: bytes, name: str = "library.sqlite", may_change: bool = False) -> Input:
    path = folder / name
    path.write_bytes(data)
    return Input(path, [path], [name], may_change=may_change)


# ------------------------------------------------------------------------------ SQL-level tampering
class _Memory(sqlite3.Connection):
    wal = False


def _in_memory(data: bytes) -> _Memory:
    """The database in ``data`` as an in-memory connection (WAL files are marked as rollback ones for that)."""
    buf = bytearray(data)
    wal = buf[18:20] == b"\x02\x02"
    buf[18:20] = b"\x01\x01"
    conn = sqlite3.connect(":memory:", isolation_level=None, factory=_Memory)
    conn.deserialize(bytes(buf))
    conn.wal = wal
    return conn


def _serialized(conn: _Memory) -> bytes:
    out = bytearray(conn.serialize())
    if conn.wal:
        out[18:20] = b"\x02\x02"
    conn.close()
    return bytes(out)


def _tables(conn: sqlite3.Connection) -> list[str]:
    rows = conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")
    return sorted(r[0] for r in rows)


def _columns(conn: sqlite3.Connection, table: str) -> list[tuple[str, str]]:
    return [(r[1], r[2].upper()) for r in conn.execute(f"PRAGMA table_info({table})")]


def odd_value(rng: np.random.Generator, column_type: str) -> Any:
    """A value a reader must not trust: of another type, broken JSON, foreign or forged .npy bytes, extremes."""
    text = [
        "",
        "x",
        "{",
        "[",
        "null",
        "[]",
        "{}",
        "1",
        "-1",
        "[1, 2]",
        '{"a": 1}',
        "[[1, 2, 3, 4]]",
        "NaN",
        "\x00",
        '[["grasp", "left", "A", 5]]',
        '[["grasp", "left", "A", "5", 6]]',
        '{"left": [{"x": 1}]}',
        '{"left": "A"}',
        '{"left_pick_1": 5}',
        "[" * 5000 + "]" * 5000,
        "\ud800".encode("utf-8", "surrogatepass"),
    ]
    blobs = [
        b"",
        b"\x00" * 16,
        b"\x93NUMPY",
        npy_bytes(np.zeros(3))[:30],
        npy_bytes(np.zeros((2, 2))),
        npy_bytes(np.array([np.nan, np.inf, 1e308])),
        npy_bytes(np.zeros((3, 3), dtype=object), allow_pickle=True),
        npy_bytes(np.array(["a", "b"])),
        npy_bytes(np.zeros((0,))),
        npy_bytes(np.eye(8)[None] * np.nan),
        npy_bytes(np.zeros((1, 8), dtype=np.complex128)),
        npy_bytes(np.float64(1.0)),
    ]
    numbers: list[Any] = [0, -1, 2**63 - 1, -(2**63), 1.5, float(rng.choice(HUGE)), "3", "abc", None]
    pools = {"TEXT": text + numbers[:3], "BLOB": blobs + ["x", 1], "REAL": numbers, "INTEGER": numbers}
    pool = pools.get(column_type, text + blobs + numbers)
    return pool[int(rng.integers(len(pool)))]


def _set_cell(rng: np.random.Generator, conn: sqlite3.Connection, table: str | None = None) -> None:
    """One cell of one row set to an odd value (NOT NULL and UNIQUE keep some out: then another one)."""
    tables = [t for t in _tables(conn) if conn.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]]
    table = table if table in tables else str(rng.choice(tables))
    column, kind = _columns(conn, table)[int(rng.integers(len(_columns(conn, table))))]
    rowids = [r[0] for r in conn.execute(f"SELECT rowid FROM {table}")]
    rowid = int(rng.choice(rowids))
    for _ in range(5):
        try:
            conn.execute(f'UPDATE {table} SET "{column}" = ? WHERE rowid = ?', (odd_value(rng, kind), rowid))
            return
        except sqlite3.IntegrityError:
            continue


def _rows(rng: np.random.Generator, folder: Path) -> Input:
    conn = _in_memory(base_library())
    for _ in range(int(rng.integers(1, 4))):
        _set_cell(rng, conn)
    return _write(folder, _serialized(conn))


def _rows_of(table: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        conn = _in_memory(base_library())
        _set_cell(rng, conn, table)
        return _write(folder, _serialized(conn))

    return gen


def _row_counts(rng: np.random.Generator, folder: Path) -> Input:
    """Rows missing or orphaned: a task without its arms, objects without a task, two shapes at one place."""
    conn = _in_memory(base_library())
    tables = _tables(conn)
    action = int(rng.integers(4))
    table = str(rng.choice([t for t in tables if t not in ("meta",)]))
    if action == 0:
        conn.execute(f"DELETE FROM {table} WHERE rowid IN (SELECT rowid FROM {table} LIMIT 1)")
    elif action == 1:
        conn.execute(f"DELETE FROM {table}")
    elif action == 2 and "task_id" in [c for c, _ in _columns(conn, table)]:
        conn.execute(f"UPDATE {table} SET task_id = 9999 WHERE rowid IN (SELECT rowid FROM {table} LIMIT 1)")
    else:
        try:  # a copy of a row under another version number
            cols = [f'"{c}"' for c, _ in _columns(conn, "tasks") if c != "id"]
            select = ", ".join("version + 7" if c == '"version"' else c for c in cols)
            conn.execute(f"INSERT INTO tasks ({', '.join(cols)}) SELECT {select} FROM tasks")
        except sqlite3.Error:
            conn.execute("DELETE FROM tasks WHERE rowid IN (SELECT rowid FROM tasks LIMIT 1)")
    return _write(folder, _serialized(conn))


SCHEMA_VERSIONS: list[Any] = [
    "0",
    "1",
    "2",
    "3",
    "4",
    "99",
    "-1",
    "abc",
    "",
    " 2",
    "2.0",
    "1e9",
    "99999999999999999999",
    "0x2",
    "\u0662",
    2,
    2.5,
    None,
    b"2",
]


def _schema_version(rng: np.random.Generator, folder: Path) -> Input:
    conn = _in_memory(base_library())
    value = SCHEMA_VERSIONS[int(rng.integers(len(SCHEMA_VERSIONS)))]
    action = int(rng.integers(3))
    try:
        if action == 0:
            conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (value,))
        elif action == 1:
            conn.execute("DELETE FROM meta WHERE key = 'schema_version'")
        else:
            conn.execute(
                "UPDATE meta SET key = ? WHERE key = 'schema_version'", (str(rng.choice(["Schema_Version", "x"])),)
            )
    except sqlite3.IntegrityError:  # NOT NULL: the row goes instead
        conn.execute("DELETE FROM meta WHERE key = 'schema_version'")
    return _write(folder, _serialized(conn))


def _tables_changed(rng: np.random.Generator, folder: Path) -> Input:
    """Tables missing, renamed, replaced by views or by tables of other columns; columns added or missing."""
    conn = _in_memory(base_library())
    table = str(rng.choice(_tables(conn)))
    action = int(rng.integers(6))
    if action == 0:
        conn.execute(f"DROP TABLE {table}")
    elif action == 1:
        conn.execute(f"ALTER TABLE {table} RENAME TO old_{table}")
    elif action == 2:  # a view that shows the same rows
        conn.execute(f"ALTER TABLE {table} RENAME TO real_{table}")
        conn.execute(f"CREATE VIEW {table} AS SELECT * FROM real_{table}")
    elif action == 3:
        conn.execute(f"DROP TABLE {table}")
        conn.execute(f"CREATE TABLE {table} (a TEXT, b BLOB)")
    elif action == 4:
        conn.execute(f"ALTER TABLE {table} ADD COLUMN extra TEXT DEFAULT 'x'")
    else:
        column = _columns(conn, table)[-1][0]
        try:
            conn.execute(f'ALTER TABLE {table} DROP COLUMN "{column}"')
        except sqlite3.Error:
            conn.execute(f"DROP TABLE {table}")
    return _write(folder, _serialized(conn))


# ------------------------------------------------------------------------------ bytes, pages, foreign files
def _lib_bytes(how: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        return _write(folder, mutate_bytes(rng, base_library(), how))

    return gen


def _pages(rng: np.random.Generator, folder: Path) -> Input:
    """Whole pages zeroed, swapped or cut off; the header's page count or size lying."""
    data = bytearray(base_library())
    n = len(data) // PAGE
    action = int(rng.integers(5))
    i, j = int(rng.integers(n)), int(rng.integers(n))
    if action == 0:
        data[i * PAGE : (i + 1) * PAGE] = bytes(PAGE)
    elif action == 1:
        a, b = data[i * PAGE : (i + 1) * PAGE], data[j * PAGE : (j + 1) * PAGE]
        data[i * PAGE : (i + 1) * PAGE], data[j * PAGE : (j + 1) * PAGE] = b, a
    elif action == 2:
        del data[int(rng.integers(0, n)) * PAGE :]
    elif action == 3:
        data[28:32] = int(rng.choice([0, 1, n + 5, 2**31])).to_bytes(4, "big")  # the page count
    else:
        data[16:18] = int(rng.choice([0, 1, 512, 3000, 65535])).to_bytes(2, "big")  # the page size
    return _write(folder, bytes(data))


def _foreign_db(rng: np.random.Generator) -> bytes:
    """An SQLite file another program wrote (rollback journal or WAL), some with lfd-like table names."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "other.db"
        conn = sqlite3.connect(path, isolation_level=None)
        conn.execute("PRAGMA synchronous = OFF")
        if rng.random() < 0.4:
            conn.execute("PRAGMA journal_mode = WAL")
        action = int(rng.integers(7))
        if action == 0:
            conn.execute("CREATE TABLE users (id INTEGER PRIMARY KEY, name TEXT)")
            conn.execute("INSERT INTO users (name) VALUES ('ada'), ('bob')")
        elif action == 1:  # a 'meta' table of its own
            conn.execute("CREATE TABLE meta (key TEXT, value TEXT, extra INTEGER)")
            conn.execute("INSERT INTO meta VALUES ('owner', 'someone', 1)")
        elif action == 2:  # a meta table like lfd's, and nothing else
            conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            conn.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(rng.choice(["1", "2", "3"])),))
        elif action == 3:
            conn.execute("CREATE TABLE tasks (name TEXT, version INTEGER)")
            conn.execute("INSERT INTO tasks VALUES ('assembly', 1)")
        elif action == 4:
            conn.execute("PRAGMA user_version = 7")  # tables none, but not empty either
        elif action == 5:
            conn.execute("CREATE TABLE t (x)")
            conn.execute("DROP TABLE t")  # a free page
        else:
            conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY)")
        conn.close()
        return path.read_bytes()


def _foreign(rng: np.random.Generator, folder: Path) -> Input:
    return _write(folder, _foreign_db(rng), name=str(rng.choice(["library.sqlite", "data.db", "x"])))


def _not_sqlite(rng: np.random.Generator, folder: Path) -> Input:
    choices: list[Callable[[], bytes]] = [
        lambda: b"SQLite format 3\x00" + bytes(rng.integers(0, 256, int(rng.integers(0, 200)), dtype=np.uint8)),
        lambda: b"SQLite format 3\x00" + bytes(84),
        lambda: base_library()[:100],
        lambda: b"\x89MCAP0\r\n" + bytes(64),
        lambda: npy_bytes(np.zeros(3)),
        lambda: b"t,x,y,z\n",
        lambda: bytes(rng.integers(0, 256, int(rng.integers(1, 5000)), dtype=np.uint8)),
    ]
    return _write(folder, choices[int(rng.integers(len(choices)))]())


def _empty_file(rng: np.random.Generator, folder: Path) -> Input:
    """A zero-length file: SQLite's "new database"; lfd may make it a new library (the one allowed change)."""
    return _write(folder, b"", may_change=True)


def _places(rng: np.random.Generator, folder: Path) -> Input:
    """A valid library in a read-only folder or as a read-only file; a library path under a file."""
    action = int(rng.integers(3))
    if action == 2:
        (folder / "afile").write_bytes(b"x")
        return Input(folder / "afile" / "library.sqlite", [folder / "afile"], ["afile"])
    sub = folder / "ro"
    sub.mkdir()
    made = _write(sub, base_library())
    if action == 0:
        sub.chmod(0o555)
    else:
        made.target.chmod(0o444)
    return made


def library_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _lib_bytes(how) for how in BYTE_MUTATIONS}
    gens.update(
        {
            "rows": _rows,
            "rows-tasks": _rows_of("tasks"),
            "rows-arms": _rows_of("arms"),
            "rows-shapes": _rows_of("shapes"),
            "rows-objects": _rows_of("objects"),
            "row-counts": _row_counts,
            "schema-version": _schema_version,
            "tables": _tables_changed,
            "pages": _pages,
            "foreign": _foreign,
            "not-sqlite": _not_sqlite,
            "empty-file": _empty_file,
            "places": _places,
            "path": special_path(".sqlite"),
        }
    )
    return gens


# ------------------------------------------------------------------------------ reading and judging
def read_library(path: Path) -> tuple[list[Any], list[Task], list[Candidate], int]:
    with lfd.TaskLibrary(path) as lib:
        summaries = lib.list()
        tasks = [lib.get(s.name, s.version) for s in summaries]
        names = sorted({s.name for s in summaries})
        tasks += [lib.get(name) for name in names]
        for name in names:
            lib.versions(name)
        return summaries, tasks, lib.candidates(), len(lib)


def _finite(what: str, *arrays: Any) -> None:
    for a in arrays:
        arr = np.asarray(a)
        assert arr.dtype.kind == "f" and np.isfinite(arr).all(), f"{what}: {arr.dtype} {arr.shape} not finite floats"


def valid_library(result: tuple[list[Any], list[Task], list[Candidate], int]) -> bool:
    summaries, tasks, candidates, count = result
    assert count == len(summaries), f"len() is {count} but list() has {len(summaries)} rows"
    for s in summaries:
        assert isinstance(s.name, str) and type(s.version) is int, f"summary {s!r} has odd types"
    for task in tasks:
        assert isinstance(task, Task) and type(task.version) is int, f"get() returned {task!r:.80}"
        for arm, m in task.arms.items():
            _finite(f"task {task.name!r} arm {arm!r}", m.model.priors, m.model.means, m.model.covariances)
            _finite(f"task {task.name!r} arm {arm!r} trajectory", m.trajectory.t, m.trajectory.pose)
            n = len(m.trajectory.t)
            for a in task.actions:
                if a.arm == arm:
                    assert 0 <= a.start <= a.stop <= n, f"task {task.name!r}: action {a} outside the trajectory"
        for o in task.objects:
            _finite(f"task {task.name!r} object {o.name!r}", o.pose, o.size)
    for c in candidates:
        for stored in c.objects:
            _finite(f"candidate {c.name!r}", stored.position, stored.size)
    return bool(summaries)


def kinds() -> dict[str, Kind]:
    return {"library": Kind("library", library_generators(), read_library, valid_library)}
