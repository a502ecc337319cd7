"""The whole flow end to end: ``python -m lfd`` with no arguments (5 simulated teachers).

    python -m tests.bench.bench_flow [--quick]

Runs the real CLI in a fresh process with a fresh recordings store and task
library (so the run records, learns, stores, perceives, matches, previews,
confirms and executes exactly as a user's first run does) and reports the wall
time of the whole process beside the seconds of each part from its summary.json.
``--quick`` runs the same flow with 3 teachers.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def flow_row(n_teachers: int | None) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        args = [sys.executable, "-m", "lfd", f"hydra.run.dir={run_dir}"]
        if n_teachers is not None:
            args.append(f"source.n_teachers={n_teachers}")
        env = {**os.environ, "LFD_HOME": str(Path(tmp) / "home")}
        start = time.perf_counter()
        proc = subprocess.run(args, env=env, cwd=tmp, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            return {"case": "python -m lfd", "note": f"failed ({proc.returncode}): {proc.stderr[-300:]}"}
        summary = json.loads((run_dir / "summary.json").read_text())
    row: dict[str, Any] = {
        "case": "python -m lfd" + (f" source.n_teachers={n_teachers}" if n_teachers else ""),
        "seconds": round(wall, 2),
        "success": summary["online"]["success"],
    }
    row.update({f"{k}_s": v for k, v in summary["seconds"].items()})
    return row


def run(quick: bool = False) -> list[dict[str, Any]]:
    return [flow_row(3 if quick else None)]


if __name__ == "__main__":
    for row in run("--quick" in sys.argv):
        print(json.dumps(row))
