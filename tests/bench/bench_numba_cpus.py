"""Benchmark: the numba kernels on this CPU and on an AVX2-only target, side by side.

Run from the repository root::

    python -m tests.bench.bench_numba_cpus             # 5 interleaved rounds per target
    python -m tests.bench.bench_numba_cpus --rounds 9 --json numba_cpus.json

Each target is a fresh process with numba's ``NUMBA_CPU_NAME`` / ``NUMBA_CPU_FEATURES``:

- ``native``: what numba compiles for here (the host CPU);
- ``znver3, AVX2``: an AMD Zen 3 EPYC's instruction set: this host's features with
  every AVX-512 (and AMX, AVX10) feature off, tuned for ``znver3``;
- ``haswell defaults``: ``NUMBA_CPU_NAME=haswell NUMBA_CPU_FEATURES=""`` (LLVM's
  feature set of that model: AVX2, FMA, no AVX-512).

The input is paper-sized: RoboTasks9 ``pouring.npy`` (9 demonstrations x 1000
samples x 7, from ``../shared/data``; random walks of the same shape, seed 0,
where it is absent). Per target: the vector width of the lane kernel (its
``vminpd``/``vaddpd`` instructions on ``zmm`` = 512-bit or ``ymm`` = 256-bit
registers, in an uncached copy compiled in that process), the first call with
an empty numba cache (compile + run), then the best of ``--repeats`` calls of
``pairwise`` (36 pairs x 7 dimensions) and ``path`` (one 1000 x 1000 pair),
best over the rounds; the ratio is the target's time over native's. Every
target's distance matrix must equal native's to 1e-12 (the same float64
operations in any vector width). The rounds alternate the targets, so that a
busy machine slows all of them alike; the load average is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]
POURING = REPO.parent / "shared" / "data" / "robottasks9" / "pouring.npy"
Row = dict[str, Any]


def series() -> tuple[list[np.ndarray], str]:
    """The 9 demonstrations as 7-column arrays (their units and quaternion order do not change the work)."""
    if POURING.exists():
        demos = np.load(POURING)
        return [np.ascontiguousarray(d, dtype=np.float64) for d in demos], "RoboTasks9 pouring (9 x 1000 x 7)"
    rng = np.random.default_rng(0)
    return [np.cumsum(rng.normal(size=(1000, 7)), axis=0) for _ in range(9)], "random walks (9 x 1000 x 7, seed 0)"


def avx2_features() -> str:
    """This host's LLVM feature string with AVX-512, AMX and AVX10 off: an AVX2-only CPU of the same generation."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    for name in list(features):
        if name.startswith(("avx512", "amx", "avx10")):
            features[name] = False
    return features.flatten()


def targets() -> list[tuple[str, dict[str, str]]]:
    return [
        ("native", {}),
        ("znver3, AVX2", {"NUMBA_CPU_NAME": "znver3", "NUMBA_CPU_FEATURES": avx2_features()}),
        ("haswell defaults", {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": ""}),
    ]


# ----------------------------------------------------------------- one target, in its own process
def worker(repeats: int, inspect: bool, out: Path) -> Row:
    import time

    from numba.core import config

    import lfd
    from lfd_numba import _codegen, _lanes
    from lfd_numba.stage import pack_lanes

    data, _ = series()
    dtw = lfd.create("dtw", "numba")
    start = time.perf_counter()
    D = dtw.pairwise(data)
    dtw.path(data[0], data[1])
    row: Row = {"first_call_s": time.perf_counter() - start}
    np.save(out, D)
    for name, fn in (("pairwise_s", lambda: dtw.pairwise(data)), ("path_s", lambda: dtw.path(data[0], data[1]))):
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
        row[name] = min(times)
    if inspect:
        kernel = _lanes.uncached_copy("squared")
        X, starts, stops = pack_lanes(data[:2])
        with _codegen.vectorising_compiler():
            kernel(X, starts, stops, np.array([0]), np.array([1]), np.empty((1, 8)))
        asm = "\n".join(kernel.inspect_asm().values())
        counts = {w: asm.count(f"vminpd\t%{w}") + asm.count(f"vaddpd\t%{w}") for w in ("zmm", "ymm", "xmm")}
        row["vector_bits"] = 512 if counts["zmm"] else 256 if counts["ymm"] else 128 if counts["xmm"] else 64
        row["vector_ops"] = counts
    import llvmlite.binding as llvm

    row["cpu_name"] = config.CPU_NAME or llvm.get_host_cpu_name()  # type: ignore[attr-defined]  # set at run time
    row["threads"] = config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    return row


def _run_worker(env: dict[str, str], cache: Path, repeats: int, inspect: bool, out: Path) -> Row:
    args = [sys.executable, "-m", "tests.bench.bench_numba_cpus", "--worker", "--repeats", str(repeats)]
    args += ["--inspect"] * inspect + ["--out", str(out)]
    proc = subprocess.run(
        args,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "NUMBA_CACHE_DIR": str(cache), **env},
    )
    if proc.returncode != 0:
        raise SystemExit(f"worker failed ({proc.returncode}) with {env}:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def host_cpu() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines() if Path("/proc/cpuinfo").exists() else []:
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    import platform

    return platform.processor() or platform.machine()


def run(rounds: int, repeats: int) -> tuple[list[Row], list[str]]:
    chosen = targets()
    best: dict[str, Row] = {}
    with tempfile.TemporaryDirectory(prefix="lfd-bench-cpus-") as tmp:
        for round_ in range(rounds):
            for label, env in chosen:
                cache, out = Path(tmp) / label.replace(" ", "_").replace(",", ""), Path(tmp) / f"{label}-D.npy"
                row = _run_worker(env, cache, repeats, inspect=round_ == 0, out=out)
                print(f"  round {round_ + 1} {label}: pairwise {row['pairwise_s'] * 1e3:.1f} ms", file=sys.stderr)
                if label not in best:
                    best[label] = {**row, "D": np.load(out)}
                else:
                    for key in ("pairwise_s", "path_s"):
                        best[label][key] = min(best[label][key], row[key])
    native = best["native"]
    data, data_name = series()
    lengths = np.array([len(s) for s in data])
    iu = np.triu_indices(len(data), 1)
    cells = float((lengths[iu[0]] * lengths[iu[1]]).sum() * 7)
    rows = []
    for label, env in chosen:
        r = best[label]
        np.testing.assert_allclose(r["D"], native["D"], rtol=1e-12, atol=1e-12, err_msg=f"{label} differs from native")
        rows.append(
            {
                "target": label,
                "cpu_name": r["cpu_name"],
                "vector_bits": r["vector_bits"],
                "vector_ops": r["vector_ops"],
                "first_call_s": round(r["first_call_s"], 2),
                "pairwise_ms": round(r["pairwise_s"] * 1e3, 1),
                "Gcells_per_s": round(cells / r["pairwise_s"] / 1e9, 2),
                "pairwise_vs_native": round(r["pairwise_s"] / native["pairwise_s"], 2),
                "path_ms": round(r["path_s"] * 1e3, 1),
                "path_vs_native": round(r["path_s"] / native["path_s"], 2),
                "env": " ".join(f"{k}={v[:40] + '...' if len(v) > 40 else v!r}" for k, v in env.items()) or "-",
            }
        )
    notes = [
        f"host: {host_cpu()}, {os.cpu_count()} cores, numba threads {native['threads']}, load {os.getloadavg()[0]:.1f}",
        f"input: {data_name}; {rounds} interleaved rounds, best of {repeats} calls each; "
        "first_call_s: first pairwise + path with an empty numba cache (compilation included)",
        "every target's distances equal native's to 1e-12",
    ]
    return rows, notes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--json", type=Path, help="also write the rows and notes as JSON")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--inspect", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.repeats, args.inspect, args.out)))
        return 0
    rows, notes = run(args.rounds, args.repeats)
    keys = [k for k in rows[0] if k != "vector_ops"]
    print("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r[k]) for k in keys) + " |")
    print("\n".join(f"- {n}" for n in notes))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "notes": notes}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
