"""Benchmark: the DTW backends side by side in one run.

Run from the repository root::

    python -m tests.bench.bench_dtw            # N = 9 and N = 50, codegen variants, JIT cost
    python -m tests.bench.bench_dtw --quick    # N = 9 and the L = 1000 path only

Pairwise distances (cost="squared"): N random walks of 7 dimensions, L = 1000
(N = 9) or L drawn in 800..1200 (N = 50), seed 0. ``cells`` = sum over pairs
i < j of n_i * n_j * 7; ``Gcells_per_s`` = cells / seconds / 1e9;
``speed_vs_dtaidistance`` = dtaidistance-parallel seconds / seconds, measured in the
same run. Fast cases are best of 3. Rows:

- ``numba``: the plugin (8 lanes, strips of 4 rows, prange over pairs, SLP + 512-bit);
- ``numba, SLP 256-bit`` / ``numba, default flags``: uncached copies of the same kernel
  compiled without the 512-bit preference / without SLP either (full run only);
- ``plain numba prange``: 1-D DTW per dimension, prange over pairs (defined below);
- ``dtaidistance parallel`` / ``serial``: its C library (OpenMP on / off);
- ``tslearn``: ``cdist_dtw`` per dimension (N = 9 only: too slow beyond).

Path rows: ``path(a, b)`` for L = 1000 and L = 20000, in a fresh process each,
with the peak resident memory it added (Linux ``VmHWM``, reset just before the call).
JIT rows: the first ``pairwise`` + ``path`` call in a process with an empty
numba cache, then in a second process with the cache it left.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit, prange

import lfd
from tests.bench.measure import peak_mb

REPO = Path(__file__).resolve().parents[2]
Row = dict[str, Any]


# ----------------------------------------------------------------- the plain numba baseline
@njit(cache=True)
def _dtw_1d(a, b, buf):
    m = b.shape[0]
    buf[0] = 0.0
    buf[1 : m + 1] = np.inf
    for i in range(a.shape[0]):
        diag = buf[0]
        buf[0] = np.inf
        left = np.inf
        for j in range(m):
            d = a[i] - b[j]
            left = d * d + min(diag, buf[j + 1], left)
            diag = buf[j + 1]
            buf[j + 1] = left
    return buf[m]


@njit(parallel=True, cache=True)
def plain_pairs(series_t, starts, stops, pi, pj, out):
    """1-D squared DTW per dimension; ``series_t`` (D, T) stacked along T; prange over pairs."""
    longest = np.max(stops - starts)
    for p in prange(pi.shape[0]):
        buf = np.empty(longest + 1)
        for d in range(series_t.shape[0]):
            a = series_t[d, starts[pi[p]] : stops[pi[p]]]
            b = series_t[d, starts[pj[p]] : stops[pj[p]]]
            out[p, d] = np.sqrt(_dtw_1d(a, b, buf))


def plain_pairwise(series: list[np.ndarray]) -> np.ndarray:
    lengths = np.array([len(s) for s in series])
    stops = np.cumsum(lengths)
    pi, pj = np.triu_indices(len(series), 1)
    out = np.empty((len(pi), series[0].shape[1]))
    plain_pairs(np.ascontiguousarray(np.concatenate(series).T), stops - lengths, stops, pi, pj, out)
    return out


# ----------------------------------------------------------------- the contenders
def walks(n: int, low: int, high: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(scale=0.01, size=(int(k), 7)), axis=0) for k in rng.integers(low, high + 1, n)]


def _numba_variant(wide: bool, slp: bool) -> Callable[[list[np.ndarray]], np.ndarray]:
    """An uncached copy of the plugin's squared kernel compiled with other codegen settings."""
    from lfd_numba import _codegen, _lanes
    from lfd_numba.stage import pack_lanes

    kernel = _lanes.uncached_copy("squared")

    def run(series: list[np.ndarray]) -> np.ndarray:
        X, starts, stops = pack_lanes(series)
        pi, pj = (k.astype(np.int64) for k in np.triu_indices(len(series), 1))
        out = np.empty((len(pi), 8))
        saved = _codegen.WIDE_VECTORS, _codegen.SLP
        _codegen.WIDE_VECTORS, _codegen.SLP = wide, slp
        try:
            with _codegen.vectorising_compiler():
                kernel(X, starts, stops, pi, pj, out)
        finally:
            _codegen.WIDE_VECTORS, _codegen.SLP = saved
        return out

    return run


def _dtaidistance(parallel: bool) -> Callable[[list[np.ndarray]], np.ndarray]:
    dtw = lfd.create("dtw", "dtaidistance", parallel=parallel)
    return dtw.pairwise


def _load() -> str:
    """The machine's 1-minute load average: figures measured on a busy machine are lower."""
    return f"load {os.getloadavg()[0]:.1f}"


def pairwise_rows(n: int, low: int, high: int, full: bool) -> list[Row]:
    series = walks(n, low, high)
    lengths = np.array([len(s) for s in series])
    iu = np.triu_indices(n, 1)
    cells = float((lengths[iu[0]] * lengths[iu[1]]).sum() * 7)
    contenders: list[tuple[str, Callable[..., Any], int]] = [
        ("numba", lfd.create("dtw", "numba").pairwise, 5),
        ("plain numba prange", plain_pairwise, 3 if n < 20 else 1),
        ("dtaidistance parallel", _dtaidistance(True), 3 if n < 20 else 1),
    ]
    if full:
        contenders[1:1] = [
            ("numba, SLP 256-bit", _numba_variant(False, True), 5),
            ("numba, default flags", _numba_variant(False, False), 5),
        ]
        contenders.append(("dtaidistance serial", _dtaidistance(False), 1))
    if n <= 10:
        contenders.append(("tslearn", lfd.create("dtw", "tslearn").pairwise, 1))
    for _, fn, _ in contenders:
        fn(series[:2])  # imports and JIT stay out of the measurement
    best = {name: np.inf for name, _, _ in contenders}
    for round_ in range(max(r for _, _, r in contenders)):  # interleaved: all share the machine's state
        for name, fn, repeats in contenders:
            if round_ < repeats:
                start = time.perf_counter()
                fn(series)
                best[name] = min(best[name], time.perf_counter() - start)
    case = f"pairwise N={n} L={low}..{high}" if low != high else f"pairwise N={n} L={low}"
    rows = [
        {
            "case": case,
            "backend": name,
            "seconds": round(best[name], 4),
            "Gcells_per_s": round(cells / best[name] / 1e9, 3),
            "note": _load(),
        }
        for name, _, _ in contenders
    ]
    ref = next(r["seconds"] for r in rows if r["backend"] == "dtaidistance parallel")
    for r in rows:
        r["speed_vs_dtaidistance"] = round(ref / r["seconds"], 2)
    return rows


# ----------------------------------------------------------------- path and JIT: one fresh process each
def path_case(length: int, backend: str) -> Row:
    """Time and added peak memory of one ``path`` call (meant for a fresh process)."""
    a, b = walks(2, length, length, seed=1)
    dtw = lfd.create("dtw", backend)
    dtw.path(a[:50], b[:60])  # imports and JIT
    before = peak_mb(reset=True)  # resident now: a compilation peak must not hide the call's memory
    start = time.perf_counter()
    p = dtw.path(a, b)
    seconds = time.perf_counter() - start
    return {
        "case": f"path L={length}",
        "backend": backend,
        "seconds": round(seconds, 4),
        "Mcells_per_s": round(length * length / seconds / 1e6, 1),
        "peak_MB": round(peak_mb() - before, 1),
        "note": f"P={len(p)}; a float64 matrix would be {(length + 1) ** 2 * 8 / 2**20:.0f} MB; {_load()}",
    }


def jit_case() -> Row:
    """Seconds of the first pairwise + path calls of both costs, numba import included."""
    start = time.perf_counter()
    import lfd_numba._lanes  # noqa: F401  (numba import counted)

    series = walks(3, 20, 30)
    for cost in ("squared", "absolute"):
        dtw = lfd.create("dtw", "numba", cost=cost)
        dtw.pairwise(series)
        dtw.path(series[0], series[1])
    return {"seconds": round(time.perf_counter() - start, 3)}


def _in_fresh_process(call: str, env: dict[str, str] | None = None) -> Row:
    code = f"import json, tests.bench.bench_dtw as b; print(json.dumps(b.{call}))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def jit_rows() -> list[Row]:
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = _in_fresh_process("jit_case()", env)
        warm = _in_fresh_process("jit_case()", env)
    return [
        {
            "case": "numba first use (4 kernels)",
            "backend": "numba",
            "seconds": cold["seconds"],
            "note": "empty cache: compiles",
        },
        {
            "case": "numba first use (4 kernels)",
            "backend": "numba",
            "seconds": warm["seconds"],
            "note": "second process: loads the cache (numba import included)",
        },
    ]


def run(quick: bool) -> list[Row]:
    """All rows (see the module docstring); ``quick`` keeps N = 9 and the L = 1000 path."""
    rows = pairwise_rows(9, 1000, 1000, full=not quick)
    if not quick:
        rows += pairwise_rows(50, 800, 1200, full=True)
    lengths = (1000,) if quick else (1000, 20000)
    for length in lengths:
        rows.append(_in_fresh_process(f"path_case({length}, 'numba')"))
    rows.append(_in_fresh_process("path_case(1000, 'dtaidistance')"))
    if not quick:
        rows += jit_rows()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only")
    rows = run(parser.parse_args().quick)
    keys = ["case", "backend", "seconds", "Gcells_per_s", "speed_vs_dtaidistance", "Mcells_per_s", "peak_MB", "note"]
    print("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r.get(k, "")) for k in keys) + " |")


if __name__ == "__main__":
    main()
