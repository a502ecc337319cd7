"""``perception=rgbd`` (and ``perception=truth``, :mod:`lfd_rgbd.truth`, importable from here).

rgbd, on one cloud in the robot's frame: finite points only, the ``workspace`` box, a sanity check of
the unit (:mod:`lfd_rgbd.points`), the supporting plane by up-constrained RANSAC (:mod:`lfd_rgbd.plane`),
the points between ``min_height_m`` and ``max_height_m`` above it, Euclidean clusters (a small one whose
centre lies in a bigger one's footprint, a lid or a handle, joins it), a yaw-only oriented box per cluster
(:mod:`lfd_rgbd.boxes`), and names by where the boxes stand and their size (:mod:`lfd_rgbd.naming`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np
from scipy.spatial.transform import Rotation

from lfd.errors import ParameterError
from lfd.params import Interval
from lfd.stages import Perception
from lfd.types import ObjectObservation
from lfd_rgbd.boxes import Box, cluster, fit_box, plane_axes
from lfd_rgbd.plane import Plane, fit_plane
from lfd_rgbd.points import finite_points, no_object_error, numbers
from lfd_rgbd.truth import TruthPerception, check_count, detection_dicts, yaw_deg

__all__ = ["RgbdPerception", "TruthPerception", "detection_dicts"]


class RgbdPerception(Perception):
    """Objects standing on a plane, from a depth image's point cloud.

    Parameters
    ----------
    up : list of 3 float
        The table's normal (the camera's up direction) in the points' frame; ``[0, 0, 1]`` in the robot's.
    max_tilt_deg : float
        Largest angle between ``up`` and the supporting plane's normal.
    workspace : list of 2 lists of 3 float, optional
        ``[[x_min, y_min, z_min], [x_max, y_max, z_max]]`` in the points' frame; points outside are ignored.
    plane_threshold_m : float
        RANSAC inlier distance.
    cluster_tolerance_m : float
        Points closer than this belong to one object.
    voxel_m : float
        Voxel edge of the clustering (and of the plane search's sample).
    min_height_m, max_height_m : float
        Points between these heights above the plane are object points.
    min_points : int
        Smaller clusters are noise.
    objects : dict, optional
        Known objects ``{name: {position: [x, y], size: [sx, sy, sz], ...}}`` (the cell's, ``${cell.objects}``):
        a box standing near one with its size takes its name; others are ``object_<k>``.
    max_objects : int, optional
        More objects than this is an error (the task cannot match them).
    seed : int
        Seed of RANSAC.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "up": [list, tuple],
        "max_tilt_deg": [Interval(float, 0, 89)],
        "workspace": [list, tuple, None],
        "plane_threshold_m": [Interval(float, 0, 0.2, closed="right")],
        "cluster_tolerance_m": [Interval(float, 0, 0.5, closed="right")],
        "voxel_m": [Interval(float, 0, 0.1)],
        "min_height_m": [Interval(float, 0, 1)],
        "max_height_m": [Interval(float, 0, 5, closed="right")],
        "min_points": [Interval(int, 1, None)],
        "objects": [dict, None],
        "max_objects": [Interval(int, 1, None), None],
        "seed": [Interval(int, 0, None)],
    }

    def __init__(
        self,
        up: Sequence[float] = (0.0, 0.0, 1.0),
        max_tilt_deg: float = 20.0,
        workspace: Sequence[Sequence[float]] | None = None,
        plane_threshold_m: float = 0.01,
        cluster_tolerance_m: float = 0.02,
        voxel_m: float = 0.005,
        min_height_m: float = 0.012,
        max_height_m: float = 0.5,
        min_points: int = 30,
        objects: dict | None = None,
        max_objects: int | None = None,
        seed: int = 0,
    ) -> None:
        self.up = up
        self.max_tilt_deg = max_tilt_deg
        self.workspace = workspace
        self.plane_threshold_m = plane_threshold_m
        self.cluster_tolerance_m = cluster_tolerance_m
        self.voxel_m = voxel_m
        self.min_height_m = min_height_m
        self.max_height_m = max_height_m
        self.min_points = min_points
        self.objects = objects
        self.max_objects = max_objects
        self.seed = seed

    def validate_params(self) -> None:
        super().validate_params()
        up = np.asarray(self.up, dtype=float) if numbers(self.up, 3) else None
        if up is None or np.linalg.norm(up) < 1e-9:
            raise ParameterError(
                f"The 'up' parameter of RgbdPerception must be 3 finite numbers, not all 0. Got {self.up!r} instead."
            )
        if self.workspace is not None and not (
            len(self.workspace) == 2
            and all(numbers(c, 3) for c in self.workspace)
            and np.all(np.asarray(self.workspace[0], float) < np.asarray(self.workspace[1], float))
        ):
            raise ParameterError(
                "The 'workspace' parameter of RgbdPerception must be [[x_min, y_min, z_min], [x_max, y_max, z_max]] "
                f"with each minimum below its maximum, or null. Got {self.workspace!r} instead."
            )
        if self.min_height_m >= self.max_height_m:
            raise ParameterError(
                "The 'min_height_m' parameter of RgbdPerception must be below max_height_m. "
                f"Got {self.min_height_m} and {self.max_height_m} instead."
            )

    def perceive(
        self, points: np.ndarray | None = None, *, truth: Sequence[ObjectObservation] | None = None
    ) -> tuple[ObjectObservation, ...]:
        """The boxes on the table, named; ``plane_`` and ``detections_`` describe what was seen."""
        self.validate_params()
        pts = finite_points(points, self.workspace)
        up = np.asarray(self.up, dtype=float)
        up /= np.linalg.norm(up)
        rng = np.random.default_rng(self.seed)
        sample = pts[rng.choice(len(pts), size=min(len(pts), 20000), replace=False)]
        plane = fit_plane(
            sample,
            up,
            threshold_m=self.plane_threshold_m,
            max_tilt_deg=self.max_tilt_deg,
            min_inliers=max(50, int(0.02 * len(sample))),
            rng=rng,
        )
        self.plane_ = plane
        h = plane.height(pts)
        above = pts[(h > self.min_height_m) & (h < self.max_height_m)]
        boxes = self._boxes(above, plane, up)
        if not boxes:
            raise no_object_error(h, len(above), self.min_height_m, self.max_height_m, self.min_points)
        check_count(len(boxes), self.max_objects)
        names = self._names(boxes)
        boxes = [self._near_reference(name, box) for name, box in zip(names, boxes)]
        out = []
        for name, box in zip(names, boxes):
            quat = Rotation.from_matrix(box.rotation).as_quat()  # x, y, z, w: lfd's order
            out.append(ObjectObservation(name, np.concatenate([box.centre, quat]), box.size))
        order = np.argsort(names)
        self.boxes_ = [boxes[i] for i in order]
        result = tuple(out[i] for i in order)
        self.detections_ = [
            {
                "name": o.name,
                "position": o.pose[:3].tolist(),
                "yaw_deg": None if b.yaw_deg is None else yaw_deg(o),
                "size": o.size.tolist(),
            }
            for o, b in zip(result, self.boxes_)
        ]
        return result

    def _boxes(self, above: np.ndarray, plane: Plane, up: np.ndarray) -> list[Box]:
        if len(above) < self.min_points:
            return []
        labels = cluster(above, self.cluster_tolerance_m, self.voxel_m)
        groups = [above[labels == k] for k in np.unique(labels)]
        groups = sorted((g for g in groups if len(g) >= self.min_points), key=len, reverse=True)
        reference_x = np.eye(3)[0] if abs(up[0]) < 0.9 else np.eye(3)[1]
        axes = plane_axes(plane, reference_x)
        groups = _merge_parts(groups, axes, 2 * self.cluster_tolerance_m)
        return [fit_box(g, plane, axes) for g in groups]

    def _near_reference(self, name: str, box: Box) -> Box:
        """The box's yaw among its equivalents (quarter turns, the footprint's sides swapped for an odd one)
        nearest its known object's ``yaw_deg`` (0 for others): a box seen turned by 90 degrees is the same box,
        and the task's grasps are learned in the known orientation."""
        if box.yaw_deg is None:
            return box
        spec = (self.objects or {}).get(name) or {}
        reference = float(spec.get("yaw_deg", 0.0)) if isinstance(spec, dict) else 0.0
        k = int(np.round((reference - box.yaw_deg) / 90.0))
        if k == 0:
            return box
        c, s = np.cos(np.radians(90.0 * k)), np.sin(np.radians(90.0 * k))
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        size = box.size[[1, 0, 2]] if k % 2 else box.size
        return replace(box, yaw_deg=box.yaw_deg + 90.0 * k, size=size, rotation=box.rotation @ turn)

    def _names(self, boxes: list[Box]) -> list[str]:
        from lfd_rgbd.naming import assign_names

        if getattr(self, "known_", None) is None:
            self.known_: dict[str, tuple[np.ndarray, np.ndarray]] = {}
            for name, spec in (self.objects or {}).items():
                self.known_[str(name)] = (np.asarray(spec["position"], float), np.asarray(spec["size"], float))
        positions = np.array([b.centre for b in boxes])
        sizes = np.array([b.size for b in boxes])
        return assign_names(positions, sizes, self.known_)


def _merge_parts(groups: list[np.ndarray], axes: np.ndarray, reach_m: float) -> list[np.ndarray]:
    """Join a smaller cluster to a bigger one (a lid, a handle) when its footprint centre lies in the bigger's
    footprint, or when it has under a tenth of the bigger's points and comes within ``reach_m`` of them."""
    from scipy.spatial import cKDTree

    kept: list[np.ndarray] = []
    for g in groups:  # biggest first
        uv = (g @ axes)[:, :2]
        centre = uv.mean(axis=0)
        for i, k in enumerate(kept):
            kuv = (k @ axes)[:, :2]
            inside = bool(np.all(centre >= kuv.min(axis=0)) and np.all(centre <= kuv.max(axis=0)))
            near = len(g) * 10 < len(k) and float(cKDTree(k[:: max(1, len(k) // 5000)]).query(g)[0].min()) < reach_m
            if inside or near:
                kept[i] = np.vstack([k, g])
                break
        else:
            kept.append(g)
    return kept
