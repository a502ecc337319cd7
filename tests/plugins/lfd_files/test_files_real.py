"""The files source on the real datasets in ../shared/data (skipped when absent)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from tests.conftest import shared_data
from tests.plugins.lfd_files.helpers import load


def assert_lfd_convention(stream):
    assert stream.pose.shape == (len(stream.t), 7)
    assert (np.diff(stream.t) > 0).all()
    np.testing.assert_allclose(np.linalg.norm(stream.pose[:, 3:], axis=1), 1.0, atol=1e-9)
    assert (np.einsum("ij,ij->i", stream.pose[1:, 3:], stream.pose[:-1, 3:]) > 0).all()


def test_robottasks9_task_file():
    path = shared_data("robottasks9", "pouring.npy")
    raw = np.load(path, allow_pickle=False)
    recs = load(path)
    assert [r.name for r in recs] == [f"pouring.npy#{i}" for i in range(9)]
    assert all(r.meta["format"] == "robottasks9" and r.meta["source"] == "files" for r in recs)
    for i, rec in enumerate(recs):
        stream = rec.arms["left"]
        assert_lfd_convention(stream)
        assert len(stream) == 1000
        np.testing.assert_allclose(stream.t[-1], 999 / 60.0)
        # centimetres to metres: a Panda's table-top workspace, within 1 m of the base
        np.testing.assert_allclose(stream.pose[:, :3], raw[i, :, :3] / 100.0)
        assert np.abs(stream.pose[:, :3]).max() < 1.0 and np.linalg.norm(stream.pose[:, :3], axis=1).max() > 0.2
        # scalar last: qw is the file's 4th column (up to the sign-continuity choice)
        sign = np.sign(np.sum(stream.pose[:, 3:] * raw[i, :, [4, 5, 6, 3]].T, axis=1))
        assert (sign == sign[0]).all()
        np.testing.assert_allclose(stream.pose[:, 3:] * sign[0], raw[i, :, [4, 5, 6, 3]].T, atol=1e-6)


def test_robottasks9_folder_reads_all_tasks_and_skips_the_text_files():
    recs = load(shared_data("robottasks9"))
    assert len(recs) == 81
    assert recs[0].name == "bottle2shelf.npy#0" and recs[-1].name == "wineglass.npy#8"


def test_baxter_valve_demos():
    path = shared_data("baxter_valve", "BaxterValveDemos2.mat")
    s = scipy.io.loadmat(str(path))["s"][0]
    recs = load(path)
    assert len(recs) == 8
    for i, rec in enumerate(recs):
        stream = rec.arms["left"]
        raw = s[i]["Data0"]
        assert_lfd_convention(stream)
        np.testing.assert_allclose(stream.t, raw[0])
        np.testing.assert_allclose(np.diff(stream.t), 0.1, atol=1e-9)
        np.testing.assert_allclose(stream.pose[:, :3], raw[1:4].T)
        w_first = raw[4:8].T
        sign = np.sign(np.sum(stream.pose[:, 3:] * w_first[:, [1, 2, 3, 0]], axis=1))
        np.testing.assert_allclose(
            stream.pose[:, 3:] * sign[:, None], w_first[:, [1, 2, 3, 0]], atol=1e-5
        )  # normalised
        detected = rec.meta.pop("detected")
        assert rec.meta == {"source": "files", "file": str(path), "format": "baxter_valve", "index": i}
        assert detected == {
            "format": "baxter_valve",
            "units": "m",
            "quaternion": "wxyz",
            "why": "format baxter_valve: .mat file with a struct array 's' with a 'Data0' field (the baxter_valve "
            "layout); units m: the baxter_valve layout's; quaternion wxyz: the baxter_valve layout's order "
            "(source.quaternion=xyzw|wxyz to state it); clock: the file's t column",
        }


def test_tud_franka_gripper_events():
    path = shared_data("tud_franka_single_demos", "gpt_robot_experiments_last.npz")
    raw = np.load(path, allow_pickle=False)
    (rec,) = load(path)
    stream = rec.arms["left"]
    assert rec.meta["format"] == "tud_franka" and len(stream) == 517
    assert_lfd_convention(stream)
    np.testing.assert_allclose(stream.t, np.arange(517) / 10.0)
    np.testing.assert_allclose(stream.pose[:, :3], raw["training_traj"])
    w_first = raw["training_ori"]
    dots = np.sum(stream.pose[:, 3:] * w_first[:, [1, 2, 3, 0]], axis=1)
    np.testing.assert_allclose(np.abs(dots), 1.0, atol=1e-5)
    events = np.flatnonzero(stream.gripper[1:] != stream.gripper[:-1]) + 1
    assert len(events) == 2
    grasp, release = events
    assert stream.gripper[grasp] and not stream.gripper[release]
    assert abs(grasp - 150) <= 5 and abs(release - 391) <= 5  # SOURCE.md: ~150 and ~391


def test_tud_franka_open_gripper_has_no_events():
    (rec,) = load(shared_data("tud_franka_single_demos", "ilosa_data_last.npz"))
    assert len(rec.arms["left"]) == 132 and not rec.arms["left"].gripper.any()


@pytest.mark.parametrize("arm", ["left", "right"])
def test_single_arm_datasets_load_as_the_arm_option(arm):
    recs = load(shared_data("tud_franka_single_demos"), arm=arm)
    assert len(recs) == 3 and all(list(r.arms) == [arm] for r in recs)
