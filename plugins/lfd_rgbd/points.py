"""The cloud that ``perception=rgbd`` works on, and why it found nothing.

:func:`finite_points`: finite points only, a sanity check of the unit (a cloud wider than
:data:`MAX_EXTENT_M` is not in metres), the ``workspace`` box; :func:`no_object_error`: an empty
table, or objects *under* the plane (a camera pose upside down or mirrored).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.errors import DataError

__all__ = ["MAX_EXTENT_M", "finite_points", "no_object_error", "numbers"]

MAX_EXTENT_M = 50.0  # a cloud wider than this is not in metres


def finite_points(points: np.ndarray | None, workspace: Sequence[Sequence[float]] | None) -> np.ndarray:
    """The finite points (N, 3) of a cloud (N, 3) or (H, W, 3), in metres (checked), inside ``workspace``."""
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
    if extent > MAX_EXTENT_M:
        raise DataError(
            f"The point cloud spans {extent:.0f} units: expected metres (a camera's view spans a few), received "
            "what looks like millimetres. Convert the cloud to metres (divide by 1000; for scene=cloud: "
            "scene.scale=0.001)."
        )
    if workspace is not None:
        lo, hi = np.asarray(workspace[0], float), np.asarray(workspace[1], float)
        inside = (finite[:, 0] >= lo[0]) & (finite[:, 0] <= hi[0]) & (finite[:, 1] >= lo[1])
        inside &= (finite[:, 1] <= hi[1]) & (finite[:, 2] >= lo[2]) & (finite[:, 2] <= hi[2])
        finite = finite[inside]
        if len(finite) < 3:
            raise DataError(
                f"No point of the cloud lies in perception.workspace {workspace}: expected the table and its "
                "objects inside it. Check the camera's pose (camera.position, camera.target) and the workspace."
            )
    return finite


def no_object_error(
    h: np.ndarray, n_above: int, min_height_m: float, max_height_m: float, min_points: int
) -> DataError:
    """Why no object stands on the plane, given the points' heights ``h`` (N,) above it: under it (a wrong
    extrinsic calibration) or nowhere."""
    below = int(np.sum((h < -min_height_m) & (h > -max_height_m)))
    if below >= max(min_points, 10 * n_above):
        return DataError(
            f"No object on the supporting plane, but {below} points between {min_height_m:g} and "
            f"{max_height_m:g} m under it: expected the objects on the table, received them under it. The "
            "camera's pose (its extrinsic calibration) is probably upside down or mirrored; check camera.position, "
            "camera.target and perception.up."
        )
    return DataError(
        f"No object found on the plane: expected clusters of at least {min_points} points between "
        f"{min_height_m:g} and {max_height_m:g} m above it, received {n_above} point(s) there. "
        "Check that the objects are in perception.workspace and in the camera's view; lower "
        "perception.min_points for small or far objects."
    )


def numbers(value: Any, n: int) -> bool:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return arr.shape == (n,) and bool(np.all(np.isfinite(arr)))
