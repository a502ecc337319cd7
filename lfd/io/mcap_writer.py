"""Writing MCAP files of JSON messages: :class:`JsonMcapWriter` (the run log, recording files, exports).

Schemas and channels are registered on first use; every time (log times, each message's
``timestamp``, the attachments') is offset by the writer's integer-nanosecond origin, so that a
file shows the date things happened and its times stay exact.
"""

from __future__ import annotations

import json
from typing import IO, Any

from lfd._version import __version__
from lfd.io.foxglove import schema_bytes, to_ns

__all__ = ["shift_stamps", "JsonMcapWriter"]


def shift_stamps(message: Any, origin_ns: int) -> Any:
    """``message`` with ``origin_ns`` added to every Foxglove ``timestamp`` ``{sec, nsec}`` in it."""
    # only dicts and lists are walked: a call per number of a long array was most of the shift's time
    if isinstance(message, dict):
        out = {}
        for key, value in message.items():
            if key == "timestamp" and isinstance(value, dict) and set(value) == {"sec", "nsec"}:
                sec, nsec = divmod(int(value["sec"]) * 1_000_000_000 + int(value["nsec"]) + origin_ns, 1_000_000_000)
                out[key] = {"sec": sec, "nsec": nsec}
            else:
                out[key] = shift_stamps(value, origin_ns) if isinstance(value, (dict, list)) else value
        return out
    if isinstance(message, list):
        return [shift_stamps(v, origin_ns) if isinstance(v, (dict, list)) else v for v in message]
    return message


class JsonMcapWriter:
    """Writes JSON messages to an MCAP stream; schemas and channels are registered on first use.

    Parameters
    ----------
    stream : binary file object
        Opened by the caller (the caller decides about exclusive create, temp files).
    origin_ns : int
        Added to every time, in integer nanoseconds: the log times, each message's ``timestamp``
        and the attachments' times (the run log passes its wall-clock start, a recording file its
        recording's start, so Foxglove shows the date things happened, not 1970; the times stay
        exact, which a float of epoch seconds would not).
    """

    def __init__(self, stream: IO[bytes], origin_ns: int = 0) -> None:
        self.origin_ns = int(origin_ns)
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
        if self.origin_ns:
            message = shift_stamps(message, self.origin_ns)
        data = json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
        ns = self.origin_ns + to_ns(t)
        self._writer.add_message(self.channel(topic, schema), log_time=ns, data=data, publish_time=ns)

    def write_encoded(self, topic: str, schema: str, t: float, data: bytes) -> None:
        """Write a message already encoded as JSON bytes (its stamps shifted already) at log time ``t`` seconds."""
        ns = self.origin_ns + to_ns(t)
        self._writer.add_message(self.channel(topic, schema), log_time=ns, data=data, publish_time=ns)

    def attach(self, name: str, data: bytes, media_type: str = "application/octet-stream") -> None:
        self._writer.add_attachment(
            create_time=self.origin_ns, log_time=self.origin_ns, name=name, media_type=media_type, data=data
        )

    def metadata(self, name: str, values: dict[str, str]) -> None:
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def finish(self) -> None:
        if not self._finished:
            self._writer.finish()
            self._finished = True
