"""Quaternion maths on arrays, scalar LAST: ``q = (qx, qy, qz, qw)``.

All functions take ``(..., 4)`` arrays and broadcast over the leading axes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "normalize",
    "make_continuous",
    "to_hemisphere",
    "angle_deg",
    "wxyz_to_xyzw",
    "multiply",
    "conjugate",
    "rotate",
    "from_axis_angle",
    "from_matrix",
]


def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions, shape (..., 4). Zero-norm rows are left as they are."""
    q = np.asarray(q, dtype=np.float64)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    return np.divide(q, norm, out=q.copy(), where=norm > 0)


def make_continuous(q: np.ndarray) -> np.ndarray:
    """Flip signs so that consecutive quaternions lie in the same hemisphere.

    ``q`` and ``-q`` are the same rotation; a recorder may switch between them
    from one sample to the next, which would look like a jump to DTW and GMM.

    Parameters
    ----------
    q : ndarray, shape (n, 4)

    Returns
    -------
    ndarray, shape (n, 4)
    """
    q = np.array(q, dtype=np.float64)
    if len(q) < 2:
        return q
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])
    return q * flips[:, None]


def to_hemisphere(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Flip the whole series ``q`` (n, 4) if its mean points away from ``ref`` (4,)."""
    q = np.asarray(q, dtype=np.float64)
    return -q if float(np.dot(q.mean(axis=0), ref)) < 0 else q.copy()


def angle_deg(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Rotation angle between two (arrays of) unit quaternions, in degrees, in [0, 180]."""
    dot = np.abs(np.sum(normalize(q1) * normalize(q2), axis=-1))
    return np.degrees(2.0 * np.arccos(np.clip(dot, -1.0, 1.0)))


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Reorder scalar-first quaternions (..., 4) to lfd's scalar-last order."""
    q = np.asarray(q)
    return np.concatenate([q[..., 1:4], q[..., :1]], axis=-1)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of scalar-last quaternions (..., 4)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion (..., 4)."""
    q = np.array(q, dtype=np.float64)
    q[..., :3] *= -1.0
    return q


def rotate(q: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4)."""
    q = np.asarray(q, float)
    v = np.asarray(v, float)
    u, w = q[..., :3], q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def from_axis_angle(axis: ArrayLike, angle_rad: float | np.ndarray) -> np.ndarray:
    """Quaternion (..., 4) of a rotation by ``angle_rad`` about the unit ``axis`` (3,)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    half = 0.5 * np.asarray(angle_rad, float)[..., None]
    return np.concatenate([axis * np.sin(half), np.cos(half)], axis=-1)


def from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit scalar-last quaternion (4,) of a rotation matrix (3, 3), with w >= 0.

    Shepperd's method: divide by the largest of the four candidate magnitudes,
    so that the result stays accurate near 180-degree rotations.
    """
    R = np.asarray(R, float)
    trace = np.trace(R)
    candidates = np.array([R[0, 0], R[1, 1], R[2, 2], trace])
    k = int(np.argmax(candidates))
    if k == 3:
        w = 0.5 * np.sqrt(1.0 + trace)
        q = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1], 4 * w * w]) / (4 * w)
    else:
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        r = np.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        q = np.empty(4)
        q[i] = 0.5 * r
        q[j] = (R[j, i] + R[i, j]) / (2 * r)
        q[m] = (R[m, i] + R[i, m]) / (2 * r)
        q[3] = (R[m, j] - R[j, m]) / (2 * r)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q
