"""MCAP files: a JSON message writer, a damage-tolerant scanner, readers, and exact ``.npy`` arrays.

Messages are JSON under the schemas of :mod:`lfd.io.foxglove`. Exact arrays travel
as ``.npy`` attachments (:func:`npy_bytes`, never pickled; read back by
:func:`npy_array`, which checks the header before making any array).

Every reader here inflates chunks through :mod:`lfd.io.mcap_records`, bounded by
:data:`LIMITS` (``LIMITS["chunk_bytes"]``, 256 MiB by default: the largest
uncompressed chunk read; ``LIMITS["manifest_bytes"]``, 16 MiB: the largest
recording manifest parsed), so that no file can make a reader inflate more than
that, whatever its headers say.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.io.mcap_records import LIMITS, McapDamage, messages, records
from lfd.io.mcap_writer import JsonMcapWriter, shift_stamps
from lfd.io.npy import npy_bytes, read_npy

__all__ = [
    "LIMITS",
    "npy_bytes",
    "npy_array",
    "shift_stamps",
    "JsonMcapWriter",
    "McapContents",
    "scan",
    "iter_json",
    "iter_decoded",
    "check_readable",
    "not_a_file",
]


# ------------------------------------------------------------------ npy bytes
def npy_array(data: bytes, what: str = "the array") -> np.ndarray:
    """Inverse of :func:`npy_bytes`: :class:`DataError` naming ``what`` for anything but a plain numeric array."""
    return read_npy(data, what)


# -------------------------------------------------------------------- reading
@dataclass
class McapContents:
    """What could be read from an MCAP file (all of it, or up to the damage)."""

    profile: str = ""
    schemas: dict[str, str] = field(default_factory=dict)  # schema name -> encoding
    topics: dict[str, str] = field(default_factory=dict)  # topic -> schema name
    counts: dict[str, int] = field(default_factory=dict)  # topic -> messages
    attachments: dict[str, bytes] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    complete: bool = True
    problem: str = ""

    @property
    def is_ros2(self) -> bool:
        """A ROS 2 bag: the ros2 profile or ROS 2 message definitions."""
        return self.profile == "ros2" or any(e.startswith("ros2") for e in self.schemas.values())

    def describe(self) -> str:
        """One line of what was readable, for error messages."""
        parts = [f"{n} message(s) on {t!r}" for t, n in self.counts.items()]
        parts += [f"attachment {a!r}" for a in self.attachments]
        return ", ".join(parts) if parts else "nothing past the header"


def scan(path: Path) -> McapContents:
    """Read every record of ``path`` in file order, stopping at the first damaged one.

    Never raises for damaged files: ``complete`` is False and ``problem`` says why
    (mcap's stream reader only stops at the footer, so a truncated file always raises).
    A chunk outside :data:`LIMITS` is damage too: it is refused before it is inflated.
    """
    from mcap import records as rec

    out = McapContents()
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    try:
        for record in records(path):
            if isinstance(record, rec.Header):
                out.profile = record.profile
            elif isinstance(record, rec.Schema):
                schemas[record.id] = record
                out.schemas[record.name] = record.encoding
            elif isinstance(record, rec.Channel):
                channels[record.id] = record
                sch = schemas.get(record.schema_id)
                out.topics[record.topic] = sch.name if sch else ""
            elif isinstance(record, rec.Message) and record.channel_id in channels:
                topic = channels[record.channel_id].topic
                out.counts[topic] = out.counts.get(topic, 0) + 1
            elif isinstance(record, rec.Attachment):
                out.attachments[record.name] = record.data
            elif isinstance(record, rec.Metadata):
                out.metadata[record.name] = dict(record.metadata)
    except Exception as exc:  # mcap raises several types for damage (McapError, struct.error, EOF, ...)
        out.complete, out.problem = False, _damage(exc)
    return out


def _damage(exc: BaseException) -> str:
    """What is wrong with a file, for a message: never its bytes (mcap's InvalidMagic quotes the first eight)."""
    from mcap.exceptions import InvalidMagic

    if isinstance(exc, McapDamage):
        return str(exc)
    if isinstance(exc, InvalidMagic):  # a file that is not MCAP at all: its bytes may be anyone's
        return "InvalidMagic: not an MCAP file, it does not begin with the MCAP magic bytes"
    return f"{type(exc).__name__}: {str(exc)[:200]}"


def iter_json(path: Path, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded JSON)`` of the JSON channels of ``path``, in log-time order.

    Reads ``path`` whole first (chunks bounded by :data:`LIMITS`); :class:`DataError` naming
    the file when it is damaged or a message is not JSON.
    """
    for _schema, channel, message in _messages(path, topics):
        if channel.message_encoding == "json":
            try:
                value = json.loads(message.data)
            except (ValueError, RecursionError) as exc:
                raise DataError(_undecodable(path, channel.topic, message.log_time, "JSON", exc)) from exc
            yield channel.topic, message.log_time, value


def iter_decoded(
    path: Path,
    decoder_factories: Sequence[Any],
    topics: Sequence[str] | None = None,
) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded message)`` using the given mcap decoder factories (ROS 2 bags).

    :class:`DataError` naming the file and topic when no factory decodes a channel or a message does not decode.
    """
    decoders: dict[int, Any] = {}
    for schema, channel, message in _messages(path, topics):
        if channel.id not in decoders:
            try:
                decoders[channel.id] = next(
                    (
                        d
                        for f in decoder_factories
                        if (d := f.decoder_for(channel.message_encoding, schema)) is not None
                    ),
                    None,
                )
            except Exception as exc:  # the decoder parses the schema's text: anything for a damaged one
                raise DataError(
                    f"MCAP file {str(path)!r}: the schema of topic {channel.topic!r} cannot be parsed: expected a "
                    f"valid {schema.name if schema is not None else 'message'} definition, received one that fails "
                    f"with {type(exc).__name__}: {str(exc)[:200]}. Re-record or re-copy the file."
                ) from exc
        decoder = decoders[channel.id]
        what = schema.name if schema is not None else "(no schema)"
        if decoder is None:
            raise DataError(
                f"MCAP file {str(path)!r}: no decoder for topic {channel.topic!r}: expected a message encoding "
                f"lfd can decode (ROS 2 'cdr'), received {channel.message_encoding!r} with schema {what}. "
                "Point the source's topics at ROS 2 topics."
            )
        try:
            decoded = decoder(message.data)
        except Exception as exc:  # third-party decoders raise anything for malformed bytes
            raise DataError(_undecodable(path, channel.topic, message.log_time, what, exc)) from exc
        yield channel.topic, message.log_time, decoded


def _messages(path: Path, topics: Sequence[str] | None) -> list[tuple[Any, Any, Any]]:
    try:
        return messages(path, topics)
    except Exception as exc:  # damage, as in scan()
        problem = _damage(exc)
        raise DataError(
            f"MCAP file {str(path)!r} is truncated or corrupt: expected a complete MCAP file, received one whose "
            f"messages cannot be read ({problem}). Re-record or re-copy the file, or remove it from the folder."
        ) from exc


def _undecodable(path: Path, topic: str, log_ns: int, what: str, exc: BaseException) -> str:
    return (
        f"MCAP file {str(path)!r}: the message on topic {topic!r} at log time {log_ns} ns cannot be decoded: "
        f"expected a valid {what} message, received bytes that fail with {type(exc).__name__}: {str(exc)[:200]}. "
        "Re-record or re-copy the file, or set the source's topic for it to null."
    )


def check_readable(path: Path) -> McapContents:
    """The contents of ``path``; :class:`DataError` naming the file when it is damaged or not MCAP."""
    odd = not_a_file(path)
    if odd:
        raise DataError(
            f"Cannot read the MCAP file {str(path)!r}: expected a regular file, received {odd}. "
            "Point the path at an .mcap file, or move this entry out of the folder."
        )
    contents = scan(path)
    if not contents.complete:
        raise DataError(
            f"MCAP file {str(path)!r} is truncated or corrupt: expected a complete MCAP file, received one "
            f"that breaks off ({contents.problem}). Could be read: {contents.describe()}. Could not be read: "
            "everything after that point, including the summary and index. Re-record or re-copy the file, "
            "or remove it from the folder."
        )
    return contents


def not_a_file(path: Path) -> str:
    """What ``path`` is when it is not a regular file one can open (``""`` when it is one)."""
    import os
    import stat

    try:
        mode = os.stat(path).st_mode
    except OSError as exc:  # a missing file, a symlink loop, no permission
        return f"a path that cannot be opened ({type(exc).__name__}: {exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return ""
    kinds = {stat.S_ISDIR: "a directory", stat.S_ISFIFO: "a FIFO (named pipe)", stat.S_ISSOCK: "a socket"}
    return next((what for test, what in kinds.items() if test(mode)), "a device or other special file")
