"""The records of an MCAP file, read with bounded memory: every chunk is inflated under :data:`LIMITS`.

mcap's own readers trust a chunk's header: ``zstandard.decompress`` allocates what
the compressed frame declares, whatever the chunk says, so a 33 KB file can ask for
gigabytes (a "zstd bomb"), and lz4 chunks are inflated without any bound. Here a
chunk is inflated only when its declared ``uncompressed_size`` is within
``LIMITS["chunk_bytes"]``, by a streaming decompressor that stops one byte past the
declared size, and it is refused when its real size differs from the declaration
(or its CRC from the recorded one). No record may be longer than the file itself.
A zstd frame that states its content size (mcap's writers write it) must state the
declared size, and is then inflated in one allocation of that size; a frame without
it is streamed into a buffer of the declared size plus one byte. So reading one MCAP
file holds one chunk's compressed bytes, one inflated chunk of at most
``LIMITS["chunk_bytes"]`` (plus, for a chunk that passes, the records mcap parses out
of it, about as much again), and the records the caller keeps.

Raise the limit for files with bigger chunks (mcap's writers use 1 MiB, rosbag2 a
few MiB; one message bigger than the chunk size makes a chunk of its own)::

    import lfd.io.mcap_records
    lfd.io.mcap_records.LIMITS["chunk_bytes"] = 1 << 30
"""

from __future__ import annotations

import os
import stat
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

__all__ = ["LIMITS", "McapDamage", "records", "inflate", "messages"]

LIMITS: dict[str, int] = {
    # the largest uncompressed chunk any reader of lfd inflates (declared and real size)
    "chunk_bytes": 256 * 2**20,
    # the largest lfd/recording.json manifest attachment that is parsed
    "manifest_bytes": 16 * 2**20,
}


class McapDamage(Exception):
    """An MCAP file that breaks a bound or its own declarations (turned into a DataError by the callers)."""


def inflate(chunk: Any, limit: int | None = None) -> bytes:
    """The uncompressed bytes of an mcap ``Chunk`` record, never more than ``limit`` bytes in memory.

    Raises :class:`McapDamage` when the declared size is over the limit, when the real
    size differs from the declared one, or when the CRC of the inflated bytes differs.
    """
    limit = LIMITS["chunk_bytes"] if limit is None else limit
    declared = int(chunk.uncompressed_size)
    if declared > limit:
        raise McapDamage(
            f"a chunk declares {declared} uncompressed bytes, more than the limit of {limit} bytes "
            '(lfd.io.mcap_records.LIMITS["chunk_bytes"]); refused before inflating it'
        )
    if chunk.compression == "":
        data = bytes(chunk.data)
    elif chunk.compression == "zstd":
        data = _zstd(chunk.data, declared)
    elif chunk.compression == "lz4":
        data = _lz4(chunk.data, declared)
    else:
        raise McapDamage(f"a chunk uses the compression {chunk.compression!r}: expected '', 'zstd' or 'lz4'")
    if len(data) != declared:
        more = "more than" if len(data) > declared else f"{len(data)}, not"
        raise McapDamage(
            f"a chunk inflates to {more} the {declared} bytes its header declares (a corrupt or forged chunk)"
        )
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise McapDamage("a chunk's CRC does not match its contents (corrupt)")
    return data


def _bounded(pieces: Iterator[bytes], declared: int) -> bytes:
    """Pieces of output copied into one buffer of ``declared + 1`` bytes; refused unless exactly ``declared``."""
    buf = bytearray(declared + 1)
    have = 0
    for piece in pieces:
        take = min(len(piece), len(buf) - have)
        buf[have : have + take] = piece[:take]
        have += take
        if have == len(buf):
            break
    if have != declared:
        more = "more than" if have > declared else f"{have}, not"
        raise McapDamage(
            f"a chunk inflates to {more} the {declared} bytes its header declares (a corrupt or forged chunk)"
        )
    return bytes(memoryview(buf)[:have])


def _lz4(data: bytes, declared: int) -> bytes:
    """An lz4 chunk inflated 1 MiB at a time into one buffer of the declared size (+ 1 byte)."""
    import lz4.frame  # type: ignore[import-untyped]

    try:
        size = lz4.frame.get_frame_info(data)["content_size"]
    except RuntimeError as exc:
        raise McapDamage(f"a chunk is not lz4 frame data ({exc})") from exc
    if size and size != declared:  # 0: the frame does not say
        raise McapDamage(
            f"a chunk's lz4 frame declares {size} bytes, its header {declared} (a corrupt or forged chunk)"
        )
    decompressor = lz4.frame.LZ4FrameDecompressor()

    def pieces() -> Iterator[bytes]:
        piece = decompressor.decompress(data, max_length=1 << 20)
        while piece:
            yield piece
            if decompressor.eof:
                return
            piece = decompressor.decompress(b"", max_length=1 << 20)

    return _bounded(pieces(), declared)


def _zstd(data: bytes, declared: int) -> bytes:
    """A zstd chunk inflated to at most ``declared + 1`` bytes (one allocation of the declared size)."""
    import zstandard

    try:
        size = zstandard.frame_content_size(data)
    except zstandard.ZstdError as exc:
        raise McapDamage(f"a chunk is not zstd data ({exc})") from exc
    if size >= 0:  # the frame says its size (mcap's writers do): check it before inflating anything
        if size != declared:
            raise McapDamage(
                f"a chunk's zstd frame declares {size} bytes, its header {declared} (a corrupt or forged chunk)"
            )
        return zstandard.ZstdDecompressor().decompress(data)
    reader = zstandard.ZstdDecompressor().stream_reader(data, read_across_frames=True)  # a frame of unknown size
    return _bounded(iter(lambda: reader.read(1 << 20), b""), declared)


def records(path: Path) -> Iterator[Any]:
    """Every record of ``path`` in file order, the records inside chunks in place of the chunks.

    Raises whatever mcap raises for damage (``McapError``, ``struct.error``, ...) and
    :class:`McapDamage` for a chunk outside :data:`LIMITS`; :func:`lfd.io.mcap.scan` turns
    both into a description of how far the file could be read.
    """
    from mcap import records as rec
    from mcap.stream_reader import StreamReader, breakup_chunk

    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):  # opening a FIFO would block
        raise McapDamage(f"{str(path)!r} is not a regular file")
    size = info.st_size
    with open(path, "rb") as f:
        reader = StreamReader(f, skip_magic=False, emit_chunks=True, validate_crcs=True, record_size_limit=size)
        for record in reader.records:
            if isinstance(record, rec.Chunk):
                plain = rec.Chunk(
                    compression="",
                    data=inflate(record),
                    message_end_time=record.message_end_time,
                    message_start_time=record.message_start_time,
                    uncompressed_crc=0,  # checked by inflate
                    uncompressed_size=record.uncompressed_size,
                )
                yield from breakup_chunk(plain, validate_crc=False)
            else:
                yield record


def messages(path: Path, topics: Sequence[str] | None = None) -> list[tuple[Any, Any, Any]]:
    """``(schema, channel, message)`` of the messages on ``topics`` (all when None), in log-time order.

    Messages with equal log times keep their order in the file.
    """
    from mcap import records as rec

    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    wanted = None if topics is None else set(topics)
    found: list[tuple[int, int, Any, Any, Any]] = []
    for record in records(path):
        if isinstance(record, rec.Schema):
            schemas[record.id] = record
        elif isinstance(record, rec.Channel):
            channels[record.id] = record
        elif isinstance(record, rec.Message):
            channel = channels.get(
                record.channel_id
            )  # as defined where the message is (a damaged file may redefine it)
            if channel is not None and (wanted is None or channel.topic in wanted):
                found.append((record.log_time, len(found), schemas.get(channel.schema_id), channel, record))
    found.sort(key=lambda item: (item[0], item[1]))
    return [(schema, channel, message) for _, _, schema, channel, message in found]
