"""The simulated depth camera: intrinsics against the rendered truth, the Kinect noise model, and the
sim scene and teachers taking their objects from perception=rgbd."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError
from lfd_pybullet.camera import DepthCamera, camera_from_params, kinect_noise
from lfd_pybullet.layout import DEFAULT_OBJECTS, layout_from_params

LAYOUT = layout_from_params()
OBLIQUE = DepthCamera(position=(0.2, 0.3, 1.6), target=(0.72, 0.0, 0.75), noise="none")


def _back_project(cam: DepthCamera, depth: np.ndarray, cx: float, cy: float) -> np.ndarray:
    f = cam.intrinsics["fx"]
    v, u = np.mgrid[0 : cam.height, 0 : cam.width].astype(float)
    pts = np.stack([(u - cx) * depth / f, (v - cy) * depth / f, depth], axis=-1)
    world = pts @ cam.pose[:3, :3].T + cam.pose[:3, 3]
    return world.reshape(-1, 3)[np.isfinite(world.reshape(-1, 3)).all(axis=1)]


def test_intrinsics_are_stated_square_pixels_and_a_vertical_fov():
    k = DepthCamera().intrinsics
    assert k["fx"] == k["fy"] == pytest.approx(240 / np.tan(np.radians(21.5)))
    assert np.degrees(2 * np.arctan(320 / k["fx"])) == pytest.approx(55.4, abs=0.1)  # 43 deg vertical: 55.4 wide
    assert (k["cx"], k["cy"]) == (320.0, 239.0)


def test_principal_point_row_against_the_rendered_table():
    """An oblique view of the bare table: every back-projected pixel lies on the table top (z = 0.75)
    with cy = H/2 - 1; the usual guess (H-1)/2 puts them half a millimetre off."""
    depth = OBLIQUE.render_depth((), LAYOUT)
    on_table = lambda pts: pts[np.abs(pts[:, 2] - 0.75) < 0.02]  # noqa: E731 (the table top, not its sides)
    stated = on_table(_back_project(OBLIQUE, depth, 320.0, 239.0))
    guess = on_table(_back_project(OBLIQUE, depth, 319.5, 239.5))
    assert len(stated) > 100_000
    assert np.median(np.abs(stated[:, 2] - 0.75)) < 2e-5
    assert np.median(np.abs(guess[:, 2] - 0.75)) > 3e-4


def test_principal_point_column_against_a_box_edge():
    """Straight from above, box C's top (y in [-0.06, 0.06]) spans exactly its width with cx = W/2."""
    cam = dataclasses.replace(OBLIQUE, position=(0.75, 0.0, 1.85), target=(0.75, 0.0, 0.75))
    depth = cam.render_depth(LAYOUT.observations(), LAYOUT)

    def c_top(cx: float) -> np.ndarray:
        pts = _back_project(cam, depth, cx, 239.0)
        top = pts[(np.abs(pts[:, 2] - 0.81) < 0.005) & (np.abs(pts[:, 0] - 0.75) < 0.07) & (np.abs(pts[:, 1]) < 0.07)]
        return np.array([top[:, 1].min(), top[:, 1].max()])

    np.testing.assert_allclose(c_top(320.0), [-0.06, 0.06], atol=3e-4)
    assert np.abs(c_top(319.5) - [-0.06, 0.06]).max() > 6e-4


def test_kinect_noise_grows_with_the_square_of_the_distance_and_loses_edges():
    rng = np.random.default_rng(0)
    flat = {z: kinect_noise(np.full((200, 200), z), rng) for z in (1.0, 2.0, 3.0)}
    std = {z: float(np.nanstd(d)) for z, d in flat.items()}
    expected = {z: np.hypot(0.0012 + 0.0019 * (z - 0.4) ** 2, z**2 / (8 * 580 * 0.075) / np.sqrt(12)) for z in std}
    for z in std:
        assert std[z] == pytest.approx(expected[z], rel=0.15)
    assert std[3.0] > 3 * std[1.0]
    assert all(np.isfinite(d).all() for d in flat.values())  # no edge: nothing lost
    step = np.full((100, 100), 1.2)
    step[:, 50:] = 1.1  # a box's edge: 10 cm nearer
    lost = ~np.isfinite(kinect_noise(step, rng))
    assert 0.3 < lost[:, 49:51].mean() < 0.7 and not lost[:, :45].any() and not lost[:, 55:].any()
    assert np.isnan(kinect_noise(np.full((4, 4), 0.2), rng)).all()  # nearer than the camera's range


@pytest.mark.parametrize(
    ("camera", "match"),
    [
        ({"lens": 1}, r"Unknown camera key\(s\) \['lens'\]"),
        ({"noise": "gauss"}, "camera.noise must be one of 'kinect', 'none'"),
        ({"position": [0.7, 0, 0.75], "target": [0.7, 0, 0.75]}, "are the same point"),
        ({"position": [0, 0]}, "must be 3 finite numbers"),
        ({"width": 2}, r"camera.width and camera.height must be in \[8, 4096\]"),
        ({"near": 5.0}, "camera.near must be above 0 and below camera.far"),
        ({"fov_deg": "wide"}, "wrong type"),
    ],
)
def test_bad_camera_settings_are_refused(camera, match):
    with pytest.raises(ParameterError, match=match):
        camera_from_params(camera, "SimScene")


RGBD = {"name": "rgbd", "workspace": [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]], "objects": DEFAULT_OBJECTS}


def test_sim_scene_with_rgbd_sees_the_moved_boxes_within_millimetres():
    scene = lfd.create("scene", "sim", perception=RGBD, displacement_m=0.05, rotation_deg=30.0)
    seen = scene.perceive(seed=4)
    truth = {o.name: o for o in scene.truth(seed=4)}
    assert [o.name for o in seen] == ["A", "B", "C"]
    for obj in seen:
        assert np.linalg.norm(obj.pose[:3] - truth[obj.name].pose[:3]) < 0.004
        np.testing.assert_allclose(np.sort(obj.size[:2]), np.sort(truth[obj.name].size[:2]), atol=0.004)
    details = scene.perception_details()
    assert details["cloud"].shape[1] == 3 and 5000 < len(details["cloud"]) <= 20000
    assert [d["name"] for d in details["detections"]] == ["A", "B", "C"]
    again = scene.perceive(seed=4)  # seeded: the same noise, the same boxes
    np.testing.assert_array_equal([o.pose for o in again], [o.pose for o in seen])


def test_sim_scene_with_truth_is_unchanged():
    plain = lfd.create("scene", "sim").perceive(seed=2)
    truth = lfd.create("scene", "sim", perception={"name": "truth"}).perceive(seed=2)
    np.testing.assert_array_equal([o.pose for o in plain], [o.pose for o in truth])


@pytest.mark.slow
def test_simulated_teachers_record_the_objects_the_camera_sees():
    source = lfd.create("source", "sim", n_teachers=1, rate_hz=50.0, perception=RGBD, camera={"noise": "kinect"})
    (rec,) = source.load(seed=0)
    assert [o.name for o in rec.objects] == ["A", "B", "C"]
    for obj in rec.objects:
        spec = DEFAULT_OBJECTS[obj.name]
        assert np.linalg.norm(obj.pose[:2] - spec["position"]) < 0.004
        assert obj.size[2] == pytest.approx(spec["size"][2], abs=0.003)


def test_camera_settings_are_checked_when_the_scene_and_the_source_are_built():
    with pytest.raises(ParameterError, match=r"camera\.noise must be one of 'kinect', 'none'"):
        lfd.create("scene", "sim", camera={"noise": "gauss"})
    with pytest.raises(ParameterError, match=r"Unknown camera key\(s\) \['zoom'\]"):
        lfd.create("source", "sim", camera={"zoom": 2})
