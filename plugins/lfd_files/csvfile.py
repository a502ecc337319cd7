"""The CSV layout most users have: one recording per file, a header naming the columns.

.. code-block:: text

    t,x,y,z,qx,qy,qz,qw,gripper
    0.00,0.40,0.10,0.30,0,0,0,1,0
    0.01,0.40,0.10,0.29,0,0,0,1,0

Rules:

- The text is UTF-8; a leading UTF-8 byte-order mark is dropped, UTF-16/32 text and bytes
  that are not UTF-8 are refused with the line they are on. Lines end in ``\\n``, ``\\r\\n``
  or ``\\r``.
- The delimiter is ``,`` (``;`` or a tab when the first line has no comma). Blank lines
  and lines starting with ``#`` are skipped. Cells may be quoted (``"a,b"``) but a quoted
  cell may not span lines; a malformed quote is an error.
- A number is a plain ASCII decimal: an optional sign, digits with an optional point, an
  optional exponent (``-1.5``, ``.5``, ``3.``, ``2e-3``), with spaces or tabs around it.
  ``nan``, ``inf`` and ``infinity`` (any case, signed) and empty cells are read as such and
  then refused by :func:`lfd.checks.check_recordings`, which names the sample. Anything
  else (``true`` outside the gripper column, ``1_000``, ``1,5``, ``0x10``, digits of other
  scripts such as ``١٢``, non-breaking spaces) is refused with the file, line and column.
- The first line is the header when any of its fields is not a number; the header
  decides the column order (names are stripped and lower-cased; see
  :mod:`lfd_files.tables` for the names). A first line that mixes names and numbers is
  refused. Without a header the columns are ``x, y, z, qx, qy, qz, qw``, or the source's
  ``columns`` option. A header with no sample line after it is an error, and so is a
  row with more or fewer fields than the header (a trailing delimiter counts as a field).
- An ``arm`` column (``left``/``right``) makes it the long format: the rows of both
  arms interleave and are split by it, each arm keeping its rows' order.
- Columns named ``_<anything>`` may hold any text; they are skipped.
- ``gripper`` cells may be ``1``/``0`` or ``true``/``false`` (any case).
- Limits (:mod:`lfd_files.limits`): a cell holds at most 131,072 characters (the ``csv``
  module's own limit, which lfd does not raise process-wide), a line at most
  ``MAX_LINE_CHARS`` (1 MiB), a file at most ``MAX_ARRAY_BYTES`` of samples (8 bytes a
  cell). The file is read line by line, so memory follows the samples, not the text.
"""

from __future__ import annotations

import codecs
import csv
import re
from array import array
from collections.abc import Iterator, Sequence
from itertools import chain
from pathlib import Path
from typing import TextIO

import numpy as np

from lfd.errors import DataError
from lfd.types import ARMS
from lfd_files import limits
from lfd_files.tables import Table

_DEFAULT = ("x", "y", "z", "qx", "qy", "qz", "qw")
_NUMBER = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|nan|inf|infinity)", re.I | re.A)
_WORDS = {"true": 1.0, "false": 0.0}
_SPACE = " \t"


def _number(text: str) -> float | None:
    """The cell as a float (an empty cell is NaN), or None when it is not a plain ASCII decimal."""
    text = text.strip(_SPACE)
    if not text:
        return float("nan")
    return float(text) if _NUMBER.fullmatch(text) else None


class _Lines:
    """The non-blank, non-comment lines of a text file, each within ``MAX_LINE_CHARS``.

    ``number`` is the (1-based) file line of the line last handed out, ``row_start`` the line
    where the row being read began (the first line handed out after :meth:`next_row`).
    """

    def __init__(self, path: Path, fh: TextIO) -> None:
        self.path, self.fh, self.number, self.row_start, self._new_row = path, fh, 0, 1, True

    def next_row(self) -> None:
        """The next line handed out starts a row."""
        self._new_row = True

    def __iter__(self) -> Iterator[str]:
        limit = limits.MAX_LINE_CHARS
        while line := self.fh.readline(limit + 1):
            self.number += 1
            if len(line) > limit and not line.endswith("\n"):
                raise DataError(
                    f"File {str(self.path)!r} (csv), line {self.number} is longer than {limit:,} characters: "
                    "expected one sample per line (a few hundred characters). Check that the file is a CSV "
                    "table with one line per sample."
                )
            if line.strip() and not line.lstrip().startswith("#"):
                if self._new_row:
                    self.row_start, self._new_row = self.number, False
                yield line


def _bad_bytes(path: Path) -> tuple[int, bytes]:
    """``(line, bytes)`` of the first bytes that are not UTF-8 (read again, a line at a time)."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    number = 1
    with open(path, "rb") as fh:
        while piece := fh.readline(limits.MAX_LINE_CHARS):
            try:
                decoder.decode(piece)
            except UnicodeDecodeError as exc:
                return number, exc.object[exc.start : exc.end + 3]
            number += piece.endswith(b"\n")
    return number, b""


def _open(path: Path) -> TextIO:
    try:
        with open(path, "rb") as fh:
            start = fh.read(4)
        if start.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in start:
            bom = start[:1] in (b"\xff", b"\xfe")
            what = f"byte-order mark {start[:2].hex(' ')}" if bom else "NUL bytes among the first characters"
            raise DataError(
                f"File {str(path)!r} cannot be read as CSV text: expected UTF-8 text, received UTF-16 or UTF-32 "
                f"({what}). Re-save it as UTF-8 (in Excel: 'CSV UTF-8')."
            )
        return open(path, encoding="utf-8-sig", newline=None)
    except OSError as exc:
        raise DataError(
            f"File {str(path)!r} cannot be read as CSV text: expected a readable UTF-8 file, received an error "
            f"({type(exc).__name__}: {exc}). Check the path and its permissions."
        ) from exc


def read_csv(path: Path, columns: Sequence[str] | None, why: str = "") -> list[Table]:
    """Read one CSV recording (both arms when it has an ``arm`` column).

    Parameters
    ----------
    path : Path
    columns : list of str, optional
        Names replacing the header (or naming the columns of a header-less file).
    why : str
        How the layout was chosen (kept in the table).

    Returns
    -------
    list of Table
        One table; ``data`` (n, C) holds every column but ``arm``.
    """
    with _open(path) as fh:
        lines = _Lines(path, fh)
        try:
            return [_parse(path, lines, columns, why)]
        except UnicodeDecodeError as exc:
            line, raw = _bad_bytes(path)
            raise DataError(
                f"File {str(path)!r} cannot be read as CSV text: expected UTF-8 text, received bytes {raw!r} on "
                f"line {line}, which are not UTF-8 ({exc.reason}). Export it as a UTF-8 CSV file."
            ) from exc
        except csv.Error as exc:
            field = "field larger than field limit" in str(exc)
            raise DataError(
                f"File {str(path)!r} (csv), line {lines.row_start}: "
                + (
                    f"a cell is longer than {limits.CSV_FIELD_CHARS:,} characters (the csv module's limit): "
                    "expected numbers or short notes. Shorten the cell, or keep long notes out of the CSV."
                    if field
                    else f"the line cannot be split into cells ({exc}): expected delimited cells, quoted cells "
                    'closed on the same line ("a,b"). Fix the quotes on that line.'
                )
            ) from exc


def _parse(path: Path, lines: _Lines, columns: Sequence[str] | None, why: str) -> Table:
    stream = iter(lines)
    first = next(stream, None)
    if first is None:
        raise _no_samples(path, "an empty file")
    delimiter = "," if "," in first else ";" if ";" in first else "\t" if "\t" in first else ","
    reader = csv.reader(chain([first], stream), delimiter=delimiter, strict=True)
    cells = next(reader)
    header_at = lines.number
    lines.next_row()
    has_header = any(_number(cell) is None and cell.strip(_SPACE).lower() not in _WORDS for cell in cells)
    if has_header:
        numbers = [cell for cell in cells if cell.strip(_SPACE) and _number(cell) is not None]
        if numbers:
            raise DataError(
                f"File {str(path)!r} (csv), line {header_at} mixes names and numbers ({cells}): expected a header of "
                f"column names or a line of numbers; {numbers[0]!r} is a number and "
                f"{next(c for c in cells if _number(c) is None)!r} is not a plain ASCII decimal number. Fix the "
                "line: numbers are like -1.5 or 2e-3, names like x, qw, gripper."
            )
        header = [c.strip().lower() for c in cells]
        body = next(reader, None)
        lines.next_row()
        if body is None:
            raise _no_samples(path, "only a header")
    else:
        header, body = list(_DEFAULT), cells
    names = [c.strip().lower() for c in columns] if columns is not None else header
    width = len(header) if has_header else len(body)
    if len(names) != width:
        raise DataError(
            f"File {str(path)!r} (csv) has {width} columns but {len(names)} names: expected one name per column, "
            f"received {names}. Pass source.columns=[...] with {width} names, or add a header line "
            "such as t,x,y,z,qx,qy,qz,qw."
        )
    arm_at = names.index("arm") if "arm" in names else None
    max_values = limits.max_array_bytes() // 8
    values, arms = array("d"), array("b")
    n_rows = 0
    for r, row in enumerate(chain([body], reader)):
        number = lines.row_start
        if lines.number != number:
            raise csv.Error(f"a quoted cell runs from line {number} to line {lines.number}")
        lines.next_row()
        if len(row) != width:
            raise DataError(
                f"File {str(path)!r} (csv), line {number} (sample {r}) has {len(row)} fields: expected {width} "
                f"like the header {names}, received {row}. Fix or remove that line."
            )
        for c, cell in enumerate(row):
            if c == arm_at:
                arms.append(_arm(path, number, r, cell))
                continue
            values.append(_cell(path, number, r, names[c], cell))
        n_rows += 1
        if len(values) > max_values:
            raise limits.too_big(
                f"File {str(path)!r} (csv)",
                f"{r + 1}+ samples of {width} cells",
                len(values) * 8,
                path.stat().st_size,
                max_values * 8,
                at_least=True,
            )
    n_cols = width - (arm_at is not None)
    data = np.frombuffer(values, dtype=np.float64).reshape(n_rows, n_cols).copy()
    keep = [name for c, name in enumerate(names) if c != arm_at]
    labels = np.array(ARMS)[np.frombuffer(arms, dtype=np.int8)] if arm_at is not None else None
    return Table(path.name, str(path), "csv", 0, keep, data, labels, why=why)


def _no_samples(path: Path, received: str) -> DataError:
    return DataError(
        f"File {str(path)!r} (csv) has no samples: expected a header line and one line per sample, "
        f"received {received}. Remove the file or fill it."
    )


def _arm(path: Path, number: int, r: int, cell: str) -> int:
    arm = cell.strip().lower()
    if arm not in ARMS:
        raise DataError(
            f"File {str(path)!r} (csv), line {number} (sample {r}) names arm {cell!r}: expected one "
            f"of {list(ARMS)}, received {cell!r}. Fix the arm column."
        )
    return ARMS.index(arm)


def _cell(path: Path, number: int, r: int, name: str, cell: str) -> float:
    if name.startswith("_"):  # skipped: any text
        return float("nan")
    value = _number(cell)
    if value is None and name == "gripper":
        value = _WORDS.get(cell.strip(_SPACE).lower())
    if value is None:
        raise DataError(
            f"File {str(path)!r} (csv), line {number} (sample {r}), column {name!r} holds {cell!r}: expected a "
            "plain ASCII decimal number (like -1.5 or 2e-3; true/false only in a 'gripper' column). Fix the cell, "
            "or check that the delimiter is ',' and that the first line is the only header line."
        )
    return value
