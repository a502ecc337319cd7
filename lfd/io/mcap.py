"""MCAP files: a JSON message writer, a damage-tolerant scanner, readers, and exact ``.npy`` arrays.

Messages are JSON under the schemas of :mod:`lfd.io.foxglove`. Exact arrays travel
as ``.npy`` attachments (:func:`npy_bytes`, never pickled).
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from lfd._version import __version__
from lfd.errors import DataError
from lfd.io.foxglove import schema_bytes, to_ns

__all__ = [
    "npy_bytes",
    "npy_array",
    "JsonMcapWriter",
    "McapContents",
    "scan",
    "iter_json",
    "iter_decoded",
    "check_readable",
]


# ------------------------------------------------------------------ npy bytes
def npy_bytes(array: np.ndarray) -> bytes:
    """``.npy`` bytes of ``array`` (exact dtype and values, no pickle)."""
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return buf.getvalue()


def npy_array(data: bytes) -> np.ndarray:
    """Inverse of :func:`npy_bytes`; refuses pickled object arrays."""
    return np.load(io.BytesIO(data), allow_pickle=False)


# -------------------------------------------------------------------- writing
class JsonMcapWriter:
    """Writes JSON messages to an MCAP stream; schemas and channels are registered on first use.

    Parameters
    ----------
    stream : binary file object
        Opened by the caller (the caller decides about exclusive create, temp files).
    """

    def __init__(self, stream: IO[bytes]) -> None:
        from mcap.writer import CompressionType, Writer

        self._writer = Writer(stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"lfd {__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._finished = False

    def channel(self, topic: str, schema: str) -> int:
        """The channel id of ``topic`` (registered with ``schema`` the first time)."""
        if topic not in self._channels:
            if schema not in self._schemas:
                self._schemas[schema] = self._writer.register_schema(schema, "jsonschema", schema_bytes(schema))
            self._channels[topic] = self._writer.register_channel(topic, "json", self._schemas[schema])
        return self._channels[topic]

    def write(self, topic: str, schema: str, t: float, message: Any) -> None:
        """Write ``message`` (JSON data) on ``topic`` at log time ``t`` seconds."""
        data = json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
        ns = to_ns(t)
        self._writer.add_message(self.channel(topic, schema), log_time=ns, data=data, publish_time=ns)

    def attach(self, name: str, data: bytes, media_type: str = "application/octet-stream") -> None:
        self._writer.add_attachment(create_time=0, log_time=0, name=name, media_type=media_type, data=data)

    def metadata(self, name: str, values: dict[str, str]) -> None:
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def finish(self) -> None:
        if not self._finished:
            self._writer.finish()
            self._finished = True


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
    """
    from mcap import records
    from mcap.stream_reader import StreamReader

    out = McapContents()
    schemas: dict[int, records.Schema] = {}
    channels: dict[int, records.Channel] = {}
    try:
        with open(path, "rb") as f:
            for rec in StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, records.Header):
                    out.profile = rec.profile
                elif isinstance(rec, records.Schema):
                    schemas[rec.id] = rec
                    out.schemas[rec.name] = rec.encoding
                elif isinstance(rec, records.Channel):
                    channels[rec.id] = rec
                    sch = schemas.get(rec.schema_id)
                    out.topics[rec.topic] = sch.name if sch else ""
                elif isinstance(rec, records.Message) and rec.channel_id in channels:
                    topic = channels[rec.channel_id].topic
                    out.counts[topic] = out.counts.get(topic, 0) + 1
                elif isinstance(rec, records.Attachment):
                    out.attachments[rec.name] = rec.data
                elif isinstance(rec, records.Metadata):
                    out.metadata[rec.name] = dict(rec.metadata)
    except Exception as exc:  # mcap raises several types for damage (McapError, struct.error, EOF...)
        out.complete, out.problem = False, f"{type(exc).__name__}: {exc}"
    return out


def iter_json(path: Path, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded JSON)`` of the JSON channels of ``path``, in log-time order."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=topics):
            if channel.message_encoding == "json":
                yield channel.topic, message.log_time, json.loads(message.data)


def iter_decoded(
    path: Path,
    decoder_factories: Sequence[Any],
    topics: Sequence[str] | None = None,
) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded message)`` using the given mcap decoder factories (ROS 2 bags)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=decoder_factories)
        for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
            yield channel.topic, message.log_time, decoded


def check_readable(path: Path) -> McapContents:
    """The contents of ``path``; :class:`DataError` naming the file when it is damaged or not MCAP."""
    contents = scan(path)
    if not contents.complete:
        raise DataError(
            f"MCAP file {str(path)!r} is truncated or corrupt: expected a complete MCAP file, received one "
            f"that breaks off ({contents.problem}). Could be read: {contents.describe()}. Could not be read: "
            "everything after that point, including the summary and index. Re-record or re-copy the file, "
            "or remove it from the folder."
        )
    return contents
