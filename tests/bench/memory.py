"""Peak resident memory of the current process, measurable from a chosen moment on (Linux)."""

from __future__ import annotations

from pathlib import Path


def peak_mb(reset: bool = False) -> float:
    """Peak resident memory of this process in MiB (``VmHWM``); ``reset=True`` restarts it from now.

    ``ru_maxrss`` cannot be used: a child process starts with its parent's high-water mark.
    """
    status = Path("/proc/self/status")
    if reset:
        Path("/proc/self/clear_refs").write_text("5")  # Linux >= 4.0: VmHWM := current RSS
    line = next(x for x in status.read_text().splitlines() if x.startswith("VmHWM:"))
    return int(line.split()[1]) / 1024
