"""The simulated depth camera over the table, where the paper's Kinect was.

Rendered with pybullet's TinyRenderer (no GPU) in a client of its own holding only the table and the
boxes (the arms stand aside at the start of a recording and in the online scene), 640 x 480 by default.

Intrinsics (pinhole, optical frame z forward, x right, y down; ``u`` the column, ``v`` the row):
``f = (H / 2) / tan(fov / 2)`` for both axes (pybullet's ``fov`` is the vertical angle, pixels are
square: 43 degrees vertical is 55.4 horizontal at 4:3), principal point ``(cx, cy) = (W / 2, H / 2 - 1)``:
TinyRenderer samples each pixel at its integer corner and flips the rows, so the usual
``((W - 1) / 2, (H - 1) / 2)`` moves every point by about half a pixel (1 mm at 1 m). Tested against
the rendered truth in ``tests/plugins/lfd_pybullet/test_camera.py``.

Noise (``noise="kinect"``), a structured-light Kinect's:

- axial noise growing with the square of the distance, ``sigma_z = 0.0012 + 0.0019 (z - 0.4)**2`` m
  (Nguyen, Izadi and Lovell, "Modeling Kinect sensor noise for improved 3D reconstruction and
  tracking", 3DIMPVT 2012, their eq. for 10-60 degree incidence), and lateral noise of 0.8 pixel;
- quantisation of the disparity to 1/8 pixel with ``f b = 580 px * 0.075 m``, a depth step of
  ``z**2 / (8 f b)`` (Khoshelham and Elberink, "Accuracy and resolution of Kinect depth data for indoor
  mapping applications", Sensors 12(2), 2012: the resolution grows with the square of the distance);
- missing pixels at object edges: a pixel next to a depth jump of more than 2 cm is lost with
  probability 0.5 (its projector pattern is shadowed or mixed), and nothing nearer than ``near`` or
  beyond ``far``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfd.errors import ParameterError
from lfd.geometry import look_at
from lfd.types import ObjectObservation
from lfd_pybullet.layout import WorldLayout

__all__ = ["DepthCamera", "camera_from_params", "check_camera", "kinect_noise"]

_FB_PX_M = 580.0 * 0.075  # Kinect v1: focal length (px) times projector-camera baseline (m)
_EDGE_JUMP_M = 0.02
_EDGE_DROP = 0.5
_LATERAL_PX = 0.8
_KEYS = ("position", "target", "width", "height", "fov_deg", "noise", "near", "far")


@dataclass(frozen=True)
class DepthCamera:
    """A depth camera: pose, image size, vertical field of view, noise model."""

    position: tuple[float, float, float] = (0.62, 0.0, 1.85)
    target: tuple[float, float, float] = (0.72, 0.0, 0.75)
    width: int = 640
    height: int = 480
    fov_deg: float = 43.0
    noise: str = "kinect"
    near: float = 0.4
    far: float = 4.0

    @property
    def intrinsics(self) -> dict[str, float]:
        """``fx, fy, cx, cy`` in pixels (see the module's docstring)."""
        f = (self.height / 2.0) / np.tan(np.radians(self.fov_deg) / 2.0)
        return {"fx": f, "fy": f, "cx": self.width / 2.0, "cy": self.height / 2.0 - 1.0}

    @property
    def pose(self) -> np.ndarray:
        """Camera (optical frame) to world, (4, 4)."""
        return look_at(self.position, self.target)

    def render_depth(self, objects: Sequence[ObjectObservation], layout: WorldLayout) -> np.ndarray:
        """The true depth image (H, W) in metres along the optical axis; NaN where nothing is hit."""
        from lfd_pybullet.bodies import box_body
        from lfd_pybullet.quiet import connect, pybullet

        p = connect(False)
        try:
            table = (*layout.table_size, layout.table_height)
            box_body(p, table, 0.0, (0.55, 0.4, 0.25, 1), (*layout.table_center, layout.table_height / 2.0))
            for obj in objects:
                box_body(p, obj.size, 0.0, (0.8, 0.3, 0.2, 1), obj.pose[:3], obj.pose[3:])
            pose = self.pose
            up = -pose[:3, 1]
            view = p.computeViewMatrix(list(self.position), list(self.target), up.tolist())
            proj = p.computeProjectionMatrixFOV(self.fov_deg, self.width / self.height, self.near, self.far)
            _, _, _, zbuf, _ = p.getCameraImage(
                self.width, self.height, view, proj, renderer=pybullet.ER_TINY_RENDERER, flags=0
            )
        finally:
            p.disconnect()
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(self.height, self.width)
        depth = self.far * self.near / (self.far - (self.far - self.near) * zbuf)
        depth[zbuf >= 1.0 - 1e-7] = np.nan
        return depth

    def cloud(self, depth: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """The depth image's points (H, W, 3) in the world frame; with ``noise="kinect"`` and an ``rng``, noisy."""
        k = self.intrinsics
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        if self.noise == "kinect" and rng is not None:
            depth = kinect_noise(depth, rng, self.near, self.far)
            u = u + rng.normal(0.0, _LATERAL_PX, size=u.shape)
            v = v + rng.normal(0.0, _LATERAL_PX, size=v.shape)
        x = (u - k["cx"]) * depth / k["fx"]
        y = (v - k["cy"]) * depth / k["fy"]
        pts = np.stack([x, y, depth], axis=-1)
        pose = self.pose
        return pts @ pose[:3, :3].T + pose[:3, 3]


def kinect_noise(depth: np.ndarray, rng: np.random.Generator, near: float = 0.4, far: float = 4.0) -> np.ndarray:
    """Depth (H, W) with Kinect-like axial noise, disparity quantisation and missing edge pixels (module doc)."""
    z = depth.copy()
    valid = np.isfinite(z)
    sigma = 0.0012 + 0.0019 * (np.nan_to_num(z, nan=near) - 0.4) ** 2
    z = z + rng.normal(0.0, 1.0, size=z.shape) * sigma
    disparity = 8.0 * _FB_PX_M / z  # in 1/8 pixel
    z = 8.0 * _FB_PX_M / np.round(disparity)
    filled = np.where(valid, depth, far)
    jump = np.zeros(z.shape, dtype=bool)
    dv = np.abs(np.diff(filled, axis=0)) > _EDGE_JUMP_M
    du = np.abs(np.diff(filled, axis=1)) > _EDGE_JUMP_M
    jump[1:] |= dv
    jump[:-1] |= dv
    jump[:, 1:] |= du
    jump[:, :-1] |= du
    lost = jump & (rng.random(z.shape) < _EDGE_DROP)
    z[lost | ~valid | (z < near) | (z > far)] = np.nan
    return z


def camera_from_params(camera: dict | None, owner: str) -> DepthCamera:
    """A :class:`DepthCamera` from the ``camera`` config node (None: the defaults)."""
    node = dict(camera or {})
    unknown = sorted(set(node) - set(_KEYS))
    if unknown:
        raise ParameterError(f"Unknown camera key(s) {unknown} for {owner}: expected some of {list(_KEYS)}.")
    try:
        cam = DepthCamera(
            position=tuple(float(v) for v in node.get("position", DepthCamera.position)),  # type: ignore[arg-type]
            target=tuple(float(v) for v in node.get("target", DepthCamera.target)),  # type: ignore[arg-type]
            width=int(node.get("width", DepthCamera.width)),
            height=int(node.get("height", DepthCamera.height)),
            fov_deg=float(node.get("fov_deg", DepthCamera.fov_deg)),
            noise=str(node.get("noise", DepthCamera.noise)),
            near=float(node.get("near", DepthCamera.near)),
            far=float(node.get("far", DepthCamera.far)),
        )
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"The camera of {owner} has a value of the wrong type ({exc}). Got {camera!r}.") from None
    if len(cam.position) != 3 or len(cam.target) != 3 or not np.all(np.isfinite([*cam.position, *cam.target])):
        raise ParameterError(
            f"camera.position and camera.target must be 3 finite numbers each (metres, world frame). Got {camera!r}."
        )
    if cam.noise not in ("kinect", "none"):
        raise ParameterError(f"camera.noise must be one of 'kinect', 'none'. Got {cam.noise!r} instead.")
    if not (8 <= cam.width <= 4096 and 8 <= cam.height <= 4096 and 1.0 <= cam.fov_deg <= 150.0):
        raise ParameterError(
            "camera.width and camera.height must be in [8, 4096] and camera.fov_deg in [1, 150]. "
            f"Got {cam.width}, {cam.height}, {cam.fov_deg}."
        )
    if not 0 < cam.near < cam.far:
        raise ParameterError(f"camera.near must be above 0 and below camera.far. Got {cam.near}, {cam.far}.")
    look_at(cam.position, cam.target)
    return cam


def check_camera(stage: Any) -> None:
    """A stage's ``camera`` settings checked when it is built (``None``: no camera), named after the stage."""
    if stage.camera is not None:
        camera_from_params(stage.camera, type(stage).__name__)
