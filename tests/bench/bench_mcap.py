"""Benchmark of recording files and the run log (not part of the test run).

Run: ``python -m tests.bench.bench_mcap`` from the repository root.
Prints seconds per operation for a simulator-sized recording (2 arms x 4000 samples,
7 joints, 3 objects) and compares with an ``np.savez`` baseline that stores the
same exact arrays but nothing Foxglove can show.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np

from lfd.app.runlog.log import RunLog
from lfd.io import foxglove, mcap_writer
from lfd.io.recordings import read_recording, save_recording
from lfd.io.store import RecordingStore
from tests.bench.measure import best_of
from tests.io.helpers import make_recording


def run(quick: bool = False) -> list[dict]:
    """Rows: writing and reading one recording file beside ``np.savez``/``np.load`` of the same arrays."""
    rec = make_recording(0, n=1000 if quick else 4000)
    folder = Path(tempfile.mkdtemp(prefix="lfd-bench-"))
    counter = iter(range(10**6))

    def savez() -> None:
        arrays = {f"{a}_{f}": getattr(s, f) for a, s in rec.arms.items() for f in ("t", "pose", "gripper")}
        np.savez(folder / f"b{next(counter)}.npz", **arrays)

    path = save_recording(rec, folder / "one.mcap")
    t_write = best_of(lambda: save_recording(rec, folder / f"w{next(counter)}.mcap"))
    t_read = best_of(lambda: read_recording(path))
    t_savez = best_of(savez)
    base = next(folder.glob("b*.npz"))
    t_loadz = best_of(lambda: dict(np.load(base, allow_pickle=False)))
    store = RecordingStore(folder / "store")
    t_append = best_of(lambda: store.append([rec]))

    def runlog() -> None:
        with RunLog(folder / f"run{next(counter)}.mcap") as log:
            log.lfd_step_start(step="load", inputs={})
            log.lfd_step_end(step="load", inputs={}, outputs={"recordings": [rec] * 5})

    t_runlog = best_of(runlog, repeats=3)
    with _before_pr24():
        t_runlog_before = best_of(runlog, repeats=3)
    samples = sum(len(s) for s in rec.arms.values())
    what = f"{len(rec.arms)} arms x {samples // len(rec.arms)} samples, {path.stat().st_size / 1e6:.2f} MB file"
    return [
        {
            "case": "save_recording",
            "seconds": round(t_write, 4),
            "time_vs_savez": round(t_write / t_savez, 1),
            "note": what,
        },
        {
            "case": "read_recording",
            "seconds": round(t_read, 4),
            "time_vs_load": round(t_read / t_loadz, 1),
            "note": what,
        },
        {"case": "RecordingStore.append", "seconds": round(t_append, 4), "note": what},
        {
            "case": "run log of the load step, 5 recordings",
            "seconds": round(t_runlog, 4),
            "time_vs_before": round(t_runlog / t_runlog_before, 2),
            "note": what,
        },
        {
            "case": "the same, encoded as before issue 24 (path as dicts, every number walked)",
            "seconds": round(t_runlog_before, 4),
            "note": "the same bytes",
        },
    ]


def _shift_stamps_before(message: Any, origin_ns: int) -> Any:
    """lfd.io.mcap_writer.shift_stamps before issue 24: one call per value, numbers included."""
    if isinstance(message, dict):
        out = {}
        for key, value in message.items():
            if key == "timestamp" and isinstance(value, dict) and set(value) == {"sec", "nsec"}:
                sec, nsec = divmod(int(value["sec"]) * 1_000_000_000 + int(value["nsec"]) + origin_ns, 1_000_000_000)
                out[key] = {"sec": sec, "nsec": nsec}
            else:
                out[key] = _shift_stamps_before(value, origin_ns)
        return out
    if isinstance(message, list):
        return [_shift_stamps_before(v, origin_ns) for v in message]
    return message


@contextlib.contextmanager
def _before_pr24() -> Iterator[None]:
    """The run log's encoding before issue 24, side by side in one run: the path built as dicts, walked
    whole by the stamp shift and written by ``json.dumps`` (the bytes are the same)."""

    def path_before(t: float, poses: np.ndarray, frame: str = foxglove.FRAME, origin_ns: int = 0) -> bytes:
        message = _shift_stamps_before(foxglove.poses_in_frame(t, poses, frame), origin_ns)
        return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()

    with (
        mock.patch.object(foxglove, "poses_in_frame_encoded", path_before),
        mock.patch.object(mcap_writer, "shift_stamps", _shift_stamps_before),
    ):
        yield


def main() -> None:
    for row in run():
        print(row)


if __name__ == "__main__":
    main()
