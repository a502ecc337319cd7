"""``scene=cloud``: the online phase's objects from a point-cloud file, seen through the configured perception.

``scene.path`` is a ``.pcd`` (ascii, binary, binary_compressed; organized or not) or ``.ply`` file, or a
ROS 2 bag (a rosbag2 folder, ``.db3`` or ``.mcap``) whose first ``sensor_msgs/PointCloud2`` (or depth
``Image`` with its ``CameraInfo``) message on ``scene.topic`` is the view (:mod:`lfd_rgbd.bags`).
Its points are in the camera's optical frame (z forward, x right, y down; ``scene.frame=camera``,
the default), placed in the robot's frame by the camera's pose ``camera.position`` looking at
``camera.target``; or already in the robot's frame (``scene.frame=robot``); or, for a bag, placed by
the bag's own tf from ``scene.base_frame`` to the message's frame (``scene.frame=tf``). ``scene.scale``
converts the file's unit to metres (0.001 for millimetres).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError, ParameterError
from lfd.geometry import look_at
from lfd.params import Interval, Options
from lfd.stages import ScenePerception
from lfd.types import ObjectObservation

__all__ = ["CloudScene", "build_perception"]

_DEFAULT_PERCEPTION = {"name": "rgbd"}


def build_perception(node: dict | None, owner: str) -> Any:
    """The perception stage of a config node (``${perception}``), through the registry."""
    from lfd.plugins import create

    params = dict(_DEFAULT_PERCEPTION if node is None else node)
    name = params.pop("name", None)
    if not isinstance(name, str):
        raise ParameterError(f"The 'perception' parameter of {owner} must name a perception (rgbd). Got {node!r}.")
    return create("perception", name, **params)


class CloudScene(ScenePerception):
    """Perceived objects from a point-cloud file.

    Parameters
    ----------
    path : str
        The ``.pcd`` or ``.ply`` file, or a ROS 2 bag.
    topic : str, optional
        The bag's cloud or depth image topic (None: its first PointCloud2 topic, else its first Image topic).
    frame : {"camera", "robot", "tf"}
        The frame the file's points are in (``tf``: a bag's, placed by its tf messages).
    base_frame : str
        The robot's frame in the bag's tf tree (``scene.frame=tf``).
    scale : float
        Multiplies the file's coordinates to give metres.
    camera : dict, optional
        ``{position, target}`` of the camera in the robot's frame (``${camera}``).
    perception : dict, optional
        The perception's config (``${perception}``); it must read clouds (rgbd).
    obstacles : list of dict, optional
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str],
        "topic": [str, None],
        "frame": [Options(("camera", "robot", "tf"))],
        "base_frame": [str],
        "scale": [Interval(float, 0, None, closed="neither")],
        "camera": [dict, None],
        "perception": [dict, None],
        "obstacles": [list, tuple, None],
    }

    def __init__(
        self,
        path: str = "",
        topic: str | None = None,
        frame: str = "camera",
        base_frame: str = "base_link",
        scale: float = 1.0,
        camera: dict | None = None,
        perception: dict | None = None,
        obstacles: list | None = None,
    ) -> None:
        self.path = path
        self.topic = topic
        self.frame = frame
        self.base_frame = base_frame
        self.scale = scale
        self.camera = camera
        self.perception = perception
        self.obstacles = obstacles

    def points(self) -> np.ndarray:
        """The file's points in the robot's frame (metres), (N, 3) or (H, W, 3)."""
        from lfd_rgbd.readers import read_cloud

        self.validate_params()
        if not self.path:
            raise ParameterError("scene=cloud needs scene.path: the .pcd or .ply file of the camera's view.")
        from lfd_rgbd.bags import bag_transform, is_bag, read_bag_cloud

        path = Path(self.path)
        frame_id = ""
        if is_bag(path):
            pts, frame_id = read_bag_cloud(path, self.topic)
        else:
            pts = read_cloud(path)
        pts = pts * self.scale
        if self.frame == "robot":
            return pts
        if self.frame == "tf":
            if not is_bag(path):
                raise ParameterError(f"scene.frame=tf places a ROS 2 bag's cloud by its tf: {path} is not a bag.")
            pose = bag_transform(path, frame_id, self.base_frame)
            return pts @ pose[:3, :3].T + pose[:3, 3]
        cam = self.camera or {}
        if "position" not in cam or "target" not in cam:
            raise ParameterError(
                "scene=cloud with scene.frame=camera needs the camera's pose: camera.position and camera.target "
                f"in the robot's frame. Got camera={self.camera!r}."
            )
        pose = look_at(cam["position"], cam["target"])
        return pts @ pose[:3, :3].T + pose[:3, 3]

    def perceive(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        stage = build_perception(self.perception, type(self).__name__)
        if not stage.needs_cloud:
            raise DataError(
                f"scene=cloud reads a cloud, but perception={type(stage).__name__} does not look at one: expected a "
                "perception that finds objects in points. Use perception=rgbd."
            )
        pts = self.points()
        objects = stage.perceive(pts)
        flat = pts.reshape(-1, 3)
        flat = flat[np.isfinite(flat).all(axis=1)]
        self._details = {"detections": stage.detections_, "cloud": flat[:: -(-len(flat) // 20000) or 1]}
        return objects

    def perception_details(self) -> dict[str, Any] | None:
        return getattr(self, "_details", None)
