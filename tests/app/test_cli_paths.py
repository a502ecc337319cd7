"""paths.* that the operating system refuses, or that are empty, are clear errors before anything runs."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest


def _library_run(tmp_path, root: str) -> tuple[subprocess.CompletedProcess[str], dict]:
    run_dir = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "lfd", "stage=library", f"paths.root={root}", f"hydra.run.dir={run_dir}"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )
    return proc, json.loads((run_dir / "summary.json").read_text())


@pytest.mark.parametrize(
    ("root", "message"),
    [
        ("''", r"paths\.root is empty: expected a folder or file path, received ''"),
        (
            "/tmp/" + "x" * 300,
            r"paths\.root='/tmp/x+'\.\.\. cannot be used: expected a path the operating system accepts",
        ),
    ],
    ids=["empty", "name-too-long"],
)
def test_unusable_paths_are_user_errors(tmp_path, root, message):
    proc, summary = _library_run(tmp_path, root)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert summary["exit_status"] == 2
    assert re.search(message, summary["error"]), summary["error"]
