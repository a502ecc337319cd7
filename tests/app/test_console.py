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

from lfd.app.console import page as console_module
from lfd.app.console.checks import check_value, checks_table, executor_words, failure_words
from lfd.app.console.confirm import confirm, confirm_decision, decide
from lfd.app.console.gate import COOKIE, REFUSED, TokenGate, gated_viser_server
from lfd.app.console.page import OperatorConsole, console_url, open_console
from lfd.app.console.scene import link_visuals, wxyz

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
    assert check_value("no_collision", {"collisions": {}}) == "no contact"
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
    assert '<tr data-check="A_on_C" data-ok="false" style="color:#b71c1c' in console.checks_table.content
    assert "<td>FAIL</td><td>A_on_C</td><td>place error 20.0 mm</td>" in console.checks_table.content
    assert (
        console.target.content
        == "Execute drives this run's executor; the page was not told which: **treat it as a real robot**."
    )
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


CONTACTS = {  # as lfd_pybullet.obstacles.ContactWatch records them
    "left": [
        {"t": 9.5, "obstacle": "post_1", "with": "arm", "link": 7, "link_name": "wrist_3_link"},
        {"t": 10.25, "obstacle": "post_1", "with": "arm", "link": 6, "link_name": "wrist_2_link"},
    ],
    "right": [{"t": 21.04, "obstacle": "post_2", "with": "B", "link": -1, "link_name": ""}],
}
COLLIDING = ExecutionReport(
    success=False,
    checks={"A_on_C": True, "no_collision": False},
    details={"A_place_error_m": 0.001, "collisions": CONTACTS},
)


def test_a_collision_says_what_touched_what_and_when():
    assert failure_words(COLLIDING) == (
        "no_collision: left arm's wrist_3_link touched obstacle post_1 at t = 9.5 s "
        "(2 contacts recorded, the last at t = 10.2 s); right arm's held box B touched obstacle post_2 at t = 21.0 s"
    )
    old = {"left": [{"t": 1.0, "obstacle": "post", "with": "arm", "link": 7}]}  # before link_name was recorded
    assert check_value("no_collision", {"collisions": old}) == "left arm (link 7) touched obstacle post at t = 1.0 s"
    tool = {"right": [{"t": 3.25, "obstacle": "post", "with": "tool"}]}  # executor=dryrun, holding nothing
    assert check_value("no_collision", {"collisions": tool}) == "right arm's tool touched obstacle post at t = 3.2 s"
    dry = {"obstacle_clearance_m": {"left": -0.012, "right": 0.3}}  # executor=dryrun before it said when
    assert check_value("no_collision", dry) == "left arm's tool or held box reaches 12.0 mm into an obstacle"
    assert check_value("no_collision", {"infeasible": "left arm: the path stays 1 cm away"}) == (
        "left arm: the path stays 1 cm away"
    )
    assert failure_words(REPORT) == ""


def test_a_failed_check_is_a_red_row_and_names_are_escaped():
    table = checks_table(COLLIDING)
    assert '<tr data-check="A_on_C" data-ok="true"><td>pass</td>' in table
    assert '<tr data-check="no_collision" data-ok="false" style="color:#b71c1c;background:#fdecea' in table
    hostile = {"left": [{"t": 1.0, "obstacle": "<img src=x onerror=alert(1)>", "with": "arm", "link_name": "l"}]}
    table = checks_table(
        ExecutionReport(success=False, checks={"no_collision": False}, details={"collisions": hostile})
    )
    assert "<img" not in table and "&lt;img src=x onerror=alert(1)&gt;" in table


def test_the_page_says_what_execute_drives():
    assert (
        executor_words("pybullet") == "Execute drives **the pybullet simulation** (executor=pybullet): no robot moves."
    )
    assert executor_words("dryrun") == (
        "Execute drives **a dry run (a kinematic prediction)** (executor=dryrun): no robot moves."
    )
    assert executor_words("ur_rtde") == (
        "Execute drives **a robot** (executor=ur_rtde): not one of lfd's simulations; it moves for real."
    )


def _previewed(console, synth, report: ExecutionReport, executor: str | None = "pybullet") -> None:
    console.show_preview(synth.task(seed=0), report, executor=executor)
    assert not console.execute.disabled and not console.reject.disabled


def test_a_predicted_failure_executes_only_on_a_second_click_of_execute_anyway(console, synth):
    _previewed(console, synth, COLLIDING)
    assert console.target.content.startswith("Execute drives **the pybullet simulation**")
    assert not console.warning.visible
    console._execute_clicked()
    assert console._answers.empty()  # the first click decides nothing
    assert (console.execute.label, console.execute.color) == ("Execute anyway", "orange")
    assert console.warning.visible and console.warning.content == (
        "**Predicted to fail**: no_collision: left arm's wrist_3_link touched obstacle post_1 at t = 9.5 s "
        "(2 contacts recorded, the last at t = 10.2 s); right arm's held box B touched obstacle post_2 at t = 21.0 s. "
        "Click **Execute anyway** to execute it regardless, or **Reject** to execute nothing."
    )
    assert not console.execute.disabled and not console.reject.disabled
    console._execute_clicked()
    assert console.wait(0.01) == "accepted"
    assert console.execute.disabled and console.reject.disabled


def test_reject_still_decides_after_a_first_click_on_a_predicted_failure(console, synth):
    _previewed(console, synth, COLLIDING)
    console._execute_clicked()
    console._answer("rejected")
    console._execute_clicked()  # too late
    assert console.wait(0.01) == "rejected"
    assert console.wait(0.01) is None


def test_a_predicted_success_executes_on_the_first_click(console, synth):
    _previewed(console, synth, ExecutionReport(success=True, checks={"no_collision": True}))
    console._execute_clicked()
    assert console.wait(0.01) == "accepted"
    assert console.execute.label == "Execute" and not console.warning.visible
