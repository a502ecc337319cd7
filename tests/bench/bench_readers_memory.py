"""Peak memory of the files source's readers on "bomb" files (not part of the test run).

Run: ``python -m tests.bench.bench_readers_memory [--quick] [--before REV]`` from the repository root.

Each case runs in a fresh Python process that imports lfd, numpy and scipy, resets its
resident-memory high-water mark (``VmHWM``, Linux), then loads one file through
``source=files``. The table gives the growth of peak RSS over that baseline beside the bound
(``lfd_files.limits.MAX_ARRAY_BYTES``; ``--quick`` lowers it to 32 MiB with
``LFD_FILES_MAX_BYTES`` and uses 64 MiB bombs). Two ``unbounded:`` rows show the plain
``np.load`` / ``scipy.io.loadmat`` calls on the same bombs; ``--before REV`` adds, for every
case, a row for the ``lfd_files`` plugin of git revision ``REV`` (extracted with ``git archive``
into a temporary folder and put first on ``PYTHONPATH``), e.g. ``--before c5c85f2``, the
revision before issue 9's reader work.

The bombs are those of issue 9: a 522 KB ``.npz`` whose member inflates to 512 MiB, and
the same in a ``.mat`` file; plus forged headers, an archive of members each under the
bound but over it together, a CSV line of 64 MiB, and a genuine file just under the bound
(which loads: its row shows what a run holds for the largest file it accepts).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lfd_files import limits
from tests.plugins.lfd_files.bombs import mat_bomb, npy_forged, npz_bomb, npz_forged, npz_many

_MB = 2**20
_CHILD = """
import json, sys, time
import numpy as np, scipy.io
import lfd
from lfd.errors import LfdError
from tests.bench.measure import peak_mb
kind, path = sys.argv[1], sys.argv[2]
lfd.available("source")  # plugins loaded before the baseline
base = peak_mb(reset=True)
start = time.perf_counter()
try:
    if kind == "source":
        n = len(lfd.create("source", "files", path=path).load())
        outcome = f"loaded {n} recording(s)"
    elif kind == "np.load":
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k], dtype=np.float64) for k in z.files}
        outcome = "loaded " + ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
    else:
        s = scipy.io.loadmat(path)
        outcome = "loaded " + ", ".join(k for k in s if not k.startswith("__"))
except LfdError as exc:
    outcome = "refused: " + str(exc)[:160]
except MemoryError:
    outcome = "MemoryError"
print(json.dumps({"base": base, "peak": peak_mb(), "seconds": time.perf_counter() - start, "outcome": outcome}))
"""


def _measure(kind: str, path: Path, env: dict[str, str] | None = None) -> dict:
    import os

    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, kind, str(path)],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **(env or {})},
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _cases(folder: Path, quick: bool) -> list[tuple[str, Path, int]]:
    """``(case, path, declared bytes)``; the files are written into ``folder``."""
    big = (64 if quick else 512) * _MB
    mib = f"{big // _MB} MiB"
    tud_extra = {"training_ori": np.tile([1.0, 0, 0, 0], (10, 1))}
    line = folder / "one_line.csv"
    with open(line, "w") as fh:  # numbers and no line break
        chunk = "0.5," * (_MB // 4)
        for _ in range(8 if quick else 64):
            fh.write(chunk)
    many, each = 8, (8 if quick else 48) * _MB
    good = folder / "good.npy"
    n = int(0.78 * (32 * _MB if quick else limits.MAX_ARRAY_BYTES)) // (8 * 7 * 10)
    s = np.linspace(0.0, 1.0, n)
    stack = np.empty((10, n, 7))
    stack[..., 0], stack[..., 1], stack[..., 2] = 0.4 + 0.1 * s, 0.2 * s, 0.3
    stack[..., 3:] = (0.0, 0.0, 0.0, 1.0)
    np.save(good, stack)
    del stack
    return [
        (f"npz bomb: member inflates to {mib}", npz_bomb(folder / "bomb.npz", big), big),
        (
            f"npz bomb: tud_franka training_traj of {mib}",
            npz_bomb(folder / "tud.npz", big, "training_traj", tud_extra),
            big,
        ),
        ("npz forged header: 112 GiB declared", npz_forged(folder / "forged.npz", (2**31, 7)), 2**31 * 56),
        (f"npz of {many} members of {each // _MB} MiB", npz_many(folder / "many.npz", many, each), many * each),
        ("npy forged header: 10^12 values declared", npy_forged(folder / "forged.npy", (10**12 // 7, 7)), 8 * 10**12),
        (f"mat bomb: struct s inflates to {mib}", mat_bomb(folder / "bomb.mat", big), big),
        (f"mat bomb: another layout (x, {mib})", mat_bomb(folder / "other.mat", big, name="x"), big),
        (f"csv: one line of {line.stat().st_size // _MB} MiB", line, line.stat().st_size),
        ("genuine npy at 78% of the bound (loads)", good, good.stat().st_size),
    ]


def _old_plugin(rev: str, folder: Path) -> Path:
    """``plugins/lfd_files`` of git revision ``rev``, extracted under ``folder``; returns the plugins folder."""
    archive = subprocess.run(["git", "archive", rev, "plugins/lfd_files"], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder / "plugins"


def run(quick: bool = False, before: str | None = None) -> list[dict]:
    """One row per case and reader: sizes, outcome and peak-RSS growth of a fresh process loading the file."""
    import os

    rows = []
    env = {limits.ENV: str(32 * _MB)} if quick else {}
    limit = 32 * _MB if quick else limits.MAX_ARRAY_BYTES
    with tempfile.TemporaryDirectory(prefix="lfd-bench-bombs-") as tmp:
        readers: list[tuple[str, str, dict[str, str] | None]] = [("source", "lfd_files", env)]
        if before:
            pythonpath = f"{_old_plugin(before, Path(tmp))}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"
            readers.append(("source", f"lfd_files @ {before}", {**env, "PYTHONPATH": pythonpath}))
        cases = _cases(Path(tmp), quick)
        plain = [("np.load", "unbounded: np.load", None, cases[0]), ("loadmat", "unbounded: loadmat", None, cases[5])]
        jobs = [(k, name, e, case) for case in cases for k, name, e in readers] + plain
        for kind, reader, job_env, (case, path, declared) in jobs:
            start = time.perf_counter()
            got = _measure(kind, path, job_env)
            rows.append(
                {
                    "case": case,
                    "reader": reader,
                    "on_disk_kib": round(path.stat().st_size / 1024, 1),
                    "declared_mib": round(declared / _MB, 1),
                    "limit_mib": round(limit / _MB, 1) if reader == "lfd_files" else None,
                    "rss_base_mib": round(got["base"], 1),
                    "rss_growth_mib": round(got["peak"] - got["base"], 1),
                    "seconds": round(got["seconds"], 3),
                    "wall_seconds": round(time.perf_counter() - start, 2),
                    "outcome": got["outcome"],
                }
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64 MiB bombs against a 32 MiB bound")
    parser.add_argument("--before", metavar="REV", help="also run the lfd_files plugin of this git revision")
    args = parser.parse_args()
    rows = run(args.quick, args.before)
    print("| case | reader | on disk KiB | declared MiB | bound MiB | peak RSS growth MiB | s | outcome |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        bound = "-" if r["limit_mib"] is None else r["limit_mib"]
        print(
            f"| {r['case']} | {r['reader']} | {r['on_disk_kib']} | {r['declared_mib']} | {bound} | "
            f"{r['rss_growth_mib']} | {r['seconds']} | {r['outcome'][:100]} |"
        )


if __name__ == "__main__":
    main()
