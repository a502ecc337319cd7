"""Memory bombs: files small on disk that inflate far beyond the bound are refused before they inflate.

The bound is lowered to 1 MiB here so that real bombs stay a few KiB on disk and fast to write;
``tracemalloc`` (which sees numpy's and zlib's buffers) checks that refusing one allocates far
less than the bomb would. ``tests/bench/bench_readers_memory.py`` measures the 512 MiB bombs of
issue 9 against the real bound, in resident memory.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from lfd.errors import DataError, ParameterError
from lfd_files import limits
from tests.plugins.lfd_files.bombs import mat_bomb, npz_bomb, npz_many
from tests.plugins.lfd_files.helpers import load

MIB = 2**20
BOUND = (
    r"Expected at most 1 MiB of samples per file \(lfd_files.limits.MAX_ARRAY_BYTES.*nothing was loaded.*"
    r"LFD_FILES_MAX_BYTES=<bytes>"
)
TUD_ORI = {"training_ori": np.tile([1.0, 0.0, 0.0, 0.0], (10, 1))}


@pytest.fixture(autouse=True)
def one_mib_bound(monkeypatch):
    monkeypatch.delenv(limits.ENV, raising=False)
    monkeypatch.setattr(limits, "MAX_ARRAY_BYTES", MIB)


def refused_within(path, text: str, budget: int = MIB // 2, **params) -> None:
    """``path`` is refused with ``text`` while Python allocates less than ``budget`` bytes at its peak.

    A first, untraced call imports what the readers import on first use.
    """
    with pytest.raises(DataError, match=text):
        load(path, **params)
    tracemalloc.start()
    try:
        with pytest.raises(DataError, match=text):
            load(path, **params)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < budget, f"refusing {path.name} allocated {peak} bytes"


@pytest.mark.parametrize("inflates_to", [2 * MIB, 8 * MIB, 32 * MIB])
def test_npz_bomb_is_refused_from_its_header(tmp_path, inflates_to):
    path = npz_bomb(tmp_path / "bomb.npz", inflates_to)
    assert path.stat().st_size < inflates_to / 200  # a real bomb
    refused_within(
        path,
        r"'.*bomb.npz', array 'a' holds a float64 array of shape \(\d+, 7\): \d+ MiB once loaded, "
        r"from \d+(\.\d+)? KiB on disk. " + BOUND,
    )


@pytest.mark.parametrize("key", ["training_traj", "training_ori"])
def test_bomb_in_a_tud_franka_archive(tmp_path, key):
    extra = {"training_traj": np.zeros((10, 3))} if key == "training_ori" else TUD_ORI
    path = npz_bomb(tmp_path / "last.npz", 16 * MIB, key=key, extra=extra)
    refused_within(path, rf"'.*last.npz', array '{key}' holds a float64 array.*" + BOUND)


def test_bomb_in_a_member_lfd_does_not_read_is_never_inflated(tmp_path):
    base = np.hstack([np.linspace([0.4, 0, 0.3], [0.5, 0.1, 0.2], 10), np.tile([1.0, 0, 0, 0], (10, 1))])
    extra = {"training_traj": base[:, :3], "training_ori": base[:, 3:]}
    path = npz_bomb(tmp_path / "last.npz", 16 * MIB, key="training_dK", extra=extra)
    tracemalloc.start()
    try:
        (rec,) = load(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(rec.arms["left"]) == 10 and peak < MIB


@pytest.mark.parametrize(("members", "each"), [(3, MIB // 2), (10, MIB // 8), (40, MIB // 32)])
def test_many_members_each_under_the_bound_but_over_it_together(tmp_path, members, each):
    path = npz_many(tmp_path / "many.npz", members, each)
    refused_within(
        path,
        r"'.*many.npz', array 'm\d+' holds a float64 array of shape .*, \d+(\.\d+)? MiB with the "
        r"others: .* " + BOUND,
        budget=MIB,
    )


@pytest.mark.parametrize("inflates_to", [2 * MIB, 16 * MIB])
def test_mat_bomb_is_refused_from_its_declared_size(tmp_path, inflates_to):
    path = mat_bomb(tmp_path / "bomb.mat", inflates_to)
    assert path.stat().st_size < inflates_to / 200
    text = r"'.*bomb.mat', variable 's', holds a MATLAB matrix: \d+ MiB once loaded, from .* KiB on disk.*" + BOUND
    refused_within(path, text)


def test_mat_bomb_beside_the_variable_lfd_reads_is_never_inflated(tmp_path):
    import scipy.io

    from tests.plugins.lfd_files.bombs import mat_bomb_beside

    demos = np.zeros((1, 1), dtype=[("Data0", object)])
    t = 0.1 * np.arange(1, 11)
    demos[0, 0]["Data0"] = np.vstack([t, np.tile([[0.4], [0.1], [0.3], [1.0], [0.0], [0.0], [0.0]], 10)])
    scipy.io.savemat(tmp_path / "valve.mat", {"s": demos}, do_compression=True)
    path = mat_bomb_beside(tmp_path / "valve.mat", 64 * MIB)
    tracemalloc.start()
    try:
        (rec,) = load(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(rec.arms["left"]) == 10 and peak < MIB


def test_mat_bomb_of_another_layout_is_never_inflated(tmp_path):
    path = mat_bomb(tmp_path / "other.mat", 16 * MIB, name="x")
    refused_within(path, r"'.*other.mat' has an unknown .mat layout: .*\('x': double 8x262144\)", budget=MIB // 4)


def test_npy_over_the_bound(tmp_path):
    np.save(tmp_path / "big.npy", np.zeros((MIB // 56 + 1, 7)))
    text = r"'.*big.npy' holds a float64 array of shape \(18725, 7\): 1 MiB once.*" + BOUND
    refused_within(tmp_path / "big.npy", text)


def test_csv_with_more_samples_than_the_bound(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_ARRAY_BYTES", 64 * 1024)
    rows = "\n".join("0.4,0.1,0.3,0,0,0,1" for _ in range(64 * 1024 // 56 + 10))
    (tmp_path / "long.csv").write_text("x,y,z,qx,qy,qz,qw\n" + rows + "\n")
    text = r"'.*long.csv' \(csv\) holds 1171\+ samples of 7 cells: more than 64 KiB once loaded.*at most 64 KiB"
    refused_within(tmp_path / "long.csv", text, budget=MIB // 2)


def test_csv_line_longer_than_the_line_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_LINE_CHARS", 4096)
    (tmp_path / "wide.csv").write_text("x,y,z,qx,qy,qz,qw\n" + "0.5," * 5000 + "\n")
    refused_within(
        tmp_path / "wide.csv",
        r"'.*wide.csv' \(csv\), line 2 is longer than 4,096 characters: expected one "
        "sample per line",
    )


def test_environment_variable_raises_the_bound(tmp_path, monkeypatch):
    base = np.hstack([np.linspace([0.4, 0, 0.3], [0.5, 0.1, 0.2], 30000), np.tile([0.0, 0, 0, 1.0], (30000, 1))])
    np.save(tmp_path / "big.npy", base)  # 1.6 MiB
    with pytest.raises(DataError, match=BOUND):
        load(tmp_path / "big.npy")
    monkeypatch.setenv(limits.ENV, str(4 * MIB))
    assert len(load(tmp_path / "big.npy")[0].arms["left"]) == 30000


@pytest.mark.parametrize("value", ["", "abc", "0", "-5", "1e9", "12.5"])
def test_bad_environment_variable(tmp_path, monkeypatch, value):
    np.save(tmp_path / "a.npy", np.zeros((10, 7)))
    monkeypatch.setenv(limits.ENV, value)
    with pytest.raises(
        ParameterError,
        match=rf"LFD_FILES_MAX_BYTES must be a positive whole number of bytes: .*"
        rf"received {value!r}",
    ):
        load(tmp_path / "a.npy")


def test_human_sizes():
    assert [limits.human(n) for n in (0, 1023, 1024, 1536, 512 * MIB, 3 * 2**40)] == [
        "0 bytes",
        "1023 bytes",
        "1 KiB",
        "1.5 KiB",
        "512 MiB",
        "3 TiB",
    ]
