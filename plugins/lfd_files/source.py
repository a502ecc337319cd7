"""``source=files``: demonstrations recorded elsewhere, read from files on disk.

.. code-block:: python

    src = lfd.create("source", "files", path="/data/robottasks9/pouring.npy")
    recordings = src.load()       # 9 recordings "pouring.npy#0" ... "pouring.npy#8"

Everything is converted at the border to lfd's convention: metres, seconds,
scalar-last unit quaternions, sign-continuous within a recording. The layouts
and how they are detected are described in :mod:`lfd_files.readers` (the units
evidence in :mod:`lfd_files.detect`), the column names in :mod:`lfd_files.tables`,
the CSV rules in :mod:`lfd_files.csvfile`, the memory bounds in :mod:`lfd_files.limits`.

What was detected, and why, is logged once per file (logger ``lfd.files``, level INFO)
and kept in every recording's ``meta["detected"]``:

.. code-block:: python

    {"format": "robottasks9", "units": "cm", "quaternion": "wxyz",
     "why": "format robottasks9: .npy (N, n, 7) stack (9, 1000, 7) with every sample ... ; "
            "units cm: the robottasks9 layout's; quaternion wxyz: the robottasks9 layout's order; "
            "clock: 60 Hz, the robottasks9 layout's rate"}

``quaternion`` is the order of the four quaternion columns as they appear in the file.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

from lfd.checks import check_recordings
from lfd.errors import DataError
from lfd.params import Interval, Options
from lfd.stages import Source
from lfd.types import ARMS, Recording
from lfd_files.detect import check_reach
from lfd_files.readers import EXTENSIONS, FORMATS, LAYOUTS, read_file
from lfd_files.tables import QUATERNION, UNIT_SCALE, Table, relabel_quaternion, split_units, to_streams

logger = logging.getLogger("lfd.files")


class FilesSource(Source):
    """Recordings read from a file or a folder of files.

    Parameters
    ----------
    path : str
        A file, or a folder whose files matching ``pattern`` are read in name order.
        In a folder only files with a data extension (``.csv``, ``.tsv``, ``.npy``,
        ``.npz``, ``.mat``; for an explicit ``format``, its own) are read: READMEs,
        licences and hidden files next to the data are skipped.
    format : str, default "auto"
        ``"auto"`` (by extension, then content; see :mod:`lfd_files.readers`; a ``.npy``
        stack that could be metres or centimetres is refused, never guessed),
        ``"robottasks9"``, ``"baxter_valve"``, ``"tud_franka"``, ``"csv"`` or ``"npy"``
        (generic ``(n, C)`` / ``(N, n, C)`` arrays in ``.npy`` or ``.npz``).
    quaternion : str, default "auto"
        Order of the four quaternion columns as they appear in the file: ``"xyzw"``
        or ``"wxyz"``. ``"auto"`` trusts the names (the CSV header, ``columns``, or the
        layout's documented order: w-first for robottasks9, baxter_valve, tud_franka;
        x-first for csv and npy).
    columns : list of str, optional
        Column names in file order, overriding the layout's order or the CSV header
        (names as in :mod:`lfd_files.tables`: ``t, x, y, z, qx, qy, qz, qw, gripper,
        gripper_width, joint_<k>``, ``_<skipped>``).
    units : str, default "auto"
        Position units of the file: ``"m"``, ``"cm"``, ``"mm"``; ``"auto"`` is the layout's
        (centimetres for robottasks9, metres otherwise), and a recording whose positions
        would then lie more than 3 m from the base is refused, naming this option (see
        :mod:`lfd_files.detect`). An explicit value is taken as stated.
    rate_hz : float or "auto", default "auto"
        Sampling rate of files without a time column; ``"auto"`` is the layout's
        documented rate (robottasks9 60 Hz, tud_franka 10 Hz, csv and npy 100 Hz).
        Files with a ``t`` column keep their own clock.
    arm : str, default "left"
        The arm a single-arm file is loaded as. A CSV ``arm`` column overrides it.
    pattern : str, default "*"
        Glob inside a folder (``"*.csv"``, ``"**/*.npy"`` to recurse).
    gripper_threshold : float, default 0.05
        Metres: a ``gripper_width`` below it is gripping (tud_franka opens at 0.082 m and
        grips an object at about 0.030 m).
    objects : str, optional
        A sidecar file (JSON or YAML, :mod:`lfd.io.sidecar`) with the perceived objects of every
        recording. None: each file's own ``<stem>.objects.yaml|yml|json`` beside it, else the folder's
        ``objects.yaml|yml|json``, if there is one. With objects, the recordings become a stored task.
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str, os.PathLike],
        "format": [Options(FORMATS)],
        "quaternion": [Options(("auto", "xyzw", "wxyz"))],
        "columns": [None, list],
        "units": [Options(("auto", *UNIT_SCALE))],
        "rate_hz": [Interval(float, 0, None, closed="neither"), "auto"],
        "arm": [Options(ARMS)],
        "pattern": [str],
        "gripper_threshold": [Interval(float, 0, None, closed="neither")],
        "objects": [str, os.PathLike, None],
    }

    def __init__(
        self,
        path: str,
        format: str = "auto",
        quaternion: str = "auto",
        columns: list[str] | None = None,
        units: str = "auto",
        rate_hz: float | str = "auto",
        arm: str = "left",
        pattern: str = "*",
        gripper_threshold: float = 0.05,
        objects: str | None = None,
    ) -> None:
        self.path = path
        self.format = format
        self.quaternion = quaternion
        self.columns = columns
        self.units = units
        self.rate_hz = rate_hz
        self.arm = arm
        self.pattern = pattern
        self.gripper_threshold = gripper_threshold
        self.objects = objects

    def load(
        self, *, seed: int = 0, start: int = 0, progress: Callable[[int, int], None] | None = None
    ) -> list[Recording]:
        """Read, convert and check every recording.

        ``seed``, ``start`` and ``progress`` are ignored: files are read as they are, quickly.

        Returns
        -------
        list of Recording
            In file-name order, then in-file order. ``meta`` holds ``source``, ``file``,
            ``format`` (the layout used), ``index`` (position inside the file) and
            ``detected`` (format, units, quaternion order and why; see the module docstring).

        Raises
        ------
        DataError
            For a file that cannot be read as it says, an ambiguous one, or when the
            files hold no recording at all.
        """
        self.validate_params()
        files = self.files()
        recordings = []
        for path in files:
            logged = None
            seen, sidecar = self._objects(Path(path))
            for table in read_file(path, self.format, self.columns):
                try:
                    recording = self._recording(table)
                    check_recordings([recording])
                except DataError as exc:  # the core's checks name the recording; say which file it is in
                    if table.file in str(exc):
                        raise
                    raise DataError(f"File {table.file!r}: {exc}") from exc
                if seen and not recording.objects:
                    recording = dataclasses.replace(
                        recording, objects=seen, meta={**recording.meta, "objects_file": str(sidecar)}
                    )
                if recording.meta["detected"] != logged:
                    logged = recording.meta["detected"]
                    logger.info("%s: %s", table.file, logged["why"])
                recordings.append(recording)
        if not recordings:  # the readers refuse empty files; this is the last guard
            raise DataError(
                f"source.path {str(self.path)!r} holds no recordings: expected at least one, received "
                f"{len(files)} file(s) that hold none ({[p.name for p in files][:5]}). Point source.path at "
                "files with demonstrations."
            )
        return recordings

    def files(self) -> list[Path]:
        """The files :meth:`load` reads, in order."""
        path = Path(os.path.expanduser(str(self.path)))
        if path.is_file():
            return [path]
        if not path.exists():
            raise DataError(
                f"source.path {str(path)!r} does not exist: expected a data file or a folder of them, received a "
                "missing path. Check the spelling, or pass an absolute path (source.path=/data/demos)."
            )
        if not path.is_dir():
            raise DataError(
                f"source.path {str(path)!r} is neither a file nor a folder: expected a data file or a folder of "
                "them, received a special file (a pipe, a socket or a device). Point source.path at the data."
            )
        extensions = EXTENSIONS if self.format == "auto" else LAYOUTS[self.format].extensions
        try:
            found = list(path.glob(self.pattern))
        except (ValueError, NotImplementedError) as exc:  # "" and absolute patterns
            raise DataError(
                f"source.pattern {self.pattern!r} cannot be used in folder {str(path)!r}: expected a relative glob "
                f"such as '*.csv' or '**/*.npy', received an error ({exc}). Put the folder in source.path and "
                "the file names in source.pattern."
            ) from exc
        matched = sorted(p for p in found if p.is_file() and not p.name.startswith("."))
        files = [p for p in matched if p.suffix.lower() in extensions]
        if not files:
            skipped = [p.name for p in matched][:5]
            raise DataError(
                f"Folder {str(path)!r} holds no recordings: expected files matching {self.pattern!r} ending in "
                f"{list(extensions)}, received none (other files: {skipped}). Point source.path at the data "
                "folder, or set source.pattern / source.format."
            )
        return files

    def _objects(self, path: Path) -> tuple[tuple, Path | None]:
        """The sidecar objects of the file at ``path`` (``objects``, or the file found beside it), and their file."""
        from lfd.io.sidecar import read_objects, sidecar_for

        sidecar = Path(self.objects) if self.objects else sidecar_for(path)
        return (read_objects(sidecar), sidecar) if sidecar is not None else ((), None)

    def _recording(self, table: Table) -> Recording:
        layout = LAYOUTS[table.format]
        columns, named = split_units(table, relabel_quaternion(table.columns, self.quaternion))
        if named and self.units not in ("auto", named):
            raise DataError(
                f"File {table.file!r} ({table.format}) names its positions in {named} (the columns "
                f"{[c for c in table.columns if c.endswith('_' + named)]}), but source.units={self.units}: expected "
                "one unit. Drop source.units (the names say it), or rename the columns."
            )
        units = named or (layout.units if self.units == "auto" else self.units)
        rate = layout.rate_hz if self.rate_hz == "auto" else float(self.rate_hz)
        if self.units == "auto" and not named:
            check_reach(table, columns, units, UNIT_SCALE[units])
        streams = to_streams(
            table,
            columns,
            scale=UNIT_SCALE[units],
            rate_hz=rate,
            default_arm=self.arm,
            gripper_threshold=float(self.gripper_threshold),
        )
        meta = {
            "source": "files",
            "file": table.file,
            "format": table.format,
            "index": table.index,
            "detected": self._detected(table, columns, units, rate, named),
        }
        return Recording(arms=streams, name=table.name, meta=meta)

    def _detected(self, table: Table, columns: list[str], units: str, rate: float, named: str | None) -> dict[str, str]:
        """``meta["detected"]``: the layout, units and quaternion order used, and why, in words."""
        fmt = table.format
        order = "".join(c[1] for c in columns if c in QUATERNION)
        if named:
            units_why = f"the column names (x_{named}, ...)"
        else:
            units_why = f"source.units={units}" if self.units != "auto" else f"the {fmt} layout's"
        if self.quaternion != "auto":
            quat_why = f"source.quaternion={self.quaternion}"
        elif self.columns is not None:
            quat_why = "as named by source.columns"
        elif fmt == "csv" and table.columns != list(LAYOUTS["csv"].columns):
            quat_why = "as named by the header"
        else:
            quat_why = f"the {fmt} layout's order (source.quaternion=xyzw|wxyz to state it)"
        if "t" in columns:
            clock = "the file's t column"
        elif self.rate_hz != "auto":
            clock = f"{rate:g} Hz, source.rate_hz"
        else:
            clock = f"{rate:g} Hz, the {fmt} layout's rate"
        why = f"format {fmt}: {table.why}; units {units}: {units_why}; quaternion {order}: {quat_why}; clock: {clock}"
        return {"format": fmt, "units": units, "quaternion": order, "why": why}
