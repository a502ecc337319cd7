"""The operator console without a browser: its token gate (HTTP and WebSocket), its decision, its errors."""

from __future__ import annotations

import asyncio
import re
import urllib.error
import urllib.request
from types import SimpleNamespace

import numpy as np
import pytest

from lfd.errors import StageUnavailableError
from lfd.types import ExecutionReport

pytest.importorskip("viser", reason="confirm=console needs the console extra (pip install 'lfd[console]')")

from lfd.app import console as console_module
from lfd.app.confirm import confirm, confirm_decision, decide
from lfd.app.console import OperatorConsole, console_url, open_console
from lfd.app.console_gate import COOKIE, REFUSED, TokenGate, gated_viser_server
from lfd.app.console_scene import check_value, link_visuals, wxyz

REPORT = ExecutionReport(success=True, checks={"A_on_C": True})


@pytest.fixture
def console():
    served = OperatorConsole(open_browser=False)
    yield served
    served.close()


def _get(url: str, cookie: str | None = None) -> tuple[int, str, dict]:
    request = urllib.request.Request(url, headers={"Cookie": cookie} if cookie else {})
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, response.read(200).decode("utf-8", "replace"), dict(response.headers)
    except urllib.error.HTTPError as refused:
        return refused.code, refused.read().decode(), dict(refused.headers)


def _websocket(port: int, headers: dict[str, str]) -> str:
    import viser
    import websockets

    async def connect() -> str:
        url = f"ws://127.0.0.1:{port}/"
        try:
            protocols = [f"viser-v{viser.__version__}"]
            async with websockets.connect(url, additional_headers=headers, subprotocols=protocols):
                return "open"
        except websockets.exceptions.InvalidStatus as refused:
            return f"refused {refused.response.status_code}"

    return asyncio.run(connect())


def test_the_url_is_printed_once_on_its_own_line(console, capsys):
    console.announce()
    out = capsys.readouterr().out
    assert re.fullmatch(r"console: http://127\.0\.0\.1:\d+/\?token=[\w-]{43}\n", out), out
    assert console.url == console_url("127.0.0.1", console.gate.port, console.gate.token)
    assert console_url("::1", 8765, "t") == "http://[::1]:8765/?token=t"


def test_a_request_without_the_token_is_refused(console):
    base = console.url.split("?")[0]
    for url in (base, base + "?token=wrong", base + "index.html", base + "?token="):
        status, body, _ = _get(url)
        assert status == 403 and body == REFUSED, url
    status, body, headers = _get(console.url)  # the URL as printed: the page, and a cookie for what follows
    assert status == 200 and "<html" in body.lower()
    assert headers["Set-Cookie"] == f"{COOKIE}={console.gate.token}; Path=/; HttpOnly; SameSite=Strict"
    assert _get(base, cookie=f"{COOKIE}={console.gate.token}")[0] == 200
    assert _get(base, cookie=f"{COOKIE}=forged")[0] == 403
    assert console.gate.refused == 5


def test_a_websocket_needs_the_cookie_and_the_consoles_own_origin(console):
    port, cookie = console.gate.port, f"{COOKIE}={console.gate.token}"
    assert _websocket(port, {}) == "refused 403"
    assert _websocket(port, {"Cookie": f"{COOKIE}=forged"}) == "refused 403"
    assert _websocket(port, {"Cookie": cookie, "Origin": "http://evil.example"}) == "refused 403"
    assert _websocket(port, {"Cookie": cookie, "Origin": f"http://127.0.0.1:{port + 1}"}) == "refused 403"
    assert _websocket(port, {"Cookie": cookie, "Origin": f"http://127.0.0.1:{port}"}) == "open"
    assert _websocket(port, {"Cookie": cookie}) == "open"


def test_without_a_click_in_time_nothing_is_executed(console, capsys):
    decided = decide("console", REPORT, "assembly", timeout_s=0.05, console=console)
    assert (decided.decision, decided.decided_by) == ("rejected", "console")
    out = capsys.readouterr().out
    assert f"waiting for the decision on task 'assembly' in the console: {console.url}" in out
    assert "no decision in the console within confirm.timeout_s=0.05: the task is not executed" in out
    assert console.execute.disabled and console.reject.disabled
    assert console.outcome.content.startswith("**No decision in time**: no decision in the console within")


def test_the_first_click_decides_and_disables_both_buttons(console):
    console.execute.disabled = console.reject.disabled = False  # as show_preview leaves them
    console._answer("rejected")
    console._answer("accepted")  # a second click, or a second browser tab: too late
    assert confirm_decision("console", REPORT, "assembly", console=console, timeout_s=1) == ("rejected", "console")
    assert console.execute.disabled and console.reject.disabled
    assert console.wait(0.01) is None


def test_a_click_before_the_checks_are_in_counts_for_nothing(console):
    assert console.execute.disabled  # no preview yet
    console._answer("accepted")
    assert console.wait(0.01) is None


def test_console_without_a_console_says_how_to_get_one():
    with pytest.raises(StageUnavailableError, match=r"confirm=console has no console to ask.*confirm=ask"):
        confirm_decision("console", REPORT, "assembly")
    with pytest.raises(StageUnavailableError, match=r"decides on the operator console, not here"):
        confirm("console", REPORT, "assembly")


def test_the_console_extra_missing_says_how_to_install_it(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "viser" else real(name, *a))
    with pytest.raises(StageUnavailableError, match=r"confirm=console needs viser.*pip install 'lfd\[console\]'"):
        open_console(SimpleNamespace(get=lambda key, default=None: default))


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("port", -1, r"confirm\.port=-1 is not a TCP port: expected an integer from 1 to 65535"),
        ("port", 70000, r"confirm\.port=70000 is not a TCP port"),
        ("port", "x", r"confirm\.port='x' is not a TCP port"),
        ("host", "", r"confirm\.host='' names no address to listen on"),
        ("open_browser", "maybe", r"confirm\.open_browser='maybe' is not a choice: expected auto, true or false"),
    ],
)
def test_wrong_console_settings_are_refused(key, value, message):
    settings = {"host": "127.0.0.1", "port": 0, "open_browser": False, key: value}
    with pytest.raises(StageUnavailableError, match=message):
        open_console(SimpleNamespace(get=lambda k, default=None: settings.get(k, default)))


def test_a_viser_that_starts_its_server_otherwise_is_not_served(monkeypatch):
    import viser

    stopped = []

    class Unwrapped:  # a viser whose start never reaches the gated serve()
        def __init__(self, **kwargs):
            pass

        def stop(self):
            stopped.append(True)

    monkeypatch.setattr(viser, "ViserServer", Unwrapped)
    with pytest.raises(StageUnavailableError, match=r"could not put its token check in front of viser"):
        gated_viser_server("127.0.0.1", 0, TokenGate("t"))
    assert stopped == [True]


def test_check_values_in_words():
    details = {"A_place_error_m": 0.0041, "C_shift_m": 0.0001, "left_clearance_m": 0.66, "lost": ["B"], "fallen": []}
    assert check_value("A_on_C", details) == "place error 4.1 mm"
    assert check_value("C_in_place", details) == "moved 0.1 mm"
    assert check_value("left_retreated", details) == "clearance 660.0 mm"
    assert check_value("nothing_dropped", details) == "lost B, fallen none"
    assert check_value("no_collision", {"collisions": {"left_wrist": 3}}) == "contacts: left_wrist"
    assert check_value("left_grasps_A", details) == ""
    assert wxyz(np.array([1, 2, 3, 0, 0, 0, 1.0])) == (1.0, 0.0, 0.0, 0.0)


def test_link_visuals_read_meshes_and_primitives_as_data(tmp_path):
    import trimesh

    mesh = tmp_path / "part.stl"
    trimesh.creation.box(extents=(0.2, 0.2, 0.2)).export(mesh)
    urdf = f"""<robot name="r">
      <link name="base"><visual><origin xyz="0 0 1" rpy="0 0 0"/>
        <geometry><box size="1 2 3"/></geometry></visual></link>
      <link name="tool"><visual><geometry><mesh filename="{mesh.as_uri()}" scale="2 2 2"/></geometry></visual>
        <visual><geometry><mesh filename="package://elsewhere/missing.dae"/></geometry></visual></link>
    </robot>"""
    visuals = link_visuals(urdf)
    assert [v.link for v in visuals] == ["base", "tool"]  # a mesh that is not a local file is left out
    np.testing.assert_allclose(visuals[0].vertices.min(axis=0), [-0.5, -1.0, -0.5])
    np.testing.assert_allclose(visuals[0].vertices.max(axis=0), [0.5, 1.0, 2.5])
    np.testing.assert_allclose(np.ptp(visuals[1].vertices, axis=0), [0.4, 0.4, 0.4], atol=1e-6)


def test_the_preview_fills_the_page_and_enables_the_buttons(console, synth):
    task = synth.task(seed=0)
    scene = list(synth.scene(seed=0))
    console.show_match(task, 0.9, {"left_pick_1": "A"}, scene)
    assert "Task `" in console.match_text.content and "| left_pick_1 | A |" in console.match_text.content
    times = np.linspace(0.0, 2.0, 5)
    track = np.tile([0.5, 0.0, 1.0, 0, 0, 0, 1.0], (5, 1))
    report = ExecutionReport(
        success=False,
        checks={"A_on_C": False, "no_collision": True},
        details={"A_place_error_m": 0.02},
        arm_tracks={"left": track},
        frame_times=times,
        phases=[{"left": f"carry A {i}"} for i in range(5)],
    )
    console.show_preview(task, report)
    assert not console.execute.disabled and not console.reject.disabled
    assert "**FAIL** (A_on_C)" in console.status.content
    assert "| **FAIL** | A_on_C | place error 20.0 mm |" in console.checks_text.content
    console._show_frame(console._frame_at(1.0))
    assert console.phase_text.content == "**t = 1.00 s** · left: carry A 2"


def test_the_console_module_imports_viser_lazily():
    assert "viser" not in vars(console_module)


def test_ctrl_c_while_waiting_for_a_click_is_answered_at_once(console):
    import _thread
    import threading

    threading.Timer(0.3, _thread.interrupt_main).start()
    with pytest.raises(KeyboardInterrupt):
        console.wait(None)  # no timeout: only a click, or Ctrl-C, ends it
