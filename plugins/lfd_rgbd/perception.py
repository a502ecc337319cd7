"""``perception=rgbd`` and ``perception=truth``.

rgbd, on one cloud in the robot's frame: finite points only, the ``workspace`` box, a sanity check of
the unit, the supporting plane by up-constrained RANSAC (:mod:`lfd_rgbd.plane`), the points between
``min_height_m`` and ``max_height_m`` above it, Euclidean clusters (a small one whose centre lies in a
bigger one's footprint, a lid or a handle, joins it), a yaw-only oriented box per cluster
(:mod:`lfd_rgbd.boxes`), and names by where the boxes stand and their size (:mod:`lfd_rgbd.naming`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np
from scipy.spatial.transform import Rotation

from lfd.errors import DataError, ParameterError
from lfd.params import Interval
from lfd.stages import Perception
from lfd.types import ObjectObservation
from lfd_rgbd.boxes import Box, cluster, fit_box, plane_axes
from lfd_rgbd.plane import Plane, fit_plane

__all__ = ["RgbdPerception", "TruthPerception", "detection_dicts"]

_MAX_EXTENT_M = 50.0  # a cloud wider than this is not in metres


class TruthPerception(Perception):
    """The simulator's ground truth (kept for tests and as the reference): the objects as they are.

    Parameters
    ----------
    max_objects : int, optional
        More objects than this is an error (the task cannot match them).
    """

    needs_cloud: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"max_objects": [Interval(int, 1, None), None]}

    def __init__(self, max_objects: int | None = None) -> None:
        self.max_objects = max_objects

    def perceive(
        self, points: np.ndarray | None = None, *, truth: Sequence[ObjectObservation] | None = None
    ) -> tuple[ObjectObservation, ...]:
        if truth is None:
            raise DataError(
                "perception=truth has no truth to give: expected the simulator's objects, received only a cloud "
                "(a real camera or a file). Use perception=rgbd to find the objects in the cloud."
            )
        self.validate_params()
        out = tuple(truth)
        _check_count(len(out), self.max_objects)
        self.detections_ = detection_dicts(out)
        return out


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
        up = np.asarray(self.up, dtype=float) if _numbers(self.up, 3) else None
        if up is None or np.linalg.norm(up) < 1e-9:
            raise ParameterError(
                f"The 'up' parameter of RgbdPerception must be 3 finite numbers, not all 0. Got {self.up!r} instead."
            )
        if self.workspace is not None and not (
            len(self.workspace) == 2
            and all(_numbers(c, 3) for c in self.workspace)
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
        pts = self._finite(points)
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
            raise self._no_object(pts, h, len(above))
        _check_count(len(boxes), self.max_objects)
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
                "yaw_deg": None if b.yaw_deg is None else _yaw_deg(o),
                "size": o.size.tolist(),
            }
            for o, b in zip(result, self.boxes_)
        ]
        return result

    def _finite(self, points: np.ndarray | None) -> np.ndarray:
        if points is None:
            raise DataError(
                "perception=rgbd needs a point cloud: expected an (N, 3) or (H, W, 3) array, received none. "
                "Give the scene a camera (scene=sim) or a file (scene=cloud scene.path=...)."
            )
        arr = np.asarray(points, dtype=np.float64)
        if arr.ndim < 2 or arr.shape[-1] != 3:
            raise DataError(f"A point cloud must be (N, 3) or (H, W, 3): received shape {arr.shape}.")
        arr = arr.reshape(-1, 3)
        finite = arr[np.isfinite(arr).sum(axis=1) == 3]
        if len(finite) < 3:
            raise DataError(
                f"The point cloud has {len(finite)} finite point(s) of {len(arr)}: expected a depth image with "
                "valid pixels, received (almost) only NaN or inf. Check the camera's exposure and range."
            )
        coarse = finite[:: max(1, len(finite) // 20000)]  # enough to tell metres from millimetres
        extent = float(np.max(coarse.max(axis=0) - coarse.min(axis=0)))
        if extent > _MAX_EXTENT_M:
            raise DataError(
                f"The point cloud spans {extent:.0f} units: expected metres (a camera's view spans a few), received "
                "what looks like millimetres. Convert the cloud to metres (divide by 1000; for scene=cloud: "
                "scene.scale=0.001)."
            )
        if self.workspace is not None:
            lo, hi = np.asarray(self.workspace[0], float), np.asarray(self.workspace[1], float)
            inside = (finite[:, 0] >= lo[0]) & (finite[:, 0] <= hi[0]) & (finite[:, 1] >= lo[1])
            inside &= (finite[:, 1] <= hi[1]) & (finite[:, 2] >= lo[2]) & (finite[:, 2] <= hi[2])
            finite = finite[inside]
            if len(finite) < 3:
                raise DataError(
                    f"No point of the cloud lies in perception.workspace {self.workspace}: expected the table and its "
                    "objects inside it. Check the camera's pose (camera.position, camera.target) and the workspace."
                )
        return finite

    def _no_object(self, pts: np.ndarray, h: np.ndarray, n_above: int) -> DataError:
        """Why no object stands on the plane: under it (a wrong extrinsic calibration) or nowhere."""
        below = int(np.sum((h < -self.min_height_m) & (h > -self.max_height_m)))
        if below >= max(self.min_points, 10 * n_above):
            return DataError(
                f"No object on the supporting plane, but {below} points between {self.min_height_m:g} and "
                f"{self.max_height_m:g} m under it: expected the objects on the table, received them under it. The "
                "camera's pose (its extrinsic calibration) is probably upside down or mirrored; check camera.position, "
                "camera.target and perception.up."
            )
        return DataError(
            f"No object found on the plane: expected clusters of at least {self.min_points} points between "
            f"{self.min_height_m:g} and {self.max_height_m:g} m above it, received {n_above} point(s) there. "
            "Check that the objects are in perception.workspace and in the camera's view; lower "
            "perception.min_points for small or far objects."
        )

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


def _check_count(n: int, max_objects: int | None) -> None:
    if max_objects is not None and n > max_objects:
        raise DataError(
            f"{n} objects found on the plane: expected at most perception.max_objects={max_objects}. Clear the "
            "table of other things, or narrow perception.workspace."
        )


def _numbers(value: Any, n: int) -> bool:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return arr.shape == (n,) and bool(np.all(np.isfinite(arr)))


def _yaw_deg(obs: ObjectObservation) -> float:
    """The yaw (degrees) of an observation's pose about the world's z axis."""
    x, y, z, w = obs.pose[3:]
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def detection_dicts(objects: Sequence[ObjectObservation]) -> list[dict[str, Any]]:
    """``{name, position, yaw_deg, size}`` of each object (the summary's ``online.perceived``)."""
    return [
        {"name": o.name, "position": o.pose[:3].tolist(), "yaw_deg": _yaw_deg(o), "size": o.size.tolist()}
        for o in objects
    ]
