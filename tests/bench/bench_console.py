"""The time to the question, terminal and console side by side, on the simulated cell.

Run from the repository root (needs the ``console`` extra, playwright and Debian's chromium)::

    python -m tests.bench.bench_console [--rounds 3]

A store is filled once (``stage=all``, 2 simulated teachers). Then, interleaved per round, two
warm ``python -m lfd stage=online executor.render=false figures=false`` processes:

- ``terminal``: ``confirm=yes``: how long the terminal's question comes after the online phase
  starts (``online.seconds_to_question``: perceive, match and the preview's checks);
- ``console``: ``confirm=console``: the same key (the console's buttons enabled, so the console's
  start, the scene and the robot's meshes included), and, seen from the browser (headless
  chromium, which opens the URL as soon as it is printed), the wall-clock seconds from the
  process's start to the console line and to the Execute button enabled on the page; then it clicks
  Execute.

Medians over the rounds; the CPU is named with the table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ONLINE = ["stage=online", "executor.render=false", "figures=false"]


def _env(home: Path) -> dict[str, str]:
    return {**os.environ, "LFD_HOME": str(home)}


def fill_store(home: Path, work: Path) -> None:
    args = ["stage=all", "source.n_teachers=2", "executor=dryrun", "confirm=yes", "figures=false"]
    cmd = [sys.executable, "-m", "lfd", *args, f"hydra.run.dir={work / 'fill'}"]
    subprocess.run(cmd, env=_env(home), check=True, capture_output=True)


def terminal_round(home: Path, run_dir: Path) -> dict[str, float]:
    cmd = [sys.executable, "-m", "lfd", *ONLINE, "confirm=yes", f"hydra.run.dir={run_dir}"]
    subprocess.run(cmd, env=_env(home), check=True, capture_output=True, stdin=subprocess.DEVNULL)
    online = json.loads((run_dir / "summary.json").read_text())["online"]
    return {"online.seconds_to_question": float(online["seconds_to_question"])}


def console_round(home: Path, run_dir: Path, browser: Any) -> dict[str, float]:
    from playwright.sync_api import expect

    from tests.app.test_console_browser import OnlineRun

    start = time.perf_counter()
    run = OnlineRun(home, run_dir)
    try:
        url = run.url()
        to_url = time.perf_counter() - start
        context = browser.new_context(viewport={"width": 1400, "height": 900})
        page = context.new_page()
        page.goto(url)
        execute = page.get_by_role("button", name="Execute")
        expect(execute).to_be_enabled(timeout=120_000)
        to_enabled = time.perf_counter() - start
        execute.click()
        status, out, summary = run.finish()
        context.close()
    finally:
        run.stop()
    assert status == 0 and summary["online"]["decision_by"] == "console", out[-2000:]
    return {
        "online.seconds_to_question": float(summary["online"]["seconds_to_question"]),
        "wall: process start -> console line": to_url,
        "wall: process start -> Execute enabled on the page": to_enabled,
    }


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown CPU"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from tests.app.test_console_browser import CHROMIUM, CHROMIUM_ARGS

    results: dict[str, dict[str, list[float]]] = {"terminal": {}, "console": {}}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        work, home = Path(tmp), Path(tmp) / "home"
        fill_store(home, work)
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        terminal_round(home, work / "warm")  # numba's cache and the OS's file cache: warm for both
        for k in range(args.rounds):
            for name in ("terminal", "console"):
                run_dir = work / f"{name}-{k}"
                figures = terminal_round(home, run_dir) if name == "terminal" else console_round(home, run_dir, browser)
                for key, value in figures.items():
                    results[name].setdefault(key, []).append(value)
                print(name, k, {key: round(v, 2) for key, v in figures.items()}, flush=True)
        browser.close()
    print(f"\nmedians of {args.rounds} rounds, {cpu_model()}, {os.cpu_count()} cores\n")
    print("| confirm | measure | seconds |\n|---|---|---|")
    for name, figures in results.items():
        for key, values in figures.items():
            print(f"| {name} | {key} | {statistics.median(values):.2f} |")
    question = {name: statistics.median(f["online.seconds_to_question"]) for name, f in results.items()}
    print(f"\nconsole / terminal, online.seconds_to_question: {question['console'] / question['terminal']:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
