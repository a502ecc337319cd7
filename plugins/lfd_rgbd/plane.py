"""The supporting plane: RANSAC restricted to planes whose normal is near the camera's up direction.

A wall or a cupboard door can hold more points than the table (the PCL mug capture): the plain
largest-plane RANSAC picks it. Here a hypothesis counts only when its normal lies within
``max_tilt_deg`` of ``up``; of those, the one with the most inliers wins, and a least-squares
refit on its inliers gives the final plane, its normal turned to point up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfd.errors import DataError

__all__ = ["Plane", "fit_plane", "voxel_downsample"]


@dataclass(frozen=True)
class Plane:
    """``normal . p + offset = 0``; ``normal`` (3,) unit, pointing to the side of ``up``."""

    normal: np.ndarray
    offset: float
    n_inliers: int

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (m) of each point (N, 3) above the plane."""
        return points @ self.normal + self.offset

    def tilt_deg(self, up: np.ndarray) -> float:
        """Angle between the plane's normal and ``up``."""
        return float(np.degrees(np.arccos(np.clip(self.normal @ up, -1.0, 1.0))))


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel of edge ``voxel_m`` (the mean of its points), (M, 3)."""
    if voxel_m <= 0 or len(points) == 0:
        return points
    keys = np.floor(points / voxel_m).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, points)
    return sums / counts[:, None]


def fit_plane(
    points: np.ndarray,
    up: np.ndarray,
    *,
    threshold_m: float = 0.01,
    max_tilt_deg: float = 20.0,
    iterations: int = 300,
    min_inliers: int = 200,
    rng: np.random.Generator,
) -> Plane:
    """The up-facing plane with the most inliers among ``points`` (N, 3).

    Raises
    ------
    DataError
        When no plane within ``max_tilt_deg`` of ``up`` has ``min_inliers`` points.
    """
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    n = len(points)
    if n < 3:
        raise DataError(f"No plane can be fitted: expected at least 3 points, received {n}.")
    cos_tilt = np.cos(np.radians(max_tilt_deg))
    # subsample for the scoring: a few thousand points are enough to rank hypotheses
    score_pts = points[rng.choice(n, size=2000, replace=False)] if n > 2000 else points
    samples = rng.integers(0, n, size=(iterations, 3))
    a, b, c = points[samples[:, 0]], points[samples[:, 1]], points[samples[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-9
    normals[ok] /= norms[ok, None]
    normals *= np.where(normals @ up < 0, -1.0, 1.0)[:, None]
    ok &= normals @ up >= cos_tilt
    best, best_count = -1, 0
    if ok.any():
        idx = np.flatnonzero(ok)
        offsets = -np.einsum("ij,ij->i", normals[idx], a[idx])
        dist = np.abs(score_pts @ normals[idx].T + offsets)  # (M, K)
        counts = (dist < threshold_m).sum(axis=0)
        k = int(np.argmax(counts))
        best, best_count = int(idx[k]), int(counts[k])
    scale = n / len(score_pts)
    if best < 0 or best_count * scale < min_inliers:
        raise DataError(
            f"No supporting plane found: expected a plane within {max_tilt_deg:g} degrees of the up direction "
            f"{np.round(up, 3).tolist()} holding at least {min_inliers} points (within {threshold_m:g} m), received "
            f"{'no such plane' if best < 0 else f'at most {int(best_count * scale)} points on one'}. Check that the "
            "camera sees the table, that perception.up is the table's normal in the cloud's frame, and "
            "perception.workspace."
        )
    normal = normals[best]
    offset = -float(normal @ a[best])
    for _ in range(2):  # least-squares refit on the inliers
        inl = points[np.abs(points @ normal + offset) < threshold_m]
        centre = inl.mean(axis=0)
        _, _, vt = np.linalg.svd(inl - centre, full_matrices=False)
        normal = vt[2] if vt[2] @ up >= 0 else -vt[2]
        offset = -float(normal @ centre)
    return Plane(normal=normal, offset=offset, n_inliers=int(len(inl)))
