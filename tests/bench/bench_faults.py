"""Stopping runs at random moments: what each signal leaves behind.

``python -m tests.bench.bench_faults [--runs N] [--seed S]`` starts ``python -m lfd`` (the whole
flow on the simulated cell, ``executor.render=false figures=false`` to keep each run short) N
times, each in a fresh ``LFD_HOME`` that already holds one learned task, and sends it SIGTERM,
SIGINT or SIGKILL after a random delay (seeded). Each run is judged:

- SIGTERM and SIGINT: exit status 143 or 130 (or 0 when the run had already ended), stderr without
  a traceback, ``summary.json`` with that ``exit_status``, and a ``run.mcap`` that the mcap library
  reads to its end;
- every signal, SIGKILL too: every recording file in the store reads back (``read_recording``), and
  the task library opens and still holds the task it held before (nothing already stored is lost).

It prints one row per run and the counts per signal and verdict. Not part of the test run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
SIGNALS = {"SIGTERM": (signal.SIGTERM, 143), "SIGINT": (signal.SIGINT, 130), "SIGKILL": (signal.SIGKILL, None)}
ARGS = ["executor.render=false", "figures=false", "source.n_teachers=3"]


def _prepared_home(folder: Path) -> Path:
    """An LFD_HOME with one learned task (a quick stage=all run), copied for every run."""
    home = folder / "template"
    run = subprocess.run(
        [sys.executable, "-m", "lfd", *ARGS, "confirm=no", f"hydra.run.dir={folder / 'prepare'}"],
        env={**os.environ, "LFD_HOME": str(home)},
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=900,
    )
    if run.returncode != 0:
        raise SystemExit(f"could not prepare the home: {run.stderr[-2000:]}")
    return home


def _store_intact(home: Path) -> list[str]:
    """What is wrong with the store and the library after a run (empty: nothing)."""
    from lfd.io.library import TaskLibrary
    from lfd.io.recordings import read_recording

    problems = []
    for path in sorted((home / "recordings").glob("[!.]*.mcap")):  # .tmp-*: a write the kill cut, cleaned later
        try:
            read_recording(path)
        except Exception as exc:
            problems.append(f"{path.name}: {type(exc).__name__}: {exc}"[:200])
    try:
        with TaskLibrary(home / "library.sqlite") as lib:
            if not lib.versions("assembly"):
                problems.append("the library lost task 'assembly'")
    except Exception as exc:
        problems.append(f"library: {type(exc).__name__}: {exc}"[:200])
    return problems


def _run_log_readable(path: Path) -> str:
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            count = sum(1 for _ in reader.iter_messages())
            if reader.get_summary() is None:
                return "run.mcap has no summary section (not finished)"
        return "" if count else "run.mcap holds no message"
    except Exception as exc:
        return f"run.mcap unreadable: {type(exc).__name__}: {exc}"[:200]


def one_run(template: Path, folder: Path, name: str, delay_s: float) -> tuple[str, str]:
    """Start the flow, send ``name`` after ``delay_s``; the verdict (``ok`` or what failed) and what it says."""
    sig, expected = SIGNALS[name]
    home, run_dir = folder / "home", folder / "run"
    shutil.copytree(template, home)
    proc = subprocess.Popen(
        [sys.executable, "-m", "lfd", *ARGS, f"hydra.run.dir={run_dir}"],
        env={**os.environ, "LFD_HOME": str(home)},
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay_s)
    ended_before = proc.poll() is not None
    if not ended_before:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        proc.kill()
        return "hang", f"no exit within 300 s of {name}"
    problems = _store_intact(home)
    if name != "SIGKILL":
        if "Traceback" in err:
            problems.append("a traceback on stderr")
        status = proc.returncode if proc.returncode >= 0 else 128 - proc.returncode
        if not ended_before and status not in (expected, 0):
            last = (err.strip().splitlines() or [""])[-1]
            problems.append(f"exit status {status}, expected {expected} ({last[:300]})")
        summary = run_dir / "summary.json"
        if run_dir.exists() and not summary.exists():
            problems.append("no summary.json")
        elif summary.exists() and json.loads(summary.read_text())["exit_status"] not in (expected, 0):
            problems.append(f"summary.json exit_status {json.loads(summary.read_text())['exit_status']}")
        if (run_dir / "run.mcap").exists() and (why := _run_log_readable(run_dir / "run.mcap")):
            problems.append(why)
    return ("ok" if not problems else "failed"), "; ".join(problems)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-delay", type=float, default=25.0, help="seconds; the flow takes about 30 s")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    counts: Counter[tuple[str, str]] = Counter()
    with tempfile.TemporaryDirectory(prefix="lfd-faults-") as tmp:
        template = _prepared_home(Path(tmp))
        for i in range(args.runs):
            name = list(SIGNALS)[i % len(SIGNALS)]
            delay = float(rng.uniform(0.5, args.max_delay))
            folder = Path(tmp) / f"run{i}"
            folder.mkdir()
            verdict, said = one_run(template, folder, name, delay)
            counts[(name, verdict)] += 1
            print(f"{i:3d} {name:8s} after {delay:5.1f} s: {verdict} {said}", flush=True)
            shutil.rmtree(folder, ignore_errors=True)
    print("\n| signal | ok | failed | hang |\n|---|---|---|---|")
    for name in SIGNALS:
        print(f"| {name} | {counts[(name, 'ok')]} | {counts[(name, 'failed')]} | {counts[(name, 'hang')]} |")


if __name__ == "__main__":
    main()
