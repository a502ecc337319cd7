"""The recordings store: a folder of recording files, appended to and never overwritten."""

from __future__ import annotations

import os
import re
import uuid
from collections.abc import Iterable
from pathlib import Path

from lfd.io.recordings import read_recording, write_recording
from lfd.types import Recording

__all__ = ["STORE_FILE", "store_order", "RecordingStore"]

STORE_FILE = re.compile(r"^rec-(\d{6,})-.*\.mcap$")


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._")[:60] or "recording"


def store_order(p: Path) -> tuple[int, int, str]:
    """Sort key: store files (``rec-000007-...``) by index first, then any other file by name."""
    m = STORE_FILE.match(p.name)
    return (0, int(m.group(1)), p.name) if m else (1, 0, p.name)


class RecordingStore:
    """A folder of recording files ``rec-000007-<name>.mcap``, appended to and never overwritten.

    Each file's index is claimed with an exclusive create of ``.claims/000007``
    before the file is written to a temp file and renamed into place, so two
    processes appending at the same time never clobber each other, and
    readers never see half-written files.

    Parameters
    ----------
    folder : path
        Created on the first :meth:`append`.
    """

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self._path = Path(folder)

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

    def _claim(self) -> int:
        claims = self._path / ".claims"
        claims.mkdir(parents=True, exist_ok=True)
        taken = [int(p.name) for p in claims.iterdir() if p.name.isdigit()]
        taken += [store_order(p)[1] for p in self.files()]
        index = max(taken, default=0) + 1
        while True:
            try:
                with open(claims / f"{index:06d}", "xb"):
                    return index
            except FileExistsError:  # another process took it first: try the next one
                index += 1

    def append(self, recordings: Iterable[Recording]) -> list[Path]:
        """Write each recording as a new file; return their paths."""
        written = []
        for rec in recordings:
            index = self._claim()
            final = self._path / f"rec-{index:06d}-{_slug(rec.name)}.mcap"
            tmp = self._path / f".tmp-{index:06d}-{uuid.uuid4().hex}.mcap"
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
            finally:
                tmp.unlink(missing_ok=True)
            written.append(final)
        return written

    def load(self) -> list[Recording]:
        """Every stored recording, in the order they were appended."""
        return [read_recording(p) for p in self.files()]
