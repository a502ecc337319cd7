"""Load: a library of 10,000 tasks, 100 versions of one task, 10,000 recording files, and MCAP bombs' peak memory.

Run: ``python -m tests.bench.bench_load [--quick]`` from the repository root (not part of
the test run; ``python -m tests.bench`` includes it too). Prints one Markdown table:

- matching a scene against a library of 10,000 tasks (each with 2-4 boxes at seeded
  random places on the table, plus the assembly task that the scene shows): the first
  match on a fresh connection (reads the shapes table) and later ones (cached candidates);
- one task name with 100 versions: add (per version), ``get`` of the active version and of
  an old one, ``activate``, and a match that must use the activated version;
- a folder of 10,000 small recording files (``save_recording``, 2 arms x 20 samples):
  listing it (``RecordingStore.files``) and loading it (``RecordingStore.load`` and
  ``lfd.load_recordings``);
- the peak resident memory (above what the process held before) while reading zstd
  chunk bombs of 1 GiB, against ``lfd.io.mcap.LIMITS["chunk_bytes"]``.

``--quick`` uses 1,000 tasks and 1,000 files; ``--unbounded`` adds mcap's own reader on the
first bomb, for comparison (it needs about 2 GiB). The machine's CPU comes from /proc/cpuinfo.
"""

from __future__ import annotations

import argparse
import gc
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from tests.bench.measure import best_of, peak_mb

Row = dict


def _cpu() -> str:
    try:
        line = next(x for x in Path("/proc/cpuinfo").read_text().splitlines() if x.startswith("model name"))
        return line.split(":", 1)[1].strip()
    except (OSError, StopIteration):
        import platform

        return platform.processor() or "unknown CPU"


def _sig(seconds: float) -> float:
    """Three significant digits."""
    return float(f"{seconds:.3g}")


def _per_call(fn, n: int = 50) -> float:
    """Mean seconds per call over ``n`` calls (for operations of microseconds, where one timing is noise)."""
    start = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - start) / n


def _timed(fn) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def library_rows(folder: Path, n_tasks: int) -> list[Row]:
    from lfd.io.library import TaskLibrary
    from lfd.online.matching import match
    from tests.online import synthetic_task as synth

    rng = np.random.default_rng(0)
    path = folder / "tasks.sqlite"
    sizes = list(synth.SIZES)
    with TaskLibrary(path) as lib:
        start = time.perf_counter()
        for i in range(n_tasks - 1):
            boxes = [
                synth.box(sizes[k % 3], rng.uniform([0.3, -0.6], [1.0, 0.6]), rng.uniform(0, np.pi))
                for k in range(int(rng.integers(2, 5)))
            ]
            lib.add(synth.simple_task(f"task-{i:05d}", boxes))
        build = time.perf_counter() - start
        lib.add(synth.task(seed=0))
    scene = synth.scene(0.02, seed=3)
    with TaskLibrary(path) as lib:
        first, result = _timed(lambda: match(lib, scene))
        warm = _per_call(lambda: match(lib, scene), 20)
        candidates = _per_call(lambda: lib.candidates())
    assert result.task == "assembly", result.task
    note = f"{n_tasks} task names, {path.stat().st_size / 1e6:.0f} MB file"
    return [
        {"case": f"library of {n_tasks} tasks: add one task", "seconds": _sig(build / (n_tasks - 1)), "note": note},
        {"case": f"match against {n_tasks} tasks, first call", "seconds": _sig(first), "note": note},
        {"case": f"match against {n_tasks} tasks, later calls", "seconds": _sig(warm), "note": "candidates cached"},
        {"case": f"candidates() of {n_tasks} tasks, cached", "seconds": _sig(candidates), "note": note},
    ]


def versions_rows(folder: Path, n_versions: int = 100) -> list[Row]:
    from lfd.io.library import TaskLibrary
    from lfd.online.matching import match
    from tests.online import synthetic_task as synth

    path = folder / "versions.sqlite"
    task = synth.task(seed=0)
    with TaskLibrary(path) as lib:
        add, _ = _timed(lambda: [lib.add(task, activate=v % 2 == 0) for v in range(n_versions)])
        assert lib.versions("assembly") == list(range(1, n_versions + 1))
        get_active = _per_call(lambda: lib.get("assembly"))
        get_old = _per_call(lambda: lib.get("assembly", 3))
        activate = _per_call(lambda: lib.activate("assembly", 42))
    scene = synth.scene(0.02, seed=3)
    with TaskLibrary(path) as lib:
        first, result = _timed(lambda: match(lib, scene))
        warm = _per_call(lambda: match(lib, scene))
        listing = _per_call(lambda: lib.list())
    assert (result.task, result.version) == ("assembly", 42), (result.task, result.version)
    note = f"one name, {n_versions} versions (every other one stored without activating)"
    return [
        {"case": f"{n_versions} versions: add one version", "seconds": _sig(add / n_versions), "note": note},
        {"case": f"{n_versions} versions: get the active one", "seconds": _sig(get_active), "note": note},
        {"case": f"{n_versions} versions: get version 3", "seconds": _sig(get_old), "note": note},
        {"case": f"{n_versions} versions: activate", "seconds": _sig(activate), "note": note},
        {"case": f"{n_versions} versions: match (uses v42, the active)", "seconds": _sig(first), "note": "first"},
        {"case": f"{n_versions} versions: match, later calls", "seconds": _sig(warm), "note": "cached"},
        {"case": f"{n_versions} versions: list", "seconds": _sig(listing), "note": note},
    ]


def recordings_rows(folder: Path, n_files: int) -> list[Row]:
    import lfd
    from lfd.io.recordings import save_recording
    from lfd.io.store import RecordingStore
    from tests.io.helpers import make_recording

    store = RecordingStore(folder / "store")
    store.path.mkdir()
    templates = [make_recording(seed, n=20) for seed in range(20)]
    write, _ = _timed(
        lambda: [save_recording(templates[i % 20], store.path / f"rec-{i + 1:06d}-demo.mcap") for i in range(n_files)]
    )
    size = sum(p.stat().st_size for p in store.files())
    listing = best_of(lambda: store.files(), repeats=3)
    load, recs = _timed(store.load)
    assert len(recs) == n_files and not store.skipped
    del recs
    gc.collect()
    load_api, recs = _timed(lambda: lfd.load_recordings(store.path))
    assert len(recs) == n_files
    note = f"{n_files} files, {size / 1e6:.0f} MB, 2 arms x 20 samples each"
    per = f"{1e3 * load / n_files:.2f} ms per file"
    return [
        {"case": f"{n_files} recording files: write (save_recording)", "seconds": _sig(write), "note": note},
        {"case": f"{n_files} recording files: list", "seconds": _sig(listing), "note": note},
        {"case": f"{n_files} recording files: RecordingStore.load", "seconds": _sig(load), "note": per},
        {"case": f"{n_files} recording files: lfd.load_recordings", "seconds": _sig(load_api), "note": note},
    ]


def bomb_rows(folder: Path, unbounded: bool = False) -> list[Row]:
    from lfd.io.mcap import LIMITS, scan
    from tests.io import forge

    limit = LIMITS["chunk_bytes"]
    gib = 1 << 30
    cases = [
        ("zstd bomb 1 GiB, chunk declares 1 GiB", forge.zstd_zeros(gib), gib, "zstd"),
        ("zstd bomb 1 GiB, chunk declares the limit", forge.zstd_zeros(gib), limit, "zstd"),
        (
            "zstd bomb 1 GiB of unknown size, chunk declares the limit",
            forge.zstd_zeros(gib, sized=False),
            limit,
            "zstd",
        ),
        ("lz4 bomb 1 GiB, chunk declares the limit", forge.lz4_zeros(gib), limit, "lz4"),
        ("lz4 bomb 1 GiB of unknown size, chunk declares the limit", forge.lz4_zeros(gib, sized=False), limit, "lz4"),
    ]
    rows = []
    for case, data, declared, compression in cases:
        path = forge.chunk_file(folder / "bomb.mcap", data, declared, compression)
        del data
        gc.collect()
        before = peak_mb(reset=True)
        seconds, contents = _timed(lambda p=path: scan(p))
        peak = peak_mb() - before
        assert not contents.complete
        rows.append(
            {
                "case": f"read {case}",
                "seconds": _sig(seconds),
                "peak_MiB": round(peak, 1),
                "limit_MiB": limit // 2**20,
                "note": f"{path.stat().st_size / 1e3:.0f} KB file; refused: {contents.problem[:70]}",
            }
        )
        path.unlink()
    if unbounded:  # what lfd did before: mcap's own reader inflating the first bomb (parsing it would take minutes)
        from mcap.records import Chunk
        from mcap.stream_reader import StreamReader, get_chunk_data_stream

        path = forge.chunk_file(folder / "bomb.mcap", forge.zstd_zeros(gib), gib)
        gc.collect()
        before = peak_mb(reset=True)
        with open(path, "rb") as f:
            chunk = next(r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk))
            seconds, _ = _timed(lambda: get_chunk_data_stream(chunk, validate_crc=True))
        rows.append(
            {
                "case": "read zstd bomb 1 GiB with mcap's StreamReader (lfd before)",
                "seconds": _sig(seconds),
                "peak_MiB": round(peak_mb() - before, 1),
                "limit_MiB": limit // 2**20,
                "note": "unbounded: inflates everything the frame declares",
            }
        )
    return rows


def run(quick: bool = False, unbounded: bool = False) -> list[Row]:
    from scipy.optimize import linear_sum_assignment  # noqa: F401 - imported once, outside every measurement

    n = 1_000 if quick else 10_000
    folder = Path(tempfile.mkdtemp(prefix="lfd-bench-load-"))
    try:
        return [
            *bomb_rows(folder, unbounded),
            *versions_rows(folder),
            *library_rows(folder, n),
            *recordings_rows(folder, n),
        ]
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1,000 tasks and files instead of 10,000")
    parser.add_argument("--unbounded", action="store_true", help="also read a bomb with mcap's own reader (2 GiB)")
    args = parser.parse_args(argv)
    from tests.bench.suite import markdown

    start = time.perf_counter()
    rows = run(quick=args.quick, unbounded=args.unbounded)
    print(f"CPU: {_cpu()}\n")
    print(markdown(rows, [f"total {time.perf_counter() - start:.0f} s"]))


if __name__ == "__main__":
    main()
