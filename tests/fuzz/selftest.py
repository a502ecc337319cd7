"""A kind whose readers misbehave on purpose, to check that the harness sees every kind of failure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError
from tests.fuzz import Input, Kind


def _file(rng: np.random.Generator, folder: Path) -> Input:
    path = folder / "input.bin"
    path.write_bytes(bytes(rng.integers(0, 256, 16, dtype=np.uint8)))
    return Input(path, [path], [path.name])


def _memory(rng: np.random.Generator, folder: Path) -> Input:
    path = folder / "input.bin"
    path.write_bytes(b"memory")
    return Input(path, [path], [path.name])


def read(path: Path) -> Any:
    """What the file's first byte says (mod 8): every outcome the harness tells apart; or a 400 MiB allocation."""
    data = path.read_bytes()
    if data == b"memory":
        return [int(np.ones(50 * 2**20).sum() > 0)]  # 400 MiB, touched
    what = data[0] % 8
    if what == 0:
        return [1]
    if what == 1:
        return []
    if what == 2:
        raise DataError(f"File {str(path)!r} is refused on purpose.")
    if what == 3:
        raise DataError("A message that names no file.")
    if what == 4:
        raise KeyError("raw")
    if what == 5:
        path.write_bytes(b"changed")
        return [1]
    if what == 6:
        return ["not valid"]
    import ctypes

    ctypes.string_at(0)  # a segmentation fault, as a C extension's bug would cause


def valid(result: Any) -> bool:
    assert result == [1] or result == [], f"invalid result {result!r}"
    return bool(result)


EXPECTED = ["ok", "empty", "refused", "unnamed", "raw", "changed", "invalid", "crash"]


def kinds() -> dict[str, Kind]:
    return {"selftest": Kind("selftest", {"bytes": _file, "memory": _memory}, read, valid, timeout_s=10.0)}
