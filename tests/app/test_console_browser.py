"""The operator console in a real browser: Debian's chromium, driven by playwright, against the real CLI.

One module-scoped ``stage=all`` run (two simulated teachers) stores a task; each test then starts
``python -m lfd stage=online confirm=console`` as a subprocess, opens the URL it prints in
headless chromium, and acts as the person would. Screenshots go to the test's directory
(their paths are in the failure message; ``LFD_CONSOLE_SHOT=<file>`` also copies the
scrubbed console's there, as ``docs/console.png`` was made). ``.ci/run`` installs chromium and sets
``LFD_BROWSER_TESTS=required``, so that there a missing browser fails these tests instead of
skipping them.

Every browser step has a generous timeout of its own (:data:`STEP_MS`, the context's default and
each call's): on a loaded 2-core machine the page draws its 3D view on the CPU, and one click can
wait tens of seconds for the browser's main thread; playwright's 30 s default then fails a
correct console.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pybullet", reason="the simulated cell's preview needs pybullet")
pytest.importorskip("viser", reason="confirm=console needs the console extra (pip install 'lfd[console]')")

from lfd.app.cli import run
from lfd.app.console.gate import REFUSED
from tests.app.test_stages_in_process import compose_cfg

pytestmark = pytest.mark.slow  # a browser drawing the 3D page on the CPU: 20-60 s a test on 2 cores

CHROMIUM = Path(os.environ.get("LFD_CHROMIUM", "/usr/bin/chromium"))
# Headless, and none of chromium's own connections: this machine's network is closed.
CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
STEP_MS = 120_000  # each click, wait and navigation in the browser
PROCESS_S = 600.0  # the lfd subprocess: its console line (after start-up and matching), its end (after execution)
CLICK_WAIT_S = 3600  # confirm.timeout_s: the console outwaits any test (one took 400 s at load 7 on 2 cores)
URL_LINE = re.compile(r"^console: (http://127\.0\.0\.1:\d+/\?token=[\w-]+)$")


def _need_a_browser() -> None:
    reasons = []
    if not CHROMIUM.is_file():
        reasons.append(f"no chromium at {CHROMIUM} (Debian: apt-get install chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reasons.append("playwright is not installed (pip install 'lfd[test]')")
    if reasons:
        message = "the console's browser tests need a browser: " + "; ".join(reasons)
        if os.environ.get("LFD_BROWSER_TESTS") == "required":
            pytest.fail(message)
        pytest.skip(message)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    _need_a_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        launched = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield launched
        launched.close()


@pytest.fixture
def context(browser: Any) -> Iterator[Any]:
    """A fresh browser context per test, closed after it: an open console page keeps drawing (WebGL, on the CPU)."""
    from playwright.sync_api import expect

    opened = browser.new_context(viewport={"width": 1400, "height": 900})
    opened.set_default_timeout(STEP_MS)
    opened.set_default_navigation_timeout(STEP_MS)
    expect.set_options(timeout=STEP_MS)  # expect's own default is 5 s
    yield opened
    opened.close()


@pytest.fixture(scope="module")
def home(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A task library holding the simulated cell's task (``stage=all``, two teachers, decided in advance)."""
    home = tmp_path_factory.mktemp("lfd-home")
    cfg = compose_cfg(
        home, "stage=all", "source.n_teachers=2", "executor=dryrun", "confirm=yes", "figures=false", "seed=0"
    )
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(io.StringIO()):
        mp.setenv("LFD_HOME", str(home))
        assert run(cfg, tmp_path_factory.mktemp("runs") / "all") == 0
    return home


@pytest.fixture(scope="module")
def post(home: Path) -> str:
    """``scene.obstacles=...``: a tall post on the left arm's carry, in the scene the online run perceives (seed 0)."""
    import lfd
    from lfd.app.config import stage_params
    from lfd.app.online import perceive_scene
    from lfd.app.steps import match_scene
    from lfd_pybullet.faults import obstacle_on_path

    cfg = compose_cfg(home, "stage=online")
    name, params = stage_params(cfg.scene, "scene")
    scene = perceive_scene(int(cfg.seed), lfd.create("scene", name, **params)).scene
    task = match_scene(scene, Path(cfg.paths.library)).task
    box = obstacle_on_path(task, scene, "left", overlap_m=0.3)  # tall: the arm's wrist hits it, not only the box
    numbers = {
        key: ",".join(f"{v:.4f}" for v in values) for key, values in (("position", box.pose[:3]), ("size", box.size))
    }
    return f"scene.obstacles=[{{name:post_1,position:[{numbers['position']}],size:[{numbers['size']}]}}]"


class OnlineRun:
    """``python -m lfd stage=online confirm=console`` in a subprocess, its output read line by line."""

    def __init__(self, home: Path, run_dir: Path, *overrides: str) -> None:
        self.run_dir = run_dir
        args = [
            "stage=online",
            "confirm=console",
            f"confirm.timeout_s={CLICK_WAIT_S}",
            "executor.render=false",  # no video: the page is what these tests look at
            "figures=false",
            f"hydra.run.dir={run_dir}",
            *overrides,
        ]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "lfd", *args],
            cwd=run_dir.parent,
            env={**os.environ, "LFD_HOME": str(home)},
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.output: list[str] = []
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def url(self) -> str:
        """The URL of the one ``console: ...`` line."""
        while True:
            try:
                line = self.lines.get(timeout=PROCESS_S)
            except queue.Empty:
                raise AssertionError("no console line in time:\n" + "\n".join(self.output)) from None
            if line is None:
                raise AssertionError("lfd ended without a console line:\n" + "\n".join(self.output))
            self.output.append(line)
            if match := URL_LINE.match(line):
                return match.group(1)

    def finish(self) -> tuple[int, str, dict[str, Any]]:
        """Exit status, the whole output, and ``summary.json``."""
        status = self.proc.wait(timeout=PROCESS_S)
        self.reader.join(timeout=10)
        while not self.lines.empty():
            line = self.lines.get()
            if line is not None:
                self.output.append(line)
        summary = json.loads((self.run_dir / "summary.json").read_text())
        return status, "\n".join(self.output), summary

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=30)


@pytest.fixture
def online(home: Path, tmp_path: Path) -> Iterator[OnlineRun]:
    started = OnlineRun(home, tmp_path / "online")
    yield started
    started.stop()


def _shot(page: Any, path: Path) -> Path:
    page.screenshot(path=str(path), timeout=STEP_MS)
    return path


def _open(context: Any, url: str) -> Any:
    """The console's page, loaded, its predicted checks in, the software-rendering notice closed."""
    from playwright.sync_api import expect

    page = context.new_page()
    page.set_default_timeout(STEP_MS)
    page.set_default_navigation_timeout(STEP_MS)
    response = page.goto(url, timeout=STEP_MS)
    assert response is not None and response.status == 200
    expect(page.get_by_role("button", name="Execute")).to_be_enabled(timeout=STEP_MS)
    expect(page.get_by_text("Predicted checks")).to_be_visible(timeout=STEP_MS)
    notice = page.locator(".mantine-Notification-closeButton")
    if notice.count():
        notice.first.click(timeout=STEP_MS)
    return page


def _scene_nodes(page: Any, unfold: tuple[str, ...]) -> list[str]:
    """The nodes of the browser's own scene (viser's scene tree panel, ``unfold`` opened), then back to the console."""
    from playwright.sync_api import expect

    settings = page.locator(".mantine-ActionIcon-root").first  # "Configuration & diagnostics"
    settings.click(timeout=STEP_MS)
    expect(page.get_by_text("Scene tree")).to_be_visible(timeout=STEP_MS)
    for node in unfold:
        row = page.locator(f'[data-scene-node="{node}"]')
        expect(row).to_be_visible(timeout=STEP_MS)
        row.click(timeout=STEP_MS)
        expect(page.locator(f'[data-scene-node^="{node}/"]').first).to_be_visible(timeout=STEP_MS)
    nodes = page.locator("[data-scene-node]").evaluate_all("rows => rows.map(r => r.dataset.sceneNode)")  # no wait
    settings.click(timeout=STEP_MS)
    expect(page.get_by_role("button", name="Execute")).to_be_visible(timeout=STEP_MS)
    return list(nodes)


def _canvas(page: Any) -> np.ndarray:
    from PIL import Image

    box = page.locator("canvas").first.bounding_box(timeout=STEP_MS)  # the 3D view; a page screenshot of it
    clip = {"x": box["x"], "y": box["y"], "width": box["width"], "height": box["height"]}
    png = page.screenshot(clip=clip, timeout=STEP_MS)  # (no waiting for "stable")
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), np.int16)


def _scrub(page: Any, fraction: float) -> None:
    """Drag the timeline's slider from its start to ``fraction`` of its length, as a person scrubbing does."""
    track = page.get_by_role("slider").first.locator("xpath=..").bounding_box(timeout=STEP_MS)
    y = track["y"] + track["height"] / 2
    page.mouse.move(track["x"] + 1, y)
    page.mouse.down()
    for step in range(1, 11):
        page.mouse.move(track["x"] + track["width"] * fraction * step / 10, y)
    page.mouse.up()


def _shown_time(page: Any) -> float:
    match = re.search(r"t = (\d+\.\d\d) s", page.locator("body").inner_text(timeout=STEP_MS))
    assert match, "no time shown on the console"
    return float(match.group(1))


def test_execute_in_the_console_runs_the_task_and_records_who_decided(context, online, tmp_path):
    from playwright.sync_api import expect

    url = online.url()
    page = _open(context, url)
    shots = [_shot(page, tmp_path / "console-loaded.png")]
    nodes = _scene_nodes(page, unfold=("/robot", "/boxes"))
    for arm in ("left", "right"):  # the UR10's links, both arms
        assert {f"/robot/{arm}_shoulder_link", f"/robot/{arm}_wrist_3_link"} <= set(nodes), nodes
    assert {"/boxes/A", "/boxes/B", "/boxes/C", "/paths"} <= set(nodes), nodes
    before = _canvas(page)
    assert _shown_time(page) < 0.5
    _scrub(page, 0.4)
    expect(page.get_by_text(re.compile(r"t = (?!0\.)\d+\.\d\d s"))).to_be_visible(timeout=STEP_MS)
    assert 0.25 * 30 < _shown_time(page) < 0.55 * 30  # the preview lasts about 30 s
    page.wait_for_timeout(1000)  # the client draws the frame it was sent
    moved = np.abs(_canvas(page) - before).max(axis=2) > 30
    shots.append(_shot(page, tmp_path / "console-scrubbed.png"))
    if os.environ.get("LFD_CONSOLE_SHOT"):  # where the docs want the console's picture
        shutil.copy(shots[-1], os.environ["LFD_CONSOLE_SHOT"])
    assert moved.mean() > 0.002, f"the robot did not move on the page after scrubbing: {shots}"
    page.get_by_role("button", name="Execute").click(timeout=STEP_MS)
    status, out, summary = online.finish()
    assert status == 0, out
    decision = summary["online"]
    assert (decision["decision"], decision["decision_by"]) == ("accepted", "console"), shots
    assert "execute" in summary["seconds"] and "checks" in decision and isinstance(decision["success"], bool)
    assert decision["seconds_asking"] > 0 and decision["decided_at"].startswith("20")
    assert [line for line in out.splitlines() if line.startswith("console: ")] == [f"console: {url}"]


def test_reject_in_the_console_executes_nothing_and_shows_how_to_relearn(context, online, tmp_path):
    from playwright.sync_api import expect

    page = _open(context, online.url())
    page.get_by_role("button", name="Play").click(timeout=STEP_MS)  # the preview plays on the page; Pause stops it
    expect(page.get_by_role("button", name="Pause")).to_be_visible(timeout=STEP_MS)
    expect(page.get_by_text(re.compile(r"t = (?!0\.)\d+\.\d\d s"))).to_be_visible(timeout=STEP_MS)
    page.get_by_role("button", name="Pause").click(timeout=STEP_MS)
    expect(page.get_by_role("button", name="Play")).to_be_visible(timeout=STEP_MS)
    paused = _shown_time(page)
    page.wait_for_timeout(1500)
    assert _shown_time(page) == paused  # paused: the time stays
    page.get_by_role("button", name="Reject").click(timeout=STEP_MS)
    expect(page.get_by_text("Rejected")).to_be_visible(timeout=STEP_MS)
    expect(page.get_by_text(re.compile(r"python -m lfd stage=acquire"))).to_be_visible(timeout=STEP_MS)
    shot = _shot(page, tmp_path / "console-rejected.png")
    expect(page.get_by_role("button", name="Execute")).to_be_disabled(timeout=STEP_MS)
    status, out, summary = online.finish()
    assert status == 0, out
    decision = summary["online"]
    assert (decision["decision"], decision["decision_by"]) == ("rejected", "console"), shot
    assert "execute" not in summary["seconds"] and decision["success"] is False
    assert "nothing was executed" in out


def test_the_page_without_its_token_is_refused(context, tmp_path):
    from lfd.app.console.page import OperatorConsole

    console = OperatorConsole(open_browser=False)
    try:
        page = context.new_page()
        base = console.url.split("?")[0]
        for url in (base, base + "?token=guess"):
            response = page.goto(url, timeout=STEP_MS)
            assert response is not None and response.status == 403
            assert page.locator("body").inner_text(timeout=STEP_MS).strip() == REFUSED
            assert page.locator("canvas").count() == 0
        _shot(page, tmp_path / "console-refused.png")
        response = page.goto(console.url, timeout=STEP_MS)  # the printed URL opens it
        assert response is not None and response.status == 200
    finally:
        console.close(linger_s=0)


def test_another_page_on_this_machine_cannot_use_the_consoles_cookie(context, tmp_path):
    """A page of another local server is same-site: the browser sends it the cookie; the Origin check refuses it."""
    import http.server

    from lfd.app.console.page import OperatorConsole

    (tmp_path / "index.html").write_text("<html><body>another local page</body></html>")
    handler = partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path))
    other_server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=other_server.serve_forever, daemon=True).start()
    console = OperatorConsole(open_browser=False)
    try:
        context.new_page().goto(console.url)  # the browser now holds the console's cookie
        other = context.new_page()
        other.goto(f"http://127.0.0.1:{other_server.server_address[1]}/index.html", timeout=STEP_MS)
        opened = other.evaluate(
            """port => new Promise(done => {
                const ws = new WebSocket(`ws://127.0.0.1:${port}/`, ["viser-v1.1.1"]);
                ws.onopen = () => done("open"); ws.onerror = () => done("refused");
            })""",
            console.gate.port,
        )
        assert opened == "refused"
        assert console.gate.refused >= 1
    finally:
        console.close(linger_s=0)
        other_server.shutdown()


@pytest.mark.parametrize("second_click", ["Execute anyway", "Reject"])
def test_a_predicted_collision_is_a_red_row_and_executes_only_on_execute_anyway(
    context, home, post, tmp_path, second_click
):
    from playwright.sync_api import expect

    run = OnlineRun(home, tmp_path / "online", "executor.avoid=false", post)
    try:
        page = _open(context, run.url())
        row = page.locator('tr[data-check="no_collision"]')
        said = re.compile(r"left arm's (\w+) touched obstacle post_1 at t = \d+\.\d s")
        expect(row).to_contain_text(said, timeout=STEP_MS)
        assert row.evaluate("r => getComputedStyle(r).color", timeout=STEP_MS) == "rgb(183, 28, 28)"  # red
        body = page.locator("body")
        expect(body).to_contain_text("Execute drives the pybullet simulation (executor=pybullet)", timeout=STEP_MS)
        page.get_by_role("button", name="Execute", exact=True).click(timeout=STEP_MS)
        anyway = page.get_by_role("button", name="Execute anyway", exact=True)
        expect(anyway).to_be_enabled(timeout=STEP_MS)
        expect(body).to_contain_text(re.compile(r"Predicted to fail: .*no_collision: left arm's"), timeout=STEP_MS)
        shot = _shot(page, tmp_path / "console-execute-anyway.png")
        page.wait_for_timeout(1000)
        assert run.proc.poll() is None, "the first click on Execute decided: " + "\n".join(run.output)
        page.get_by_role("button", name=second_click, exact=True).click(timeout=STEP_MS)
        status, out, summary = run.finish()
    finally:
        run.stop()
    decision = summary["online"]
    assert decision["predicted_checks"]["no_collision"] is False, shot
    if second_click == "Reject":
        assert (status, decision["decision"], decision["decision_by"]) == (0, "rejected", "console"), out
        assert "execute" not in summary["seconds"] and "nothing was executed" in out
        return
    assert (decision["decision"], decision["decision_by"]) == ("accepted", "console"), out
    assert "execute" in summary["seconds"] and decision["checks"]["no_collision"] is False  # it did hit the post
    assert status == 4, out  # executed, and failed: the task was not done
