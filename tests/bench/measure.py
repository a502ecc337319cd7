"""What the benchmarks measure with: best-of timing, and peak resident memory from a chosen moment (Linux)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path


def best_of(fn: Callable[[], object], repeats: int = 3) -> float:
    """The shortest of ``repeats`` timed calls of ``fn``, in seconds (the least disturbed by the machine)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def peak_mb(reset: bool = False) -> float:
    """Peak resident memory of this process in MiB (``VmHWM``); ``reset=True`` restarts it from now.

    ``ru_maxrss`` cannot be used: a child process starts with its parent's high-water mark.
    """
    status = Path("/proc/self/status")
    if reset:
        Path("/proc/self/clear_refs").write_text("5")  # Linux >= 4.0: VmHWM := current RSS
    line = next(x for x in status.read_text().splitlines() if x.startswith("VmHWM:"))
    return int(line.split()[1]) / 1024
