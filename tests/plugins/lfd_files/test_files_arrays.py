"""The files source on numpy arrays and .mat files written here: layouts, detection, bad files."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from lfd.errors import DataError
from tests.plugins.lfd_files.helpers import load, poses


def test_generic_npy_single_recording_and_stack(tmp_path):
    one = poses(30)
    np.save(tmp_path / "one.npy", one)
    np.save(tmp_path / "stack.npy", np.stack([poses(30, 1), poses(30, 2)]))
    recs = load(tmp_path)
    assert [r.name for r in recs] == ["one.npy", "stack.npy#0", "stack.npy#1"]
    assert [r.meta["index"] for r in recs] == [0, 0, 1]
    assert {r.meta["format"] for r in recs} == {"npy"}
    np.testing.assert_allclose(recs[0].arms["left"].pose, one)
    np.testing.assert_allclose(recs[0].arms["left"].t, np.arange(30) / 100.0)
    np.testing.assert_allclose(recs[2].arms["left"].pose, poses(30, 2))


def test_generic_array_with_named_columns(tmp_path):
    base = poses(20, wxyz=True)
    t = np.linspace(0.0, 4.0, 20)
    grip = (np.arange(20) >= 10).astype(float)
    np.save(tmp_path / "named.npy", np.column_stack([t, base, grip]))
    cols = ["t", "x", "y", "z", "qw", "qx", "qy", "qz", "gripper"]
    stream = load(tmp_path / "named.npy", columns=cols)[0].arms["left"]
    np.testing.assert_allclose(stream.t, t)
    np.testing.assert_allclose(stream.pose, poses(20))
    assert stream.gripper.tolist() == (np.arange(20) >= 10).tolist()


def test_quaternion_option_for_generic_w_first_arrays(tmp_path):
    np.save(tmp_path / "w.npy", poses(20, wxyz=True))
    np.testing.assert_allclose(load(tmp_path / "w.npy", quaternion="wxyz")[0].arms["left"].pose, poses(20))


def test_generic_npz_reads_every_array(tmp_path):
    np.savez(tmp_path / "many.npz", a=poses(10), b=np.stack([poses(10, 1), poses(10, 2)]))
    assert [r.name for r in load(tmp_path / "many.npz")] == ["many.npz#a", "many.npz#b#0", "many.npz#b#1"]


def test_auto_detects_centimetre_stacks_as_robottasks9(tmp_path):
    raw = np.stack([poses(40, i, scale=100.0, wxyz=True) for i in range(3)])
    np.save(tmp_path / "task.npy", raw)
    recs = load(tmp_path / "task.npy")
    assert [r.meta["format"] for r in recs] == ["robottasks9"] * 3
    np.testing.assert_allclose(recs[1].arms["left"].pose, poses(40, 1), atol=1e-12)
    np.testing.assert_allclose(recs[1].arms["left"].t, np.arange(40) / 60.0)
    # the same file, declared generic: the user states its units and order
    generic = load(tmp_path / "task.npy", format="npy", units="cm", quaternion="wxyz")
    np.testing.assert_allclose(generic[1].arms["left"].pose, poses(40, 1), atol=1e-12)


def test_mat_struct_in_baxter_layout(tmp_path):
    demos = np.zeros((1, 2), dtype=[("Data0", object)])
    expected = []
    for i in range(2):
        t = 0.1 * np.arange(1, 16)
        pose = poses(15, i, wxyz=True)
        demos[0, i]["Data0"] = np.vstack([t, pose.T])
        expected.append((t, poses(15, i)))
    scipy.io.savemat(tmp_path / "valve.mat", {"s": demos})
    recs = load(tmp_path / "valve.mat")
    assert [r.name for r in recs] == ["valve.mat#0", "valve.mat#1"]
    for rec, (t, pose) in zip(recs, expected):
        np.testing.assert_allclose(rec.arms["left"].t, t)
        np.testing.assert_allclose(rec.arms["left"].pose, pose, atol=1e-12)


# --- bad files -----------------------------------------------------------------------------------


def test_wrong_number_of_columns(tmp_path):
    np.save(tmp_path / "five.npy", np.zeros((10, 5)))
    with pytest.raises(
        DataError, match=r"'.*five.npy' \(npy\) has 5 columns but 7 names.*source.columns=\[...\] with 5 names"
    ):
        load(tmp_path / "five.npy")


@pytest.mark.parametrize("array", [np.zeros(10), np.zeros((2, 3, 4, 7))])
def test_array_of_unknown_layout(tmp_path, array):
    np.save(tmp_path / "odd.npy", array)
    with pytest.raises(
        DataError,
        match=r"'.*odd.npy' has an unknown layout: expected a real numeric array of shape \(n, C\) \(one recording\) "
        r"or \(N, n, C\)",
    ):
        load(tmp_path / "odd.npy")


def test_text_array_is_not_numbers(tmp_path):
    np.save(tmp_path / "odd.npy", np.array([["a"] * 7] * 6))
    with pytest.raises(DataError, match=r"'.*odd.npy' holds text \(dtype <U1\): expected real numbers"):
        load(tmp_path / "odd.npy")


def test_pickled_array_is_never_loaded(tmp_path):
    np.save(tmp_path / "objects.npy", np.array([{"pose": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(DataError, match=r"holds Python objects.*lfd never unpickles"):
        load(tmp_path / "objects.npy")


def test_pickle_renamed_to_npy_is_not_loaded(tmp_path):
    import pickle

    (tmp_path / "sneaky.npy").write_bytes(pickle.dumps({"pose": [1, 2, 3]}))
    with pytest.raises(DataError, match=r"'.*sneaky.npy' cannot be read as a numpy file.*no .npy or .npz signature"):
        load(tmp_path / "sneaky.npy")


def test_truncated_npy(tmp_path):
    np.save(tmp_path / "cut.npy", poses(50))
    data = (tmp_path / "cut.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(data[: len(data) // 2])
    with pytest.raises(DataError, match=r"'.*cut.npy' cannot be read as a numpy file.*Re-export or re-download"):
        load(tmp_path / "cut.npy")


def test_corrupt_mat(tmp_path):
    (tmp_path / "bad.mat").write_bytes(np.random.default_rng(0).bytes(300))
    with pytest.raises(DataError, match=r"'.*bad.mat' cannot be read as a MATLAB .mat file"):
        load(tmp_path / "bad.mat")


def test_mat_of_another_layout(tmp_path):
    scipy.io.savemat(tmp_path / "letters.mat", {"demos": np.zeros((2, 200))})
    with pytest.raises(
        DataError, match=r"unknown .mat layout: expected a struct array 's' with a 'Data0' field.*\['demos'\]"
    ):
        load(tmp_path / "letters.mat")


def test_npz_declared_robottasks9(tmp_path):
    np.savez(tmp_path / "a.npz", a=poses(10))
    with pytest.raises(DataError, match=r"is an npz archive: expected a robottasks9 .npy array.*\['a'\]"):
        load(tmp_path / "a.npz", format="robottasks9")


def test_npy_declared_tud_franka(tmp_path):
    np.save(tmp_path / "a.npy", poses(10))
    with pytest.raises(DataError, match=r"is a single .npy array: expected a tud_franka .npz archive"):
        load(tmp_path / "a.npy", format="tud_franka")


def test_tud_archive_without_its_keys(tmp_path):
    np.savez(tmp_path / "a.npz", a=poses(10))
    with pytest.raises(DataError, match=r"\(tud_franka\) lacks training_traj or training_ori.*\['a'\]"):
        load(tmp_path / "a.npz", format="tud_franka")


def test_tud_archive_with_mismatched_shapes(tmp_path):
    np.savez(tmp_path / "last.npz", training_traj=np.zeros((10, 3)), training_ori=np.zeros((9, 4)))
    with pytest.raises(
        DataError, match=r"\(tud_franka\) has training_ori of shape \(9, 4\): expected \(T, 4\).*T = 10"
    ):
        load(tmp_path / "last.npz")
