"""Benchmark: start-up (``--help``, ``--version``, ``import lfd``) and a fresh machine's first run, before and after.

Run from the repository root::

    python -m tests.bench.bench_startup                       # this install beside /work/basevenv
    python -m tests.bench.bench_startup --base /path/to/other/venv/bin/python
    python -m tests.bench.bench_startup --no-first-run        # the start-up rows only (seconds, not minutes)

Every command runs as a fresh process from an empty temporary directory (so
that no source tree shadows an install), with ``LFD_HOME`` there too. Rows:

- ``python -m lfd --help``: this install prints the page of :mod:`lfd.app.help`;
  ``--help hydra.job.chdir=false`` is the same page through Hydra (an override
  sends ``--help`` to Hydra), i.e. what ``--help`` cost before;
- ``python -m lfd --version`` and ``python -c "import lfd"``;
- best of ``--repeats`` warm runs (after one unmeasured run: bytecode written,
  files in the page cache), the installs in turn (A B A B ...), so that a busy
  machine slows both alike.

First run (unless ``--no-first-run``): ``python -m lfd stage=learn source=synthetic
figures=false n_points=100`` with ``NUMBA_CACHE_DIR`` pointed at an empty
directory (a fresh machine: every kernel the run calls compiles), then the
same with the cache it left (warm); the difference is the compilation. The
kernels compiled are counted from the cache's index files (``*.nbi``).
Best of ``--first-repeats`` runs each.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
BASE = Path("/work/basevenv/bin/python")
Row = dict[str, Any]
LEARN = ["-m", "lfd", "stage=learn", "source=synthetic", "figures=false", "n_points=100"]


def timed(python: str, args: list[str], cwd: Path, env: dict[str, str] | None = None) -> tuple[float, str]:
    """Seconds of one process, and its first line of output (or of its error)."""
    start = time.perf_counter()
    proc = subprocess.run(
        [python, *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=900,
        stdin=subprocess.DEVNULL,
        env={**os.environ, "LFD_HOME": str(cwd / "home"), **(env or {})},
    )
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        return seconds, f"exit {proc.returncode}: " + (proc.stderr.strip().splitlines() or [""])[-1][:120]
    return seconds, (proc.stdout.strip().splitlines() or [""])[0][:60]


def startup_rows(installs: dict[str, str], repeats: int) -> list[Row]:
    cases = [
        ("python -m lfd --help", ["-m", "lfd", "--help"]),
        ("python -m lfd --help (through Hydra)", ["-m", "lfd", "--help", "hydra.job.chdir=false"]),
        ("python -m lfd --version", ["-m", "lfd", "--version"]),
        ('python -c "import lfd"', ["-c", "import lfd"]),
    ]
    best: dict[tuple[str, str], float] = {}
    first_line: dict[tuple[str, str], str] = {}
    with tempfile.TemporaryDirectory(prefix="lfd-bench-startup-") as tmp:
        cwd = Path(tmp)
        for attempt in range(repeats + 1):  # 0 is the warm-up
            for case, args in cases:
                for label, python in installs.items():
                    seconds, line = timed(python, args, cwd)
                    first_line[(case, label)] = line
                    if attempt:
                        best[(case, label)] = min(best.get((case, label), float("inf")), seconds)
    rows = []
    for case, _ in cases:
        row: Row = {"case": case}
        for label in installs:
            row[f"{label}_s"] = round(best[(case, label)], 3)
            row[f"{label}_prints"] = first_line[(case, label)]
        if len(installs) == 2:
            a, b = installs
            row["after_vs_before"] = round(best[(case, a)] / best[(case, b)], 2)
        rows.append(row)
    return rows


def first_run_rows(installs: dict[str, str], repeats: int) -> list[Row]:
    rows = []
    for label, python in installs.items():
        cold, warm, kernels, status = float("inf"), float("inf"), [], ""
        for _ in range(repeats):
            with tempfile.TemporaryDirectory(prefix="lfd-bench-first-") as tmp:
                cwd = Path(tmp)
                env = {"NUMBA_CACHE_DIR": str(cwd / "numba-cache")}
                seconds, status = timed(python, [*LEARN, f"hydra.run.dir={cwd / 'run-cold'}"], cwd, env)
                cold = min(cold, seconds)
                kernels = sorted(p.name.split("-")[0] for p in (cwd / "numba-cache").rglob("*.nbi"))
                seconds, _ = timed(python, [*LEARN, f"hydra.run.dir={cwd / 'run-warm'}"], cwd, env)
                warm = min(warm, seconds)
        rows.append(
            {
                "case": "stage=learn, empty numba cache vs warm",
                "install": label,
                "first_run_s": round(cold, 2),
                "warm_run_s": round(warm, 2),
                "compilation_s": round(cold - warm, 2),
                "kernels_compiled": ", ".join(kernels) or "none",
                "prints": status,
            }
        )
    return rows


def markdown(rows: list[Row]) -> str:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(str(r.get(k, "")) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", default=str(BASE), help="the 'before' interpreter (skipped when it is absent)")
    parser.add_argument("--repeats", type=int, default=7, help="warm runs per start-up case (best of)")
    parser.add_argument("--first-repeats", type=int, default=2, help="cold + warm learn runs per install (best of)")
    parser.add_argument("--no-first-run", action="store_true")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON")
    args = parser.parse_args(argv)
    installs = {"after": sys.executable}
    if Path(args.base).exists():
        installs["before"] = args.base
    else:
        print(f"no 'before' install at {args.base}: this install only", file=sys.stderr)
    rows = startup_rows(installs, args.repeats)
    first = [] if args.no_first_run else first_run_rows(installs, args.first_repeats)
    print(markdown(rows))
    if first:
        print()
        print(markdown(first))
    print(
        f"\n- after: {installs['after']}; before: {installs.get('before', '-')}; {os.cpu_count()} cores, "
        f"load {os.getloadavg()[0]:.1f}; start-up: best of {args.repeats} warm runs, interleaved; "
        f"first run: best of {args.first_repeats}, each in a fresh temporary directory and numba cache"
    )
    if args.json:
        args.json.write_text(json.dumps({"startup": rows, "first_run": first}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
