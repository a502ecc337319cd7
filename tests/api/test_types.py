"""Shape checks of the data types name the field, the expected and the received shape."""

import numpy as np
import pytest

from lfd.errors import DataError
from lfd.types import ArmStream, MixtureModel, ObjectObservation, Recording, Selection


def _pose(n):
    pose = np.zeros((n, 7))
    pose[:, 6] = 1.0
    return pose


def test_arm_stream_defaults_and_read_only():
    s = ArmStream(t=np.arange(5.0), pose=_pose(5))
    assert s.gripper.dtype == bool and not s.gripper.any()
    assert len(s) == 5 and not s.has_gripper_events
    with pytest.raises(ValueError):
        s.pose[0, 0] = 1.0


def test_arm_stream_wrong_pose_shape_names_field():
    with pytest.raises(DataError, match=r"ArmStream.pose has the wrong shape: expected \(5, 7\), received \(5, 6\)"):
        ArmStream(t=np.arange(5.0), pose=np.zeros((5, 6)))


def test_gripper_events_detected():
    grip = np.array([0, 0, 1, 1, 0], bool)
    assert ArmStream(t=np.arange(5.0), pose=_pose(5), gripper=grip).has_gripper_events


def test_object_size_shape():
    with pytest.raises(DataError, match=r"ObjectObservation\('A'\).size has the wrong shape: expected \(3,\)"):
        ObjectObservation("A", pose=_pose(1)[0], size=[1, 2])


def test_recording_needs_an_arm():
    with pytest.raises(DataError, match="has no arm streams"):
        Recording(arms={}, name="empty")


def test_mixture_model_shapes():
    with pytest.raises(DataError, match=r"MixtureModel.covariances has the wrong shape: expected \(2, 8, 8\)"):
        MixtureModel(priors=[0.5, 0.5], means=np.zeros((2, 8)), covariances=np.zeros((2, 8, 7)))


def test_selection_checks_aligned_length():
    with pytest.raises(DataError, match=r"Selection.aligned has the wrong shape: expected \(2, 3, 7\)"):
        Selection(
            distances=np.zeros((2, 2, 7)),
            similarity=[0, 0],
            reference=0,
            partners=(1,),
            path=np.zeros((3, 2)),
            aligned=np.zeros((2, 4, 7)),
            t=np.zeros(3),
        )
