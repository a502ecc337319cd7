"""Opening the task library's SQLite file: look before touching, read-only where writing is not possible.

The order matters, because SQLite changes a file as soon as it is asked to write:

1. The path itself: a directory, a FIFO (opening one would block), a socket, a
   device or a symlink loop is refused with a :class:`LibraryError`.
2. An existing, non-empty file is inspected on a read-only connection
   (``mode=ro``; ``immutable=1`` for a WAL file without a ``-wal`` beside it, so
   that not even the ``-shm``/``-wal`` side files appear) and identified
   (:func:`lfd.io.library_schema.identify`). A file lfd did not create, a damaged
   schema or a newer one is refused here: nothing was written.
3. Only then, for writing: the migration of an older library, inside one
   ``BEGIN IMMEDIATE`` transaction. A current library is not written to until the
   first write (its WAL switch included): opening and reading it leaves its bytes
   as they are. A new library is made complete (tables, WAL mode) in a temp file
   beside it and hard-linked into place, so that the path never holds a half-made
   library, and an empty file there is never lfd's: it is refused, not filled.

Read-only mode (``read_only=True``, or automatically when the file or its folder is
not writable) needs no WAL switch and no migration: it reads schema 2 and 3 files
as they are, with ``-wal`` files present or not. Writing through it fails clearly.
"""

from __future__ import annotations

import os
import sqlite3
import stat
import time
import uuid
from pathlib import Path
from typing import NamedTuple
from urllib.parse import quote

from lfd.errors import LibraryError
from lfd.io import library_schema as schema

__all__ = ["Opened", "open_library", "check_path", "create_library", "enable_wal"]


class Opened(NamedTuple):
    conn: sqlite3.Connection
    version: int  # the schema version the connection sees
    read_only: str  # why it is read-only ("" when writable)


def check_path(path: Path) -> bool:
    """True when ``path`` is an existing regular file, False when there is nothing there yet.

    Raises :class:`LibraryError` for anything that is not a regular file, and for an empty
    file: lfd never leaves one (a new library appears complete, see :func:`create_library`),
    so it is someone else's, or what is left of a library.
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        return False
    except OSError as exc:  # ELOOP (a symlink loop), EACCES, ENOTDIR (a parent is a file), ...
        raise LibraryError(
            f"Cannot open the task library {str(path)!r}: expected a path to an SQLite file, received a path that "
            f"cannot be resolved ({exc.strerror or exc}). Fix the path (a symlink loop? a file where a folder should "
            "be?) or point paths.library at another file."
        ) from exc
    if not stat.S_ISREG(info.st_mode):
        kinds = {stat.S_ISDIR: "a directory", stat.S_ISFIFO: "a FIFO (named pipe)", stat.S_ISSOCK: "a socket"}
        what = next((w for test, w in kinds.items() if test(info.st_mode)), "a device or other special file")
        hint = " (e.g. paths.library=<folder>/library.sqlite)" if stat.S_ISDIR(info.st_mode) else ""
        raise LibraryError(
            f"Cannot open the task library {str(path)!r}: expected an SQLite file, received {what}. Point "
            f"paths.library at a file{hint}; a new library is created where none exists."
        )
    if info.st_size == 0:
        raise LibraryError(
            f"Cannot open the task library {str(path)!r}: expected an lfd task library or no file at all, received "
            "an empty file (lfd never leaves one: not its own, or what is left of a library). lfd left it unchanged. "
            "Delete it to start a new library there, or point paths.library at another file."
        )
    return True


def _uri(path: Path, immutable: bool = False) -> str:
    return f"file:{quote(str(path.absolute()))}?mode=ro" + ("&immutable=1" if immutable else "")


def _is_wal(path: Path) -> bool:
    with open(path, "rb") as f:
        head = f.read(20)
    return head.startswith(b"SQLite format 3\x00") and head[18:19] == b"\x02"


def _has_wal(path: Path) -> bool:
    """A non-empty ``-wal`` file beside ``path``: a writer is active, or died before its checkpoint."""
    wal_file = Path(f"{path}-wal")
    return wal_file.exists() and wal_file.stat().st_size > 0


def _identify(path: Path, timeout_s: float, inspect: bool) -> int | None:
    probe = _read_only_connection(path, timeout_s, inspect)
    try:
        return schema.identify(probe, path)
    finally:
        probe.close()


def _read_only_connection(path: Path, timeout_s: float, inspect: bool) -> sqlite3.Connection:
    """A read-only connection that has read the schema (raises sqlite3 errors)."""
    wal_file = Path(f"{path}-wal")
    has_wal = _has_wal(path)
    tries = [True, False] if inspect and _is_wal(path) and not has_wal else [False, True]
    last: Exception | None = None
    for immutable in tries:
        if immutable and has_wal:  # immutable would ignore the changes in the -wal file
            break
        conn = sqlite3.connect(_uri(path, immutable), uri=True, timeout=timeout_s, isolation_level=None)
        try:
            conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return conn
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:  # text that is not UTF-8: a damaged schema
            conn.close()
            if isinstance(exc, UnicodeDecodeError) or "not a database" in str(exc) or "encrypted" in str(exc):
                raise
            last = exc
    if has_wal:
        raise LibraryError(
            f"Cannot read the task library {str(path)!r} read-only: its write-ahead log {wal_file.name!r} holds "
            f"changes that SQLite can only read with write access to the folder ({last}). Open it once where the "
            "folder is writable (any stage=library command), or copy the library files to a writable folder."
        )
    assert last is not None
    raise last


def open_library(path: Path, timeout_s: float, read_only: bool | None, created_by: str) -> Opened:
    """The connection to the library ``path``, following the module's order; LibraryError for any refusal."""
    exists = check_path(path)
    why = "opened with read_only=True" if read_only else ""
    if read_only is None and exists and not (os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)):
        why = "the file or its folder is not writable"
    try:
        if not exists:
            if why:
                raise LibraryError(
                    f"No task library at {str(path)!r}: expected a library file written by a learn stage, received "
                    "a path that does not exist (read-only opening creates nothing). Run a learn stage first, or "
                    "point paths.library at an existing library."
                )
            create_library(path, created_by)
        try:
            version = _identify(path, timeout_s, inspect=True)
        except LibraryError:
            if not _has_wal(path):
                raise
            # a writer started meanwhile (a sweep): the immutable look may have been torn, look again under its locks
            version = _identify(path, timeout_s, inspect=False)
        if version is None:  # someone else's SQLite database, still without tables
            raise schema.foreign(path, "lfd's tables", "an SQLite database without any table")
        if not why:
            return Opened(_writable(path, timeout_s, version), schema.SCHEMA_VERSION, "")
        if version < 2:
            raise LibraryError(
                f"The task library {str(path)!r} has schema version {version} (lfd 0.1) and is open read-only "
                f"({why}): expected schema version >= 2, received {version}, which needs a migration, which needs "
                "write access. Open it once where it is writable, or copy it to a writable folder."
            )
        conn = _read_only_connection(path, timeout_s, inspect=False)
        return Opened(conn, version, why)
    except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
        raise LibraryError(
            f"Cannot open the task library {str(path)!r}: expected an lfd task library (SQLite), "
            f"received a file SQLite cannot read or write ({exc}). Move the file away or point paths.library "
            "at another file; a new library is created where none exists."
        ) from exc
    except OSError as exc:  # reading the header: no permission, an I/O error
        raise LibraryError(
            f"Cannot open the task library {str(path)!r}: expected a file lfd can read, received "
            f"{type(exc).__name__}: {exc}. Check its permissions, or point paths.library at another file."
        ) from exc


def create_library(path: Path, created_by: str) -> None:
    """A new, empty library at ``path``, made complete in a temp file beside it and linked into place.

    So that no process ever sees a half-made library (an empty file, tables without
    WAL): the path holds a complete library or nothing. When another process links
    its new library first, that one is used.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.new-{uuid.uuid4().hex}")
        try:
            conn = sqlite3.connect(str(tmp), isolation_level=None)
            try:
                cur = conn.cursor()
                cur.execute("BEGIN")
                schema.create(cur, created_by)
                cur.execute("COMMIT")
                conn.execute("PRAGMA journal_mode = WAL")  # persistent, in the header; the -wal goes on close
            finally:
                conn.close()
            try:
                os.link(tmp, path)  # fails instead of replacing a library another process made meanwhile
            except FileExistsError:
                pass
            except OSError:  # no hard links on this file system
                if not path.exists():
                    os.replace(tmp, path)
        finally:
            for leftover in (tmp, Path(f"{tmp}-wal"), Path(f"{tmp}-shm")):
                leftover.unlink(missing_ok=True)
    except (OSError, sqlite3.Error) as exc:
        raise LibraryError(
            f"Cannot create the task library {str(path)!r}: expected a folder lfd can write, received "
            f"{type(exc).__name__}: {exc}. Point paths.library (or paths.root) at a writable place."
        ) from exc


def _writable(path: Path, timeout_s: float, version: int) -> sqlite3.Connection:
    """A writable connection to the identified library ``path``, migrated when older.

    A current library is not written to at all here (not even an empty transaction,
    which makes SQLite rewrite a header whose page count is off): writing starts with
    the first ``add``, and so does the switch to WAL of a library that is not in WAL.
    """
    conn = sqlite3.connect(str(path), timeout=timeout_s, isolation_level=None)
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
        if version == schema.SCHEMA_VERSION:
            return conn
        enable_wal(conn, timeout_s)
        cur = conn.cursor()
        cur.execute("BEGIN IMMEDIATE")
        try:  # identified again under the write lock: another process may have migrated it meanwhile
            now = schema.identify(cur, path)
            if now is not None and now < schema.SCHEMA_VERSION:
                schema.migrate(cur, now)
        except BaseException:
            cur.execute("ROLLBACK")
            raise
        cur.execute("COMMIT")
    except sqlite3.OperationalError as exc:
        conn.close()
        if "readonly" in str(exc) or "unable to open" in str(exc):
            raise LibraryError(
                f"Cannot write the task library {str(path)!r}: expected a file and folder lfd can write, received "
                f"one SQLite cannot open or write ({exc}). Listing and showing work read-only (stage=library "
                "library.action=list); to learn or delete, make it writable or point paths.library at a writable file."
            ) from exc
        raise
    except BaseException:
        conn.close()
        raise
    return conn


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
