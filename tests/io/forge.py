"""Bad files made on purpose: recording files with a forged manifest or arrays, and MCAP chunk bombs."""

from __future__ import annotations

import hashlib
import io
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

from lfd.io.mcap import JsonMcapWriter, npy_bytes, scan
from lfd.io.recordings import MANIFEST, save_recording
from tests.io.helpers import make_recording

MAGIC = struct.pack("<8B", 137, 77, 67, 65, 80, 48, 13, 10)


def parts(tmp_path: Path, seed: int = 3, n: int = 30) -> tuple[dict[str, Any], dict[str, bytes]]:
    """The manifest (as a dict) and the array attachments of a genuine recording file."""
    path = save_recording(make_recording(seed, n=n), tmp_path / f"genuine-{seed}.mcap")
    contents = scan(path)
    manifest = json.loads(contents.attachments[MANIFEST])
    arrays = {k: v for k, v in contents.attachments.items() if k != MANIFEST}
    return manifest, arrays


def write(
    path: Path,
    manifest: dict[str, Any] | bytes,
    arrays: dict[str, bytes],
    digest: bool | str = True,
    rehash: bool = True,
) -> Path:
    """A recording file from its parts. ``rehash``: the manifest lists the arrays' true SHA-256 (a forger's
    file); ``digest``: the ``lfd/recording`` metadata holds the manifest's SHA-256 (True), a given value, or none."""
    if isinstance(manifest, dict):
        if rehash and isinstance(manifest.get("sha256"), dict):
            manifest = {**manifest, "sha256": {k: hashlib.sha256(v).hexdigest() for k, v in arrays.items()}}
        blob = json.dumps(manifest).encode()
    else:
        blob = manifest
    with open(path, "wb") as f:
        w = JsonMcapWriter(f)
        w.attach(MANIFEST, blob, "application/json")
        for name, data in arrays.items():
            w.attach(name, data, "application/x-npy")
        if digest is not False:
            value = hashlib.sha256(blob).hexdigest() if digest is True else digest
            w.metadata("lfd/recording", {"manifest_sha256": value})
        w.finish()
    return path


def npy_with_header(header: str, data: bytes = b"") -> bytes:
    """``.npy`` 1.0 bytes with a hand-written header dict (padded as numpy pads it)."""
    text = header + " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode("latin1") + data


def zstd_zeros(n_bytes: int, sized: bool = True) -> bytes:
    """A zstd frame of ``n_bytes`` zeros (about 32 KB per GiB); ``sized``: the frame states its content size."""
    import zstandard

    out = io.BytesIO()
    writer = zstandard.ZstdCompressor(level=3).stream_writer(out, size=n_bytes if sized else -1, closefd=False)
    block = bytes(min(n_bytes, 1 << 20))
    left = n_bytes
    while left:
        writer.write(block[: min(left, len(block))])
        left -= min(left, len(block))
    writer.flush(zstandard.FLUSH_FRAME)
    writer.close()
    return out.getvalue()


def chunk_file(path: Path, data: bytes, declared: int, compression: str = "zstd", crc: int = 0) -> Path:
    """An MCAP file of one chunk holding ``data`` (compressed as said) that declares ``declared`` bytes."""
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, DataEnd, Footer, Header

    b = RecordBuilder()
    Header(profile="", library="forge").write(b)
    Chunk(
        compression=compression,
        data=data,
        message_end_time=0,
        message_start_time=0,
        uncompressed_crc=crc,
        uncompressed_size=declared,
    ).write(b)
    DataEnd(0).write(b)
    Footer(0, 0, 0).write(b)
    path.write_bytes(MAGIC + b.end() + MAGIC)
    return path


def bomb(path: Path, inflated: int = 1 << 30, declared: int | None = None) -> Path:
    """A zstd chunk bomb: ``inflated`` zeros in about 32 KB per GiB; the chunk declares ``declared`` (default: true)."""
    return chunk_file(path, zstd_zeros(inflated), inflated if declared is None else declared)


def lz4_zeros(n_bytes: int, sized: bool = True) -> bytes:
    """An lz4 frame of ``n_bytes`` zeros (about 4 MB per GiB); ``sized``: the frame states its content size."""
    import lz4.frame

    return lz4.frame.compress(bytes(n_bytes), store_size=sized)


def floats(*shape: int) -> bytes:
    return npy_bytes(np.zeros(shape))
