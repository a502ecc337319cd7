"""Memory bombs: small files that inflate far beyond what lfd reads (``lfd_files.limits.MAX_ARRAY_BYTES``,
``lfd.io.mcap_records.LIMITS``: 256 MiB each).

Built without ever holding the inflated bytes: a deflate stream of zeros is one
compressed MiB repeated (each segment ends with a full flush, so segments are
independent), its checksum computed MiB by MiB; zstd streams its frame. Each bomb is
made once per process (``lru_cache``). ``MIB`` is the inflated size: 301 MiB in the test
run (just over the bounds, and a multiple of 7 so that an ``(n, 7)`` float64 array fills it
exactly), times ``SCALE`` in the benchmark. The harness's ``memory`` verdict checks what
a reader did with them.
"""

from __future__ import annotations

import struct
import zlib
from functools import lru_cache

import numpy as np

from tests.fuzz import SCALE

MIB = 301 * SCALE
_ONE = bytes(1 << 20)


@lru_cache(maxsize=1)
def _segment() -> bytes:
    """Raw deflate of one MiB of zeros, ending with a full flush (appendable to any flushed stream)."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    return c.compress(_ONE) + c.flush(zlib.Z_FULL_FLUSH)


def _deflated(prefix: bytes, mib: int) -> bytes:
    """Raw deflate of ``prefix`` followed by ``mib`` MiB of zeros."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    head = c.compress(prefix) + c.flush(zlib.Z_FULL_FLUSH)
    return head + _segment() * mib + b"\x03\x00"  # a final empty block (fixed Huffman)


def _checksum(function: object, prefix: bytes, mib: int, start: int) -> int:
    value = function(prefix, start)  # type: ignore[operator]
    for _ in range(mib):
        value = function(_ONE, value)  # type: ignore[operator]
    return int(value)


def npy_header(shape: tuple[int, ...]) -> bytes:
    """The header of a little-endian float64 .npy file of ``shape`` (format 1.0)."""
    text = f"{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"
    pad = 64 - (10 + len(text) + 1) % 64
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text) + pad + 1) + text.encode() + b" " * pad + b"\n"


@lru_cache(maxsize=4)
def npz(lie: bool = False, mib: int = MIB) -> bytes:
    """A zip with one deflated member ``demo.npy`` of shape (mib MiB / 56, 7) float64 zeros.

    ``lie``: the zip's headers declare 1000 bytes for the member (its npy header still says the truth).
    """
    header = npy_header((mib * (1 << 20) // 56, 7))
    data = _deflated(header, mib)
    crc = _checksum(zlib.crc32, header, mib, 0)
    size = 1000 if lie else len(header) + mib * (1 << 20)
    name = b"demo.npy"
    local = struct.pack("<4s5H3I2H", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, len(data), size, len(name), 0) + name
    fields = (20, 20, 0, 8, 0, 0x21, crc, len(data), size, len(name), 0, 0, 0, 0, 0, 0)
    central = struct.pack("<4s6H3I5H2I", b"PK\x01\x02", *fields) + name
    end = struct.pack("<4s4H2IH", b"PK\x05\x06", 0, 0, 1, 1, len(central), len(local) + len(data), 0)
    return local + data + central + end


@lru_cache(maxsize=2)
def mat(mib: int = MIB) -> bytes:
    """A MAT v5 file with one zlib-compressed double matrix ``s`` of mib MiB of zeros."""
    n = mib * (1 << 17)  # doubles
    inner = struct.pack("<2I", 6, 8) + struct.pack("<2I", 6, 0)  # array flags: class double
    inner += struct.pack("<2I", 5, 8) + struct.pack("<2i", n, 1)  # dimensions
    inner += struct.pack("<2I", 1, 1) + b"s" + bytes(7)  # name
    inner += struct.pack("<2I", 9, n * 8)  # the real part's tag; its n * 8 bytes of zeros follow
    matrix = struct.pack("<2I", 14, len(inner) + n * 8) + inner
    adler = _checksum(zlib.adler32, matrix, mib, 1)
    stream = b"\x78\xda" + _deflated(matrix, mib) + struct.pack(">I", adler)
    head = b"MATLAB 5.0 MAT-file, lfd fuzz bomb".ljust(116, b" ") + bytes(8) + struct.pack("<H", 0x0100) + b"IM"
    return head + struct.pack("<2I", 15, len(stream)) + stream


@lru_cache(maxsize=4)
def mcap(declared: str = "true", mib: int = MIB) -> bytes:
    """An MCAP file with one zstd chunk of mib MiB of zeros; the chunk declares its true size, 1000 or 0 bytes."""
    import zstandard
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, DataEnd, Footer, Header

    cobj = zstandard.ZstdCompressor(level=3).compressobj()
    frame = b"".join(cobj.compress(_ONE) for _ in range(mib)) + cobj.flush()
    size = {"true": mib << 20, "small": 1000, "zero": 0}[declared]
    b = RecordBuilder()
    Header(profile="", library="lfd fuzz bomb").write(b)
    Chunk("zstd", frame, message_end_time=1, message_start_time=0, uncompressed_crc=0, uncompressed_size=size).write(b)
    DataEnd(data_section_crc=0).write(b)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(b)
    magic = b"\x89MCAP0\r\n"
    return magic + b.end() + magic


def npy_claim(rng: np.random.Generator) -> bytes:
    """A small .npy file whose header claims a huge array (the data is 56 bytes)."""
    shape = (int(rng.choice([10**9, 2**40 // 56, 5_000_000])), 7)
    return npy_header(shape) + bytes(56)
