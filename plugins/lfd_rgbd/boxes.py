"""Objects above the plane: Euclidean clusters and robust yaw-only oriented boxes.

The box of a cluster stands on the plane: its z axis is the plane's normal, so only its yaw, its
footprint and its height are fitted. The yaw is the length-weighted mean direction (modulo 90
degrees) of the footprint's convex hull edges; each extent is sqrt(12) times the standard
deviation of the points along that axis (a uniform distribution's; a camera samples a face
uniformly), after the stray points beyond the inner quantiles are left out, so that noise and
stray points do not grow it as the raw hull does. The height is the median height of the top
layer of points (of a box; another object's is its highest part). An object whose footprint
does not fill its rectangle (a bottle, a mug: a disc fills pi/4 of it) has no defined yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError, cKDTree

from lfd_rgbd.plane import Plane

__all__ = ["Box", "plane_axes", "cluster", "fit_box"]

_Q = 0.01  # inner quantile of the extents
_BOX_FILL = 0.85  # a box's footprint fills its rectangle; a disc fills pi/4 = 0.785 of it


@dataclass(frozen=True)
class Box:
    """One object standing on the plane, in the frame of the points.

    Attributes
    ----------
    centre : ndarray, shape (3,)
        Centre of the box (half its height above the plane).
    yaw_deg : float or None
        Angle of the box's x axis from the plane's first axis, in [0, 90) as fitted (a box is symmetric);
        None for an object that is not a box.
    size : ndarray, shape (3,)
        Extents along the box's x, y and the plane's normal (m).
    rotation : ndarray, shape (3, 3)
        Columns: the box's axes in the points' frame.
    n_points : int
    fill : float
        Footprint hull area over its rectangle's area (about 1 for a box).
    top_m : float
        Height of its highest part above the plane (the 99.9th percentile of its points'), m.
    """

    centre: np.ndarray
    yaw_deg: float | None
    size: np.ndarray
    rotation: np.ndarray
    n_points: int
    fill: float
    top_m: float


def plane_axes(plane: Plane, reference_x: np.ndarray) -> np.ndarray:
    """Orthonormal axes (3, 3) as columns: ``reference_x`` projected on the plane, its left, the normal."""
    n = plane.normal
    e1 = reference_x - (reference_x @ n) * n
    if np.linalg.norm(e1) < 1e-6:  # reference along the normal: any other axis
        e1 = np.eye(3)[int(np.argmin(np.abs(n)))] - n * n[int(np.argmin(np.abs(n)))]
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(n, e1), n])


def cluster(points: np.ndarray, tolerance_m: float, voxel_m: float) -> np.ndarray:
    """Euclidean cluster label (N,) of each point: connected within ``tolerance_m`` (on voxel centres)."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    keys = np.floor(points / max(voxel_m, 1e-4)).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]  # one integer per voxel
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    centres = np.zeros((len(counts), 3))
    np.add.at(centres, inverse, points)
    centres /= counts[:, None]
    pairs = cKDTree(centres).query_pairs(tolerance_m, output_type="ndarray")
    m = len(centres)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    return labels[inverse]


def _quantile_span(uv: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per angle (K,): the inner-quantile low (K, 2), high (K, 2) along the rotated axes, and the area."""
    c, s = np.cos(angles), np.sin(angles)
    u = uv[:, 0:1] * c + uv[:, 1:2] * s  # (M, K)
    v = -uv[:, 0:1] * s + uv[:, 1:2] * c
    lo = np.stack([np.quantile(u, _Q, axis=0), np.quantile(v, _Q, axis=0)], axis=1)
    hi = np.stack([np.quantile(u, 1 - _Q, axis=0), np.quantile(v, 1 - _Q, axis=0)], axis=1)
    span = hi - lo
    return lo, hi, span[:, 0] * span[:, 1]


def fit_box(points: np.ndarray, plane: Plane, axes: np.ndarray) -> Box:
    """The yaw-only oriented box (:class:`Box`) of one cluster's points (M, 3)."""
    origin = -plane.offset * plane.normal
    local = (points - origin) @ axes  # (M, 3): u, v on the plane, height
    h = local[:, 2]
    top = float(np.quantile(h, 0.95))
    layer = h > top - max(0.01, 0.15 * top)
    if layer.sum() >= 30:  # narrowed to the top face's own noise: the side faces seen below it stay out
        level = float(np.median(h[layer]))
        spread = 1.4826 * float(np.median(np.abs(h[layer] - level)))
        flat = np.abs(h - level) < max(0.003, 3.0 * spread)
        layer = flat if flat.sum() >= 30 else layer
    # a box's footprint is its top face; elsewhere (or too few points) the whole cluster's shadow
    uv_all = local[:, :2]
    uv = local[layer, :2] if layer.sum() >= 30 else uv_all
    search = uv[:: max(1, len(uv) // 3000)]
    theta = _hull_yaw(uv[_hull_points(uv)])
    if theta is None:  # a degenerate footprint: the smallest inner-quantile rectangle on a grid
        coarse = np.radians(np.arange(0.0, 90.0, 1.0))
        theta = float(coarse[int(np.argmin(_quantile_span(search, coarse)[2]))])
    c, s = np.cos(theta), np.sin(theta)
    rot = np.column_stack([uv[:, 0] * c + uv[:, 1] * s, -uv[:, 0] * s + uv[:, 1] * c])
    extent, mid = _uniform_extent(rot)
    yaw = theta % (np.pi / 2)
    pitch = _pitch(uv)
    centre_uv = np.array([c * mid[0] - s * mid[1], s * mid[0] + c * mid[1]])
    try:
        hull_area = float(ConvexHull(uv_all[_hull_points(uv_all)]).volume)
    except (QhullError, ValueError):
        hull_area = 0.0
    lo_all, hi_all, _ = _quantile_span(uv_all, np.array([theta]))
    rect = float(np.prod(hi_all[0] - lo_all[0] + pitch))
    fill = hull_area / rect if rect > 0 else 0.0
    is_box = fill >= _BOX_FILL
    # a box's height: the median of its flat top; another object's: the top of its highest part
    height = float(np.median(h[layer])) if is_box else float(np.quantile(h, 0.995))
    angle = yaw if is_box else 0.0
    ca, sa = np.cos(angle), np.sin(angle)
    rotation = axes @ np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    centre = origin + axes @ np.array([centre_uv[0], centre_uv[1], height / 2.0])
    if not is_box:  # the extents along the plane's axes
        lo_p, hi_p, _ = _quantile_span(uv_all, np.array([0.0]))
        extent = (hi_p[0] - lo_p[0]) / (1 - 2 * _Q) + pitch
        mid_p = (lo_p[0] + hi_p[0]) / 2.0
        centre = origin + axes @ np.array([mid_p[0], mid_p[1], height / 2.0])
    return Box(
        centre=centre,
        yaw_deg=float(np.degrees(yaw)) if is_box else None,
        size=np.array([extent[0], extent[1], height]),
        rotation=rotation,
        n_points=len(points),
        fill=fill,
        top_m=float(np.quantile(h, 0.999)),
    )


def _uniform_extent(rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Side lengths (2,) and centre (2,) of a uniformly sampled rectangle from its points (M, 2) in its axes.

    A uniform distribution on an interval of length ``a`` has the standard deviation ``a / sqrt(12)`` (so has a
    camera's grid of pixel centres on a face: ``n`` samples at pitch ``p`` give ``p * sqrt(n**2 - 1)``).
    Points beyond the inner quantiles are left out first, and the spread of the rest divided by the
    fraction kept (a uniform trimmed to a fraction ``f`` of its points spans ``f`` of its length).
    """
    lo, hi = np.quantile(rot, _Q / 2, axis=0), np.quantile(rot, 1 - _Q / 2, axis=0)
    extent, mid = np.zeros(2), np.zeros(2)
    for k in range(2):
        kept = rot[(rot[:, k] >= lo[k]) & (rot[:, k] <= hi[k]), k]
        fraction = len(kept) / len(rot)
        extent[k] = np.sqrt(12.0) * float(np.std(kept)) / fraction
        mid[k] = float(np.mean(kept))
    return extent, mid


def _hull_points(uv: np.ndarray) -> np.ndarray:
    """Indices of the points that can be on the convex hull: the extremes of each row and column of a 2 mm grid."""
    if len(uv) < 200:
        return np.arange(len(uv))
    cells = np.floor((uv - uv.min(axis=0)) / 0.002).astype(np.int64)
    keep = np.zeros(len(uv), dtype=bool)
    for a in range(2):
        order = np.lexsort((uv[:, 1 - a], cells[:, a]))
        line = cells[order, a]
        first = np.flatnonzero(np.r_[True, line[1:] != line[:-1]])
        last = np.r_[first[1:] - 1, len(order) - 1]
        keep[order[first]] = True
        keep[order[last]] = True
    return np.flatnonzero(keep)


def _hull_yaw(uv: np.ndarray) -> float | None:
    """The footprint's direction modulo 90 degrees (radians, [0, pi/2)): the mean of its convex hull's edge
    directions, weighted by their length, in the 4-fold angle (a rectangle's four sides agree there)."""
    try:
        hull = ConvexHull(uv)
    except (QhullError, ValueError):
        return None
    ring = uv[hull.vertices]
    edges = np.roll(ring, -1, axis=0) - ring
    length = np.linalg.norm(edges, axis=1)
    angle = np.arctan2(edges[:, 1], edges[:, 0])
    mean = np.sum(length * np.exp(4j * angle))
    if abs(mean) < 1e-12:
        return None
    return float(np.angle(mean) / 4) % (np.pi / 2)


def _pitch(uv: np.ndarray) -> float:
    """The median spacing of neighbouring points on the plane (the camera's sampling pitch there)."""
    if len(uv) < 4:
        return 0.0
    sample = uv if len(uv) <= 500 else uv[:: len(uv) // 500]
    d, _ = cKDTree(uv).query(sample, k=2)
    return float(np.median(d[:, 1]))
