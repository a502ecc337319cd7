"""gmm=tpgmm: demonstrations with moving frames, reproduced in a new scene better than by a plain GMM."""

from __future__ import annotations

import itertools
import logging
import re

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.geometry import compose, flat_pose, min_jerk
from lfd.learning.frames import WORLD, affine, demonstration_frames, frame_names, pinned, to_frame
from lfd.learning.tp import FramedMixture, reproduce_in_scene
from lfd.stages import FramedGMM
from lfd.types import ActionPoint, ArmStream, ObjectObservation, Recording

N = 200
T = np.linspace(0.0, 6.0, N)
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # gripper pointing down
GRASP_AT, RELEASE_AT = 70, 140
GRASP_OFFSET = np.array([0.0, 0.0, 0.03, *DOWN])  # the gripper in the picked box's table frame
RELEASE_OFFSET = np.array([0.0, 0.0, 0.09, *DOWN])  # and in the place box's
SIZE = np.array([0.05, 0.05, 0.05])


def _yawed(x: float, y: float, yaw: float, z: float = 0.025) -> np.ndarray:
    return np.array([x, y, z, *quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)])


def _scene(rng: np.random.Generator, spread: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, y = rng.uniform(-0.05, 0.05, 2)
    start = compose(_yawed(x, y, rng.uniform(-0.3, 0.3), z=0.3), np.array([0, 0, 0, *DOWN]))
    pick = _yawed(0.4 + spread * rng.uniform(-1, 1), 0.2 + spread * rng.uniform(-1, 1), rng.uniform(-0.5, 0.5))
    place = _yawed(0.4 + spread * rng.uniform(-1, 1), -0.2 + spread * rng.uniform(-1, 1), rng.uniform(-0.5, 0.5))
    return start, pick, place


def _motion(start: np.ndarray, pick: np.ndarray, place: np.ndarray) -> np.ndarray:
    """Start -> above the pick box -> grasp -> lift -> above the place box -> release -> up: (N, 7)."""
    grasp, release = compose(pick, GRASP_OFFSET), compose(place, RELEASE_OFFSET)
    up = np.array([0.0, 0.0, 0.12, 0, 0, 0, 1])
    keys = [(0, start), (45, compose(grasp, up)), (GRASP_AT, grasp), (95, compose(grasp, up))]
    keys += [(120, compose(release, up)), (RELEASE_AT, release), (N - 1, compose(release, up))]
    out = np.empty((N, 7))
    for (i0, a), (i1, b) in itertools.pairwise(keys):
        s = min_jerk(np.linspace(0.0, 1.0, i1 - i0 + 1))[:, None]
        b = b if b[3:] @ a[3:] >= 0 else np.concatenate([b[:3], -b[3:]])
        out[i0 : i1 + 1] = np.concatenate([a[:3] + s * (b[:3] - a[:3]), quat.normalize(a[3:] + s * (b[3:] - a[3:]))], 1)
    return out


def _recording(start, pick, place, name: str) -> Recording:
    grip = np.zeros(N, bool)
    grip[GRASP_AT:RELEASE_AT] = True
    objects = (ObjectObservation("A", pick, SIZE), ObjectObservation("B", place, SIZE))
    return Recording(arms={"left": ArmStream(T, _motion(start, pick, place), grip)}, objects=objects, name=name)


@pytest.fixture(scope="module")
def fitted():
    return _fitted()


def _fitted(n_demos: int = 8, k: int = 20, spread: float = 0.05):
    rng = np.random.default_rng(3)
    recs = [_recording(*_scene(rng, spread), f"d{i}") for i in range(n_demos)]
    X = np.concatenate([np.column_stack([T, r.arms["left"].pose]) for r in recs])
    frames = np.array([demonstration_frames(r, "left") for r in recs])
    gmm = lfd.create("gmm", "tpgmm", n_components=k)
    assert isinstance(gmm, FramedGMM)
    gmm.fit_frames(X, [N] * n_demos, frames, frame_names("left", 1))
    plain = lfd.create("gmm", "numpy", n_components=k, init="time").fit(X)
    return recs, gmm, plain


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a[:, :3] - b[:, :3]) ** 2, axis=1))))


def test_frames_of_a_demonstration_and_their_maps():
    start, pick, place = _scene(np.random.default_rng(0), 0.05)
    frames = demonstration_frames(_recording(start, pick, place, "d"), "left")
    np.testing.assert_allclose(frames, [start, WORLD, flat_pose(pick), flat_pose(place)], atol=1e-12)
    assert frame_names("left", 1) == ("start", "world", "left_pick_1", "left_place_1")
    A, _ = affine(frames[2])
    np.testing.assert_allclose(A @ A.T, np.eye(8), atol=1e-12)  # orthogonal: a Gaussian maps exactly
    x = np.concatenate([[1.5], compose(pick, GRASP_OFFSET)])
    np.testing.assert_allclose(to_frame(x[None], frames[2])[0, 1:], GRASP_OFFSET, atol=1e-12)


def test_tpgmm_reproduces_a_new_scene_better_than_a_plain_gmm_with_the_action_points_exact(fitted, caplog):
    _, gmm, plain = fitted
    assert isinstance(gmm.model_, FramedMixture) and gmm.model_.frame_means.shape == (20, 4, 8)
    rng = np.random.default_rng(11)
    points = (ActionPoint(GRASP_AT, RELEASE_AT, "left_pick_1", "left_place_1", GRASP_OFFSET, RELEASE_OFFSET),)
    tp_err, plain_err = [], []
    for _ in range(4):
        start, pick, place = _scene(rng, 0.15)  # the boxes three times further than in the demonstrations
        truth = _motion(start, pick, place)
        objects = {
            "left_pick_1": ObjectObservation("A", pick, SIZE),
            "left_place_1": ObjectObservation("B", place, SIZE),
        }
        tp = reproduce_in_scene(gmm.model_, T, start, objects, points).pose
        unpinned = reproduce_in_scene(gmm.model_, T, start, objects).pose
        base = reproduce_in_scene(plain.model_, T, start, objects, points).pose  # a plain GMM, pinned alike
        np.testing.assert_allclose(tp[GRASP_AT], compose(flat_pose(pick), GRASP_OFFSET), atol=1e-9)
        np.testing.assert_allclose(tp[RELEASE_AT], compose(flat_pose(place), RELEASE_OFFSET), atol=1e-9)
        np.testing.assert_allclose(tp[0], start, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(tp[:, 3:], axis=1), 1.0, atol=1e-12)
        tp_err.append(_rmse(tp, truth))
        plain_err.append(_rmse(base, truth))
        assert quat.angle_deg(unpinned[GRASP_AT, 3:], truth[GRASP_AT, 3:]) < 5.0  # the box's turn is followed
    assert np.mean(tp_err) < 0.5 * np.mean(plain_err), (tp_err, plain_err)  # measured: 28 mm against 88 mm
    assert np.mean(tp_err) < 0.04
    assert "frames disagree" not in caplog.text  # the frames agree here: the product is kept


def test_frames_that_disagree_fall_back_to_the_world_mixture_with_a_warning(caplog):
    """Demonstrations whose boxes barely moved: every frame is confident, and in a scene 20 cm away they
    predict places far apart; their product would lie where none of them put the arm."""
    _, gmm, _ = _fitted(n_demos=3, k=10, spread=0.002)
    start, pick, place = _scene(np.random.default_rng(5), 0.0)
    pick, place = compose(pick, _yawed(0.2, 0.0, 0.8, z=0.0)), compose(place, _yawed(-0.1, -0.15, -0.8, z=0.0))
    objects = {"left_pick_1": ObjectObservation("A", pick, SIZE), "left_place_1": ObjectObservation("B", place, SIZE)}
    points = (ActionPoint(GRASP_AT, RELEASE_AT, "left_pick_1", "left_place_1", GRASP_OFFSET, RELEASE_OFFSET),)
    with caplog.at_level(logging.WARNING, logger="lfd.learning.tp"):
        out = reproduce_in_scene(gmm.model_, T, start, objects, points, arm="left").pose
    assert re.search(
        r"the left arm's frames disagree from \d+\.\d\d s on \(worst at \d+\.\d\d s: their predicted positions "
        r"\d+ mm apart.*falls back to the world-frame reproduction",
        caplog.text,
    ), caplog.text
    from lfd.maths.gmr import learned_trajectory

    world = pinned(
        learned_trajectory(gmm.model_, T).pose, {0: start, GRASP_AT: out[GRASP_AT], RELEASE_AT: out[RELEASE_AT]}
    )
    np.testing.assert_allclose(out, world, atol=1e-9)  # the whole arm: the world mixture's path, pinned
    np.testing.assert_allclose(out[GRASP_AT], compose(flat_pose(pick), GRASP_OFFSET), atol=1e-9)


def test_the_demonstrated_scene_is_the_learned_trajectory_and_plain_fit_is_a_gmm(fitted):
    recs, gmm, _ = fitted
    first = recs[0]
    objects = {"left_pick_1": first.objects[0], "left_place_1": first.objects[1]}
    again = reproduce_in_scene(gmm.model_, T, None, objects).pose
    from lfd.maths.gmr import learned_trajectory

    np.testing.assert_allclose(again, learned_trajectory(gmm.model_, T).pose, atol=1e-9)
    assert _rmse(again, first.arms["left"].pose) < 0.02
    X = np.concatenate([np.column_stack([T, r.arms["left"].pose]) for r in recs])
    plain = lfd.create("gmm", "tpgmm", n_components=8).fit(X)
    assert not isinstance(plain.model_, FramedMixture) and plain.model_.means.shape == (8, 8)


def test_errors_name_what_is_missing(fitted):
    recs, gmm, _ = fitted
    with pytest.raises(DataError, match=r"frame 'left_place_1' has no object in the scene.*received \['left_pick_1'\]"):
        reproduce_in_scene(gmm.model_, T, None, {"left_pick_1": recs[0].objects[0]})
    X = np.column_stack([T, recs[0].arms["left"].pose])
    with pytest.raises(DataError, match=r"lengths must add up to X's 200 rows.*received lengths summing to 100"):
        lfd.create("gmm", "tpgmm", n_components=4).fit_frames(X, [100], np.zeros((1, 3, 7)), ("a", "b", "c"))
    with pytest.raises(DataError, match=r"pin indices must index the trajectory's 200 samples"):
        pinned(recs[0].arms["left"].pose, {200: recs[0].arms["left"].pose[0]})


def test_pinned_passes_through_its_pins_and_leaves_far_samples():
    pose = _motion(*_scene(np.random.default_rng(1), 0.05))
    target = compose(pose[100], np.array([0.02, -0.01, 0.0, *quat.from_axis_angle(np.array([0, 0, 1.0]), 0.2)]))
    out = pinned(pose, {100: target})
    np.testing.assert_allclose(out[100], target, atol=1e-9)
    np.testing.assert_allclose(out[:20], pose[:20], atol=1e-6)
    step = np.abs(np.diff(out[:, :3] - pose[:, :3], axis=0)).max()  # the correction is smooth: < 1.5 mm per sample
    assert step < 0.0015, step


def test_selection_frames_need_the_same_grasps_in_every_demonstration(fitted):
    from lfd.learning.frames import selection_frames
    from lfd.types import Selection

    recs = list(fitted[0][:3])
    sel = Selection(np.zeros((3, 3, 7)), np.zeros(3), 0, (1, 2), np.zeros((N, 2), int), np.zeros((3, N, 7)), T)
    lengths, frames, names = selection_frames(recs, "left", (0, 1, 2), sel)
    assert lengths == [N] * 3 and frames.shape == (3, 4, 7) and names == frame_names("left", 1)
    bare = Recording(arms=recs[2].arms, objects=(), name="bare")
    with pytest.raises(DataError, match=r"the same number of grasps.*received 'd0': 1, 'd1': 1, 'bare': 0"):
        selection_frames([*recs[:2], bare], "left", (0, 1, 2), sel)


@pytest.mark.slow  # DTW's numba kernels load (up to 40 s on 2 shared cores); the learning itself takes 2 s
def test_the_learn_step_fits_tpgmm_on_the_selected_demonstrations_frames(fitted):
    from lfd.learning.arms import LearningStages, learn_arms

    recs = list(fitted[0][:4])
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", k="all"),
        lfd.create("gmm", "tpgmm", n_components=8),
    )
    result = learn_arms(recs, stages, 100)["left"]
    assert isinstance(result.model, FramedMixture) and result.model.frame_names == frame_names("left", 1)
    assert result.model.frame_means.shape == (8, 4, 8) and result.trajectory.pose.shape == (100, 7)
    assert result.rmse_position_m < 0.06  # measured 44 mm; gmm=numpy on the same 4 demonstrations: 35 mm
