"""live=foxglove: the running flow on foxglove-sdk's WebSocket server, read by a client speaking Foxglove's protocol."""

from __future__ import annotations

import json
import re
import struct
import time

import pytest

from lfd.app.runlog.live import LiveLog, start_live
from lfd.errors import StageUnavailableError
from tests.app.test_cli import lfd_cli

pytest.importorskip("foxglove")
sync_client = pytest.importorskip("websockets.sync.client")

SUBPROTOCOL = "foxglove.sdk.v1"  # Foxglove's WebSocket protocol, as foxglove-sdk 0.30 names it


def _next_json(ws, op: str, timeout: float = 5.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        frame = ws.recv(timeout=max(0.01, end - time.monotonic()))
        if isinstance(frame, str) and json.loads(frame).get("op") == op:
            return json.loads(frame)
    raise AssertionError(f"no {op!r} message within {timeout} s")


def test_channels_are_advertised_and_messages_arrive():
    live = LiveLog(port=0)
    try:
        port = live.writer.server.port
        assert live.url == f"ws://127.0.0.1:{port}"
        with sync_client.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5) as ws:
            assert _next_json(ws, "serverInfo")["name"] == "lfd"
            live.json("/learn", {"left": {"n_components": 20}})  # the first message makes the channel
            advertised = _next_json(ws, "advertise")["channels"]
            channel = next(c for c in advertised if c["topic"] == "/learn")
            assert channel["encoding"] == "json" and channel["schemaName"] == "lfd.Json"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}))
            time.sleep(0.2)
            before = time.time_ns()
            time.sleep(0.05)
            live.json("/learn", {"left": {"n_components": 21}})
            after = time.time_ns()
            frame = ws.recv(timeout=5)
            while isinstance(frame, str):
                frame = ws.recv(timeout=5)
            opcode, subscription, log_time = struct.unpack_from("<BIQ", frame)
            assert (opcode, subscription) == (1, 7)
            assert json.loads(frame[13:]) == {"left": {"n_components": 21}}
            # wall-clock times: when the message was made
            assert before + 50_000_000 <= log_time <= after
    finally:
        live.close()


def test_a_step_streams_its_foxglove_messages(tmp_path):
    live = LiveLog(port=0)
    try:
        with sync_client.connect(f"ws://127.0.0.1:{live.writer.server.port}", subprotocols=[SUBPROTOCOL]) as ws:
            _next_json(ws, "serverInfo")
            live.lfd_step_start("perceive", {"seed": 0})
            advertised = _next_json(ws, "advertise")["channels"]
            assert {c["topic"]: c["schemaName"] for c in advertised}["/lfd/log"] == "foxglove.Log"
    finally:
        live.close()


def test_an_unknown_live_sink_says_which_there_are():
    with pytest.raises(StageUnavailableError, match=r"Unknown live sink 'rerun': expected live=none or live=foxglove"):
        start_live({"live": {"name": "rerun"}})
    assert start_live({"live": {"name": "none"}}) is None


def test_live_foxglove_from_the_cli_prints_where_to_connect(tmp_path):
    proc = lfd_cli(
        ["stage=learn", "source=synthetic", "source.n_recordings=3", "n_points=60", "figures=false"]
        + ["live=foxglove", "live.port=0", f"hydra.run.dir={tmp_path / 'run'}"],
        tmp_path,
        tmp_path / "home",
    )
    assert re.search(
        r"^live: ws://127\.0\.0\.1:\d+ \(Foxglove: Open connection > Foxglove WebSocket\)$", proc.stdout, re.M
    )
    assert (tmp_path / "run" / "run.mcap").stat().st_size > 0  # the file is written as well


def test_without_foxglove_sdk_the_message_says_how_to_install_it(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove -> ImportError
    with pytest.raises(StageUnavailableError, match=r"live=foxglove needs foxglove-sdk.*pip install 'lfd\[live\]'"):
        LiveLog(port=0)
