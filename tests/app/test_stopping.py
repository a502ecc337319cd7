"""SIGTERM and Ctrl-C stop a run cleanly: one line said, ``summary.json`` written, the run log readable.

The run is stopped while the operator console waits for a click (a moment that a test can wait for
by reading the process's output), through the real CLI as a subprocess.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(importlib.util.find_spec("viser") is None, reason="the console extra (viser) is not installed"),
]


@pytest.fixture
def home(assembly_home: Path) -> Path:
    return assembly_home


def _stop_while_the_console_waits(home: Path, run_dir: Path, sig: signal.Signals) -> tuple[int, str, str]:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "lfd",
            "stage=online",
            "executor=dryrun",
            "confirm=console",
            "confirm.open_browser=false",
            "figures=false",
            f"hydra.run.dir={run_dir}",
        ],
        cwd=run_dir.parent,
        env={**os.environ, "LFD_HOME": str(home)},
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        seen = []
        for line in proc.stdout:  # the process is waiting for a click once it says so
            seen.append(line)
            if line.startswith("waiting for the decision"):
                break
        else:
            raise AssertionError("lfd ended before asking:\n" + "".join(seen) + proc.stderr.read())  # type: ignore[union-attr]
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    return proc.returncode, "".join(seen) + out, err


@pytest.mark.parametrize(
    ("sig", "status", "said"),
    [(signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted (Ctrl-C)")],
)
def test_a_stopped_run_says_one_line_and_leaves_a_summary_and_a_readable_run_log(tmp_path, home, sig, status, said):
    from mcap.reader import make_reader

    run_dir = tmp_path / "run"
    code, out, err = _stop_while_the_console_waits(home, run_dir, sig)
    assert code == status, (out, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == [f"lfd: {said}: the run stopped; summary.json and run.mcap are in {run_dir}"], err
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["exit_status"] == status and summary["error"] == said
    assert summary["online"]["task"] == "assembly" and "decision" not in summary["online"]
    with open(run_dir / "run.mcap", "rb") as f:  # finished: the summary section is there, every message reads
        reader = make_reader(f)
        assert reader.get_summary() is not None
        topics = {channel.topic for _, channel, _ in reader.iter_messages()}
    assert "/scene/objects" in topics and "/confirm" not in topics, sorted(topics)  # stopped before deciding


def test_sigterm_outside_a_run_keeps_its_default(tmp_path):
    """The handler lives only while a run does: after it, SIGTERM is what it was."""
    from lfd.app.stopping import sigterm_as_interrupt

    before = signal.getsignal(signal.SIGTERM)
    with sigterm_as_interrupt():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize("stop", ["interrupt", "terminate"])
def test_a_stop_before_the_run_log_opens_still_writes_the_summary(tmp_path, monkeypatch, stop, capsys):
    """Stopped in _perform's imports (bench_faults: SIGINT 1.9 s in): summary.json all the same, and one line."""
    from lfd.app import cli
    from lfd.app.stopping import Terminated
    from tests.app.test_run_robust import compose_cfg

    def stopped(cfg, run_dir, summary):
        raise Terminated() if stop == "terminate" else KeyboardInterrupt()

    monkeypatch.setattr(cli, "_perform", stopped)
    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        cli.run(compose_cfg(tmp_path / "home", "stage=library"), run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    said, status = ("terminated (SIGTERM)", 143) if stop == "terminate" else ("interrupted (Ctrl-C)", 130)
    assert summary["exit_status"] == status and summary["error"] == said
    assert (
        capsys.readouterr().err.strip() == f"lfd: {said}: the run stopped; summary.json and run.mcap are in {run_dir}"
    )
