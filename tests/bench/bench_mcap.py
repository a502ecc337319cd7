"""Benchmark of recording files and the run log (not part of the test run).

Run: ``python -m tests.bench.bench_mcap`` from the repository root.
Prints seconds per operation for a simulator-sized recording (2 arms x 4000 samples,
7 joints, 3 objects) and compares with an ``np.savez`` baseline that stores the
same exact arrays but nothing Foxglove can show.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from lfd.app.runlog.log import RunLog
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

    t_runlog = best_of(runlog, repeats=2)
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
        {"case": "run log of the load step, 5 recordings", "seconds": round(t_runlog, 4), "note": what},
    ]


def main() -> None:
    for row in run():
        print(row)


if __name__ == "__main__":
    main()
