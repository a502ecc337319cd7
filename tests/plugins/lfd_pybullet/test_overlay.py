"""The preview's overlays: the camera's projection, and what is drawn on the frames."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_pybullet import overlay
from lfd_pybullet.quiet import pybullet


def test_the_camera_matrix_is_pybullets():
    width, height = 640, 480
    view = np.array(pybullet.computeViewMatrix(list(overlay.EYE), list(overlay.TARGET), [0, 0, 1])).reshape(4, 4).T
    proj = np.array(pybullet.computeProjectionMatrixFOV(overlay.FOV_DEG, width / height, 0.05, 10.0)).reshape(4, 4).T
    np.testing.assert_allclose(overlay.camera(width, height), proj @ view, atol=1e-6)


def test_the_target_projects_to_the_middle_and_points_behind_the_camera_are_dropped():
    m = overlay.camera(640, 480)
    px = overlay.project(m, np.array([overlay.TARGET, [10.0, -6.0, 9.0]]), 640, 480)
    np.testing.assert_allclose(px[0], [320.0, 240.0], atol=1e-6)
    assert np.isnan(px[1]).all()


@pytest.mark.parametrize("ok, band", [(True, (30, 140, 60)), (False, (190, 40, 40))])
def test_overlays_draw_the_path_the_phases_and_the_outcome(ok, band):
    frames = np.full((3, 240, 320, 3), 255, np.uint8)
    track = np.column_stack([np.linspace(0.3, 0.8, 3), np.zeros(3), np.full(3, 1.0), np.zeros((3, 3)), np.ones(3)])
    phases = [{"left": "carry A", "right": "waiting"}] * 3
    out = overlay.draw_overlays(frames, np.array([0.0, 0.5, 1.0]), phases, {"left": track}, "success", ok)
    assert out.shape == frames.shape and (out != frames).any()
    assert tuple(out[0, -2, -2]) == band  # the outcome band along the bottom
    px = overlay.project(overlay.camera(320, 240), track[:, :3], 320, 240)
    mid = np.round(px.mean(axis=0)).astype(int)
    assert tuple(out[2, mid[1], mid[0]]) == overlay.ARM_RGB["left"]  # the planned path, in the arm's colour
