"""``live=foxglove``: the running flow streamed to Foxglove over foxglove-sdk's WebSocket server.

:class:`LiveLog` is the run log (:class:`lfd.app.runlog.log.RunLog`: the same step handlers, topics
and Foxglove schemas) with :class:`LiveWriter` in place of the MCAP file: every message goes out
on a foxglove-sdk channel as it is made, acquisition, learning, preview and execution alike.
Open Foxglove, "Open connection", "Foxglove WebSocket", and the printed ``ws://`` address.
Message times are the wall clock of the moment each message was made (the run log's clock), so
they line up with the moment things happened. foxglove-sdk is the extra ``lfd[live]``.
"""

from __future__ import annotations

import json
import time
from typing import Any

from lfd.app.runlog.log import RunLog
from lfd.errors import StageUnavailableError
from lfd.io import foxglove
from lfd.io.mcap import shift_stamps

__all__ = ["LiveWriter", "LiveLog", "start_live"]


class LiveWriter:
    """The run log writer's calls (``write``, ``write_encoded``, ...) as foxglove-sdk channel logs."""

    def __init__(self, host: str, port: int) -> None:
        try:
            import foxglove as sdk
        except ImportError:
            raise StageUnavailableError(
                "live=foxglove needs foxglove-sdk: expected it installed, received an ImportError. "
                "Install it with pip install 'lfd[live]' (or pip install foxglove-sdk), or drop live=foxglove."
            ) from None
        self._sdk = sdk
        self._host = host
        self.server = sdk.start_server(name="lfd", host=host, port=port)
        self.origin_ns = time.time_ns()
        self._channels: dict[str, Any] = {}

    @property
    def url(self) -> str:
        return f"ws://{self._host}:{self.server.port}"

    def channel(self, topic: str, schema: str) -> Any:
        if topic not in self._channels:
            spec = self._sdk.Schema(name=schema, encoding="jsonschema", data=foxglove.schema_bytes(schema))
            self._channels[topic] = self._sdk.Channel(topic, schema=spec, message_encoding="json")
        return self._channels[topic]

    def write(self, topic: str, schema: str, t: float, message: Any) -> None:
        message = shift_stamps(message, self.origin_ns)
        self.write_encoded(topic, schema, t, json.dumps(message, separators=(",", ":"), allow_nan=False).encode())

    def write_encoded(self, topic: str, schema: str, t: float, data: bytes) -> None:
        self.channel(topic, schema).log(data, log_time=self.origin_ns + foxglove.to_ns(t))

    def attach(self, name: str, data: bytes, media_type: str = "application/octet-stream") -> None:
        """Attachments belong to files; the stream has the same content on its topics."""

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """Metadata belongs to files."""

    def finish(self) -> None:
        for channel in self._channels.values():
            channel.close()
        self.server.stop()


class LiveLog(RunLog):
    """The run log's handlers, streamed live instead of written to ``run.mcap``."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765) -> None:
        live = LiveWriter(host, port)
        super().__init__(live.url, writer=live)
        self.url = live.url


def start_live(cfg: Any) -> LiveLog | None:
    """The live observer that ``cfg.live`` asks for (None for ``live=none``); prints where to connect."""
    node = cfg.get("live") if hasattr(cfg, "get") else None
    name = None if node is None else node.get("name")
    if node is None or name in (None, "none"):
        return None
    if name != "foxglove":
        raise StageUnavailableError(
            f"Unknown live sink {name!r}: expected live=none or live=foxglove, received live={name}. "
            "Choose live=foxglove (pip install 'lfd[live]'), or leave live out."
        )
    live = LiveLog(str(node.get("host", "127.0.0.1")), int(node.get("port", 8765)))
    print(f"live: {live.url} (Foxglove: Open connection > Foxglove WebSocket)", flush=True)
    return live
