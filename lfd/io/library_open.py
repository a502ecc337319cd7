"""Opening the task library's SQLite file: look before touching, read-only where writing is not possible.

The order matters, because SQLite changes a file as soon as it is asked to write:

1. The path itself: a directory, a FIFO (opening one would block), a socket, a
   device or a symlink loop is refused with a :class:`LibraryError`.
2. An existing, non-empty file is inspected on a read-only connection
   (``mode=ro``; ``immutable=1`` for a WAL file without a ``-wal`` beside it, so
   that not even the ``-shm``/``-wal`` side files appear) and identified
   (:func:`lfd.io.library_schema.identify`). A file lfd did not create, a damaged
   schema or a newer one is refused here: nothing was written.
3. Only then, for writing: inside one ``BEGIN IMMEDIATE`` transaction, the
   tables of a new library or the migration of an older one, and WAL mode. A new
   library's tables are made before the switch to WAL, so that a file another
   process sees non-empty always holds them. A current library is not written to
   until the first write (its WAL switch included): opening and reading it leaves
   its bytes as they are.

Read-only mode (``read_only=True``, or automatically when the file or its folder is
not writable) needs no WAL switch and no migration: it reads schema 2 and 3 files
as they are, with ``-wal`` files present or not. Writing through it fails clearly.
"""

from __future__ import annotations

import os
import sqlite3
import stat
import time
from pathlib import Path
from typing import NamedTuple
from urllib.parse import quote

from lfd.errors import LibraryError
from lfd.io import library_schema as schema

__all__ = ["Opened", "open_library", "check_path", "enable_wal"]


class Opened(NamedTuple):
    conn: sqlite3.Connection
    version: int  # the schema version the connection sees
    read_only: str  # why it is read-only ("" when writable)


def check_path(path: Path) -> bool:
    """True when ``path`` is an existing non-empty regular file, False when there is nothing there yet.

    Raises :class:`LibraryError` for anything that is not a regular file.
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
    return info.st_size > 0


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
                    "a path that does not exist or an empty file (read-only opening creates nothing). Run a learn "
                    "stage first, or point paths.library at an existing library."
                )
            return Opened(_writable(path, timeout_s, created_by, None), schema.SCHEMA_VERSION, "")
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
            return Opened(_writable(path, timeout_s, created_by, version), schema.SCHEMA_VERSION, "")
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


def _writable(path: Path, timeout_s: float, created_by: str, version: int | None) -> sqlite3.Connection:
    """A writable connection to a new library (``version`` None: absent or empty), created, or to an identified
    one, migrated when older. A current library is not written to at all here (not even an empty transaction,
    which makes SQLite rewrite a header whose page count is off): writing starts with the first ``add``."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LibraryError(
            f"Cannot create the task library {str(path)!r}: expected a folder lfd can write, received "
            f"{type(exc).__name__}: {exc}. Point paths.library (or paths.root) at a writable place."
        ) from exc
    conn = sqlite3.connect(str(path), timeout=timeout_s, isolation_level=None)
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
        if version == schema.SCHEMA_VERSION:
            return conn
        cur = conn.cursor()
        cur.execute("BEGIN IMMEDIATE")
        try:  # identified again under the write lock: another process may have created or migrated it
            now = schema.identify(cur, path)
            if now is None:
                schema.create(cur, created_by)
            elif now < schema.SCHEMA_VERSION:
                schema.migrate(cur, now)
        except BaseException:
            cur.execute("ROLLBACK")
            raise
        cur.execute("COMMIT")
        enable_wal(conn, timeout_s)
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
