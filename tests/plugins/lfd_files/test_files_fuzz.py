"""Generated broken files: a clear lfd error or a good load, never a raw traceback, a crash or a changed file.

Valid files of every layout are bit-flipped, truncated, overwritten and spliced with a seeded
generator. ``.mat`` cases run in a child process: scipy's reader dies with a segmentation fault on
some broken files (see :mod:`lfd_files.matcheck`), which would take pytest down with it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import lfd
from lfd.errors import LfdError
from tests.conftest import REPO

CASES = 150  # per seed file
GOOD = np.hstack([np.linspace([0.4, 0.0, 0.3], [0.5, 0.1, 0.2], 20), np.tile([0.0, 0.0, 0.0, 1.0], (20, 1))])


def seeds(folder: Path) -> dict[str, Path]:
    """One valid file per layout and compression."""
    np.save(folder / "stack.npy", np.stack([GOOD, GOOD]))
    np.savez(folder / "arrays.npz", a=GOOD, b=GOOD)
    w_first = GOOD[:, [0, 1, 2, 6, 3, 4, 5]]
    np.savez_compressed(folder / "last.npz", training_traj=w_first[:, :3], training_ori=w_first[:, 3:],
                        training_gripper=np.zeros((20, 1)))  # fmt: skip
    demos = np.zeros((1, 2), dtype=[("Data0", object), ("Frame", object)])
    for i in range(2):
        demos[0, i]["Data0"] = np.vstack([0.1 * np.arange(1, 21), w_first.T])
        demos[0, i]["Frame"] = {"t": np.arange(3.0), "name": "frame"}
    scipy.io.savemat(folder / "valve.mat", {"s": demos})
    scipy.io.savemat(folder / "valvez.mat", {"s": demos}, do_compression=True)
    rows = [",".join(map(str, [0.1 * k, *GOOD[k], k % 2])) for k in range(20)]
    (folder / "demo.csv").write_text("t,x,y,z,qx,qy,qz,qw,gripper\n" + "\n".join(rows) + "\n")
    return {p.suffix + "/" + p.stem: p for p in sorted(folder.iterdir())}


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    """One of: flip bits, truncate, overwrite a run, insert a run, duplicate a slice."""
    b = bytearray(data)
    op = int(rng.integers(5))
    j = int(rng.integers(len(b)))
    if op == 0:
        for _ in range(int(rng.integers(1, 8))):
            k = int(rng.integers(len(b)))
            b[k] ^= 1 << int(rng.integers(8))
    elif op == 1:
        del b[j:]
    elif op == 2:
        b[j : j + int(rng.integers(1, 32))] = rng.bytes(int(rng.integers(1, 32)))
    elif op == 3:
        b[j:j] = rng.bytes(int(rng.integers(1, 64)))
    else:
        b[j:j] = b[int(rng.integers(len(b))) :][: int(rng.integers(1, 256))]
    return bytes(b)


def outcomes(folder: Path, kinds: tuple[str, ...], seed: int) -> dict[str, int]:
    """Load every mutation of the seed files of ``kinds``; count ``ok`` and ``refused``; raise on anything else."""
    rng = np.random.default_rng(seed)
    counts = {"ok": 0, "refused": 0}
    for kind, path in seeds(folder).items():
        if not kind.startswith(kinds):
            continue
        data = path.read_bytes()
        target = folder / f"case{path.suffix}"
        for _ in range(CASES):
            broken = mutate(data, rng)
            target.write_bytes(broken)
            try:
                lfd.create("source", "files", path=str(target)).load()
                counts["ok"] += 1
            except LfdError:
                counts["refused"] += 1
            assert target.read_bytes() == broken, f"loading changed {target}"
    return counts


@pytest.mark.parametrize("kinds", [(".npy",), (".npz",), (".csv",)])
def test_broken_numpy_and_csv_files(tmp_path, kinds):
    with np.errstate(all="ignore"):  # the core's checks may warn on 1e300 values before refusing them
        counts = outcomes(tmp_path, kinds, seed=9)
    assert counts["refused"] > counts["ok"] and sum(counts.values()) == CASES * (2 if kinds == (".npz",) else 1)


def test_broken_mat_files_never_crash_the_process(tmp_path):
    code = (
        "import json, sys, numpy as np\n"
        "from pathlib import Path\n"
        "from tests.plugins.lfd_files.test_files_fuzz import outcomes\n"
        "with np.errstate(all='ignore'):\n"
        "    print(json.dumps(outcomes(Path(sys.argv[1]), ('.mat',), seed=9)))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, f"exit {proc.returncode} (-11 is a segmentation fault): {proc.stderr[-2000:]}"
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    assert sum(counts.values()) == 2 * CASES and counts["refused"] > counts["ok"]


@pytest.mark.parametrize("code", [0, 8, 10, 11, 14, 15, 19, 20, 41, 255])
def test_mat_data_of_no_matlab_type_is_refused_before_scipy_reads_it(tmp_path, code):
    demos = np.zeros((1, 1), dtype=[("Data0", object)])
    demos[0, 0]["Data0"] = np.vstack([0.1 * np.arange(1, 21), GOOD[:, [0, 1, 2, 6, 3, 4, 5]].T])
    scipy.io.savemat(tmp_path / "v.mat", {"s": demos})
    data = bytearray((tmp_path / "v.mat").read_bytes())
    at = data.index((9).to_bytes(4, "little") + (8 * 160).to_bytes(4, "little"))  # the miDOUBLE tag of Data0
    data[at] = code  # scipy 1.17 indexes a C array with this code: a segmentation fault
    (tmp_path / "v.mat").write_bytes(bytes(data))
    with pytest.raises(LfdError, match=rf"'.*v.mat' cannot be read as a MATLAB .mat file: .*data type {code}\b"):
        lfd.create("source", "files", path=str(tmp_path / "v.mat")).load()


def test_mat_nested_too_deep_is_refused(tmp_path):
    inner: object = np.ones((8, 20))
    for _ in range(40):  # cells within cells
        cell = np.empty((1, 1), dtype=object)
        cell[0, 0] = inner
        inner = cell
    demos = np.zeros((1, 1), dtype=[("Data0", object)])
    demos[0, 0]["Data0"] = inner
    scipy.io.savemat(tmp_path / "deep.mat", {"s": demos})
    with pytest.raises(LfdError, match=r"'.*deep.mat' cannot be read as a MATLAB .mat file: .*nest more than 32 deep"):
        lfd.create("source", "files", path=str(tmp_path / "deep.mat")).load()
