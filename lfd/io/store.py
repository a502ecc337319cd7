"""The recordings store: a folder of recording files, appended to and never overwritten.

Each file is dated when its recording was made (``meta["recorded_at_ns"]``), or, for data with
relative times only, when it was appended: see :mod:`lfd.io.recordings`, "Dates".

Bad files. A store collects files over months; one damaged or tampered file must
not block every later learn. :meth:`RecordingStore.load` (and the ``mcap`` source
reading a folder, through :func:`read_each`) therefore reports each file that
cannot be used, with its path and why, as a logged warning, skips it, and reads the
rest. Learning still needs demonstrations: when files were skipped and fewer than
two good recordings remain, the load fails with one :class:`~lfd.errors.DataError`
listing every skipped file. A file named explicitly (not a folder) is never skipped:
its error is raised.

Interrupted writers. Each append claims its index with an exclusive create of
``.claims/000007`` and holds an advisory lock (``flock``) on that claim until the
file is in place. A run killed half-way (``stage=acquire`` under SIGKILL) leaves
its claim and its ``.tmp-000007-*.mcap`` behind; the next :meth:`RecordingStore.append`
removes them when nobody holds the claim's lock *and* the claim is older than
:data:`STALE_AFTER_S` (the grace period covers the instant between a writer's create
and its lock, and file systems where locks are not shared). A live writer's files are
never touched, however long it writes. Without ``fcntl`` (Windows) only the age counts,
with an hour's grace.
"""

from __future__ import annotations

import logging
import os
import re
import time
import uuid
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO

from lfd.errors import DataError
from lfd.io.recordings import read_recording, write_recording
from lfd.types import Recording

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["STORE_FILE", "STALE_AFTER_S", "store_order", "read_each", "RecordingStore"]

STORE_FILE = re.compile(r"^rec-(\d{6,})-.*\.mcap$")
STALE_AFTER_S = 60.0
_TMP_FILE = re.compile(r"^\.tmp-(\d{6,})-[0-9a-f]+\.mcap$")
log = logging.getLogger(__name__)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._")[:60] or "recording"


def store_order(p: Path) -> tuple[int, int, str]:
    """Sort key: store files (``rec-000007-...``) by index first, then any other file by name."""
    m = STORE_FILE.match(p.name)
    return (0, int(m.group(1)), p.name) if m else (1, 0, p.name)


def read_each(
    files: Sequence[Path], read: Callable[[Path], Recording], folder: Path, minimum: int = 2
) -> tuple[list[Recording], list[tuple[Path, str]]]:
    """Read every file of ``folder``; skip (with a logged warning) the ones that raise :class:`DataError`.

    Returns the recordings and the skipped ``(path, why)``. Raises :class:`DataError` when a file
    was skipped and fewer than ``minimum`` recordings remain (see the module docstring).
    """
    good: list[Recording] = []
    skipped: list[tuple[Path, str]] = []
    for path in files:
        try:
            good.append(read(path))
        except (DataError, OSError) as exc:
            why = str(exc) if isinstance(exc, DataError) else f"{str(path)!r} cannot be read ({exc})"
            skipped.append((path, why))
            log.warning(
                "Skipped the recording file %s: %s (lfd reads the other files of %s; move this one out of the "
                "folder to silence this warning)",
                path,
                why,
                folder,
            )
    if skipped and len(good) < minimum:
        listing = "\n".join(f"  - {p.name}: {why}" for p, why in skipped)
        raise DataError(
            f"Too few good recordings in {str(folder)!r}: expected at least {minimum} readable recordings, received "
            f"{len(good)} of {len(files)} files ({len(skipped)} skipped):\n{listing}\nRe-copy or remove the bad "
            "files, or record more demonstrations (python -m lfd stage=acquire)."
        )
    return good, skipped


def _checked(path: Path) -> Recording:
    """One store file, read and checked as the learning will check it (errors name the file)."""
    from lfd.checks import check_recordings

    rec = read_recording(path)
    try:
        check_recordings([rec])
    except DataError as exc:
        raise DataError(f"Recording file {str(path)!r}: {exc}") from exc
    return rec


class RecordingStore:
    """A folder of recording files ``rec-000007-<name>.mcap``, appended to and never overwritten.

    Each file's index is claimed with an exclusive create of ``.claims/000007``
    before the file is written to a temp file and renamed into place, so two
    processes appending at the same time never clobber each other, and
    readers never see half-written files. What killed writers leave behind is
    cleaned up by the next append (module docstring).

    Parameters
    ----------
    folder : path
        Created on the first :meth:`append`.
    """

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self._path = Path(folder)
        self.skipped: list[tuple[Path, str]] = []  # the files the last load() skipped, with why

    @property
    def path(self) -> Path:
        return self._path

    def files(self) -> list[Path]:
        """The store's recording files, in the order they were appended."""
        if not self._path.is_dir():
            return []
        return sorted((p for p in self._path.iterdir() if STORE_FILE.match(p.name)), key=store_order)

    def __len__(self) -> int:
        return len(self.files())

    def __repr__(self) -> str:
        return f"RecordingStore({str(self._path)!r})"

    # ------------------------------------------------------------------ writing
    def _claim(self) -> tuple[int, IO[bytes]]:
        """A new index and its claim file, open and locked (the caller closes it once the file is in place)."""
        claims = self._path / ".claims"
        claims.mkdir(parents=True, exist_ok=True)
        taken = [int(p.name) for p in claims.iterdir() if p.name.isdigit()]
        taken += [store_order(p)[1] for p in self.files()]
        index = max(taken, default=0) + 1
        while True:
            try:
                claim = open(claims / f"{index:06d}", "xb")  # noqa: SIM115 - held open (locked) while writing
            except FileExistsError:  # another process took it first: try the next one
                index += 1
                continue
            if fcntl is not None:
                fcntl.flock(claim.fileno(), fcntl.LOCK_EX)
            claim.write(f"pid {os.getpid()}\n".encode())
            claim.flush()
            return index, claim

    def append(self, recordings: Iterable[Recording]) -> list[Path]:
        """Write each recording as a new file; return their paths.

        A recording that cannot be written leaves nothing behind (neither its temp file nor its claim).
        """
        try:
            self._path.mkdir(parents=True, exist_ok=True)
            self.clean_up()
            return [self._append(rec) for rec in recordings]
        except OSError as exc:
            raise DataError(
                f"Cannot append to the recordings store {str(self._path)!r}: expected a folder lfd can write, received "
                f"{type(exc).__name__}: {exc}. Check the folder's permissions and free space, or point "
                "paths.recordings (or paths.root) elsewhere."
            ) from exc

    def _append(self, rec: Recording) -> Path:
        index, claim = self._claim()
        final = self._path / f"rec-{index:06d}-{_slug(rec.name)}.mcap"
        tmp = self._path / f".tmp-{index:06d}-{uuid.uuid4().hex}.mcap"
        done = False
        try:
            with open(tmp, "xb") as f:
                write_recording(rec, f)
                f.flush()
                os.fsync(f.fileno())
            try:
                os.link(tmp, final)  # fails instead of overwriting, should a claim ever be lost
            except FileExistsError:
                raise
            except OSError:  # no hard links on this file system: the claim alone keeps names unique
                os.replace(tmp, final)
            done = True
        finally:
            tmp.unlink(missing_ok=True)
            if not done:  # our own claim, still locked by us: give the index back
                (self._path / ".claims" / f"{index:06d}").unlink(missing_ok=True)
            claim.close()  # releases the lock: the claim stays, marking the index as taken
        return final

    def clean_up(self, stale_after_s: float = STALE_AFTER_S) -> list[Path]:
        """Remove the temp files and unfinished claims of interrupted writers; return what was removed.

        Only what no live writer holds: see the module docstring.
        """
        claims = self._path / ".claims"
        if not claims.is_dir():
            return []
        grace = stale_after_s if fcntl is not None else max(stale_after_s, 3600.0)
        done = {store_order(p)[1] for p in self.files()}
        temps: dict[int, list[Path]] = {}
        for p in self._path.iterdir():
            m = _TMP_FILE.match(p.name)
            if m:
                temps.setdefault(int(m.group(1)), []).append(p)
        unfinished = {int(p.name) for p in claims.iterdir() if p.name.isdigit()} - done
        removed: list[Path] = []
        for index in sorted(unfinished | set(temps)):
            claim = claims / f"{index:06d}"
            removed += self._remove_if_stale(claim, temps.get(index, []), index not in done, grace)
        if removed:
            log.info("Removed %d leftover file(s) of interrupted writers from %s", len(removed), self._path)
        return removed

    @staticmethod
    def _remove_if_stale(claim: Path, temps: list[Path], drop_claim: bool, grace: float) -> list[Path]:
        now = time.time()
        try:
            handle = open(claim, "rb")  # noqa: SIM115 - the with block below
        except FileNotFoundError:  # temp files without a claim: nobody can be writing them, once old enough
            old = [p for p in temps if _age(p, now) > grace]
            for p in old:
                p.unlink(missing_ok=True)
            return old
        with handle:
            if _age(claim, now) <= grace:
                return []
            if fcntl is not None:
                try:
                    fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:  # held: a live writer
                    return []
            for p in temps:
                p.unlink(missing_ok=True)
            if drop_claim:
                claim.unlink(missing_ok=True)
            return [*temps, *([claim] if drop_claim else [])]

    # ------------------------------------------------------------------ reading
    def load(self, minimum: int = 2) -> list[Recording]:
        """Every good stored recording, in the order they were appended.

        A file that cannot be read or learned from is skipped with a logged warning
        (listed in :attr:`skipped`); :class:`DataError` when files were skipped and
        fewer than ``minimum`` good recordings remain.
        """
        recordings, self.skipped = read_each(self.files(), _checked, self._path, minimum)
        return recordings


def _age(path: Path, now: float) -> float:
    try:
        return now - path.stat().st_mtime
    except FileNotFoundError:
        return 0.0
