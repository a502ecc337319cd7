"""The benchmark suite: one command, one Markdown table.

    python -m tests.bench [--quick] [--large] [--out DIR]

(run from the repository root). It gathers the rows of the other benchmark
modules (``tests/bench/bench_*.py``, each with ``run(quick) -> list[dict]``;
missing ones are noted and skipped), adds its own rows (memory-bounded
distance matrices, the learn stage end to end, ``python -m lfd --help``), prints
one Markdown table and writes ``bench.md`` and ``bench.json`` into the output
directory (default ``outputs/bench/<timestamp>/``). Only measured numbers are
reported; nothing is extrapolated.

Every distance-matrix case runs in a fresh interpreter, because ``ru_maxrss``
is the peak of a whole process: ``python -m tests.bench.suite --case MODE N L DTW``
prints that case's row as JSON.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from datetime import datetime
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
OTHER_MODULES = ("bench_dtw", "bench_gmm", "bench_sim", "bench_online")  # then any other bench_*.py
# bench_*.py modules run on their own only: bench_compare needs a baseline, the others take minutes or
# measure one process from outside (fuzz: 100,000 cases; load: 10,000 tasks and files; startup; numba per CPU)
STANDALONE = ("bench_compare", "bench_fuzz", "bench_load", "bench_startup", "bench_numba_cpus", "bench_readers_memory")
FAST_DTW = ("numba", "dtaidistance", "tslearn")  # the first one registered is used
POURING = REPO.parent / "shared" / "data" / "robottasks9" / "pouring.npy"
Row = dict[str, Any]


# ---------------------------------------------------------------- distance matrices, one case per process
def run_case(mode: str, n: int, length: int, dtw_name: str) -> Row:
    """Time and peak memory of the (n, n, 7) matrices of n random walks of ``length`` samples.

    ``mode``: ``local`` (LocalCompute, blocks of 64), ``direct`` (``dtw.pairwise``, no blocks),
    ``dask`` (DaskCompute on a 2-process LocalCluster; memory is this client process only).
    """
    import numpy as np

    import lfd
    from tests.bench.measure import peak_mb

    rng = np.random.default_rng(0)
    series = [np.cumsum(rng.normal(scale=0.01, size=(length, 7)), axis=0) for _ in range(n)]
    dtw = lfd.create("dtw", dtw_name)
    dtw.pairwise(series[:3])  # JIT compilation and imports stay out of the measurement
    cluster = None
    if mode == "direct":
        call = lambda: dtw.pairwise(series)  # noqa: E731
    else:
        if mode == "dask":  # a cluster that outlives the warm-up, so that workers compile before timing
            from distributed import LocalCluster

            cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0")
        compute = lfd.create("compute", mode, **({"address": cluster.scheduler_address} if cluster else {}))
        compute.pairwise(dtw, series[:3])
        call = lambda: compute.pairwise(dtw, series)  # noqa: E731
    rss_before = peak_mb(reset=True)  # resident memory now: imports, inputs, warm-up
    tracemalloc.start()
    start = time.perf_counter()
    out = call()
    seconds = time.perf_counter() - start
    traced_peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    if cluster is not None:
        cluster.close()
    cells = n * (n - 1) / 2 * length * length * 7  # useful DP cells, the same for every mode
    return {
        "bench": "distances",
        "case": f"{mode} dtw={dtw_name} N={n} L={length}",
        "seconds": round(seconds, 3),
        "Gcells_per_s": round(cells / seconds / 1e9, 3),
        "inputs_MB": round(n * length * 7 * 8 / 2**20, 1),
        "output_MB": round(out.nbytes / 2**20, 1),
        "traced_peak_MB": round(traced_peak, 1),
        "rss_before_MB": round(rss_before, 1),
        "rss_peak_MB": round(peak_mb(), 1),
        "added_MB": round(peak_mb() - rss_before, 1),
        "note": "client process only" if mode == "dask" else "",
    }


def _subprocess_case(mode: str, n: int, length: int, dtw_name: str) -> Row:
    cmd = [sys.executable, "-m", "tests.bench.suite", "--case", mode, str(n), str(length), dtw_name]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"bench": "distances", "case": f"{mode} N={n} L={length}", "note": f"failed: {_error_line(proc)}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def distance_rows(quick: bool, large: bool) -> list[Row]:
    import lfd

    names = [name for name in FAST_DTW if name in lfd.available("dtw")]
    if not names:
        return [
            {
                "bench": "distances",
                "case": "skipped",
                "note": f"no fast DTW backend registered (one of {list(FAST_DTW)})",
            }
        ]
    n, length = (40, 200) if quick else (200, 1000)
    rows = [_subprocess_case(mode, n, length, names[0]) for mode in ("direct", "local", "dask")]
    _add_ratio(rows, "direct", "direct")
    if large:
        rows.append(_subprocess_case("local", 1000, 1000, names[0]))
    return rows


def _add_ratio(rows: list[Row], base_case: str, label: str) -> None:
    """Seconds relative to the row whose case starts with ``base_case``, in the same run (never across runs)."""
    base = next((r for r in rows if r["case"].startswith(base_case) and "seconds" in r), None)
    for row in rows:
        if base is not None and "seconds" in row:
            row["time_vs_" + label] = round(row["seconds"] / base["seconds"], 2)


def _error_line(proc: subprocess.CompletedProcess) -> str:
    """The line of a failed subprocess's output that says what went wrong."""
    lines = [line.strip() for line in (proc.stderr + "\n" + proc.stdout).splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith("Set the environment variable HYDRA_FULL_ERROR")]
    errors = [line for line in lines if re.search(r"error|could not|cannot|expected", line, re.IGNORECASE)]
    return (errors or lines or ["no output"])[-1]


# ---------------------------------------------------------------- the CLI, end to end
def _app_missing() -> bool:
    return importlib.util.find_spec("lfd.app") is None


LEARN_DTW = ("numba", "dtaidistance", "tslearn")


def learn_rows() -> list[Row]:
    """``python -m lfd stage=learn`` on RoboTasks9 pouring per DTW backend: warm processes timed whole.

    One warm-up process (imports cached, numba kernels on disk), then the median
    of 3 measured processes, each with ``figures=false``.
    """
    case = "python -m lfd stage=learn source=files (pouring.npy) figures=false"
    if _app_missing():
        return [{"bench": "learn", "case": case, "note": "skipped: lfd.app (the CLI) is not installed"}]
    if not POURING.exists():
        return [{"bench": "learn", "case": case, "note": f"skipped: {POURING} not found"}]
    import lfd

    rows: list[Row] = []
    for dtw in (name for name in LEARN_DTW if name in lfd.available("dtw")):
        rows.append(_learn_row(case, dtw))
    return rows


def _learn_row(case: str, dtw: str) -> Row:
    walls, in_process = [], []
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "LFD_HOME": str(Path(tmp) / "home")}
        for attempt in range(4):  # 0 is the warm-up
            run_dir = Path(tmp) / f"run{attempt}"
            cmd = [
                sys.executable,
                "-m",
                "lfd",
                "stage=learn",
                "source=files",
                f"source.path={POURING}",
                f"dtw={dtw}",
                "figures=false",
                f"hydra.run.dir={run_dir}",
            ]
            start = time.perf_counter()
            proc = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True)
            seconds = time.perf_counter() - start
            if proc.returncode != 0:
                return {
                    "bench": "learn",
                    "case": case,
                    "backend": dtw,
                    "note": f"failed (exit {proc.returncode}): {_error_line(proc)}",
                }
            if attempt:
                walls.append(seconds)
                in_process.append(json.loads((run_dir / "summary.json").read_text())["seconds"]["learn"])
    return {
        "bench": "learn",
        "case": case,
        "backend": dtw,
        "seconds": round(statistics.median(walls), 3),
        "seconds_max": round(max(walls), 3),
        "in_process_s": round(statistics.median(in_process), 3),
        "note": "whole warm process, median of 3; in_process_s = summary.json seconds.learn",
    }


def help_rows() -> list[Row]:
    """``python -m lfd --help`` beside a bare ``import lfd`` (best of 3 warm runs each)."""
    if _app_missing():
        return [
            {"bench": "startup", "case": "python -m lfd --help", "note": "skipped: lfd.app (the CLI) is not installed"}
        ]
    rows = []
    for case, args in (
        ("python -c 'import lfd'", ["-c", "import lfd"]),
        ("python -m lfd --help", ["-m", "lfd", "--help"]),
    ):
        times, status = [], 0
        for _ in range(4):  # the first run fills the bytecode caches and is dropped
            start = time.perf_counter()
            status = subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True).returncode
            times.append(time.perf_counter() - start)
        rows.append(
            {
                "bench": "startup",
                "case": case,
                "seconds": round(min(times[1:]), 3),
                "note": "best of 3 warm runs" + ("" if status == 0 else f"; exit status {status}"),
            }
        )
    _add_ratio(rows, "python -c", "import")
    return rows


# ---------------------------------------------------------------- the other modules and the report
def module_rows(quick: bool, wanted: set[str] | None = None) -> tuple[list[Row], list[str]]:
    """Rows of the other ``tests/bench/bench_<section>.py`` modules (all, or the ``wanted`` sections)."""
    rows: list[Row] = []
    notes: list[str] = []
    found = sorted(p.stem for p in Path(__file__).parent.glob("bench_*.py"))
    for name in [*OTHER_MODULES, *(n for n in found if n not in OTHER_MODULES and n not in STANDALONE)]:
        if wanted is not None and name.removeprefix("bench_") not in wanted:
            continue
        try:
            module = importlib.import_module(f"tests.bench.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"tests.bench.{name}":
                raise
            notes.append(f"tests/bench/{name}.py not present: skipped")
            continue
        try:
            rows += [{"bench": name.removeprefix("bench_"), **row} for row in module.run(quick)]
        except Exception as exc:  # one broken benchmark must not hide the others' figures
            notes.append(f"tests/bench/{name}.py failed: {type(exc).__name__}: {exc}")
    return rows, notes


def markdown(rows: list[Row], notes: list[str]) -> str:
    columns: list[str] = []
    for row in rows:
        columns += [key for key in row if key not in columns]
    if "note" in columns:  # notes read best last
        columns.append(columns.pop(columns.index("note")))
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key)) for key in columns) + " |")
    return "\n".join(lines + [""] + [f"- {note}" for note in notes]) + "\n"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value).replace("|", "\\|")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (a minute), for checking the suite")
    parser.add_argument("--large", action="store_true", help="also N=1000, L=1000 distance matrices (minutes)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default outputs/bench/<timestamp>)")
    parser.add_argument("--only", default="", help="comma-separated sections, e.g. distances,learn,startup,dtw")
    parser.add_argument("--case", nargs=4, metavar=("MODE", "N", "L", "DTW"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.case:
        mode, n, length, dtw_name = args.case
        print(json.dumps(run_case(mode, int(n), int(length), dtw_name)))
        return 0
    started = time.perf_counter()
    wanted = set(args.only.split(",")) if args.only else None
    rows, notes = module_rows(args.quick, wanted)
    own = {"distances": lambda: distance_rows(args.quick, args.large), "learn": learn_rows, "startup": help_rows}
    for section, make_rows in own.items():
        if wanted is None or section in wanted:
            rows += make_rows()
    out = args.out or REPO / "outputs" / "bench" / datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    text = markdown(rows, notes)
    meta = {
        "command": " ".join(["python", "-m", "tests.bench", *(sys.argv[1:] if argv is None else argv)]),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "quick": args.quick,
        "large": args.large,
        "suite_seconds": round(time.perf_counter() - started, 1),
    }
    (out / "bench.md").write_text(f"# lfd benchmarks\n\n`{meta['command']}` ({meta['cpus']} CPUs)\n\n{text}")
    (out / "bench.json").write_text(json.dumps({"meta": meta, "rows": rows, "notes": notes}, indent=2))
    print(text + f"\nwritten to {out / 'bench.md'} and bench.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
