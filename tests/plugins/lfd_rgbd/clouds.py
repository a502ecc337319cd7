"""Small synthetic tabletop clouds and point-cloud files for the rgbd perception's tests (numpy only)."""

from __future__ import annotations

import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

TABLE_Z = 0.75
#: (name, centre x, centre y, yaw deg, size x, y, z): boxes like the cell's A, B, C
BOXES = (
    ("A", 0.65, 0.30, 10.0, 0.06, 0.06, 0.06),
    ("B", 0.65, -0.30, 30.0, 0.08, 0.08, 0.06),
    ("C", 0.75, 0.0, 0.0, 0.12, 0.12, 0.06),
)


def tabletop(
    boxes: Sequence[tuple] = BOXES,
    *,
    pitch: float = 0.003,
    noise_m: float = 0.001,
    seed: int = 0,
    table: tuple[float, float, float, float] = (0.35, 1.15, -0.7, 0.7),
    nan_fraction: float = 0.0,
) -> np.ndarray:
    """A top-down view (N, 3) of a table at z = 0.75 with boxes standing on it, in the robot's frame."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(table[0], table[1], pitch), np.arange(table[2], table[3], pitch), indexing="ij")
    x, y = x.ravel(), y.ravel()
    z = np.full_like(x, TABLE_Z)
    for _, cx, cy, yaw, sx, sy, sz in boxes:
        c, s = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
        u = (x - cx) * c + (y - cy) * s
        v = -(x - cx) * s + (y - cy) * c
        inside = (np.abs(u) <= sx / 2) & (np.abs(v) <= sy / 2)
        z[inside] = np.maximum(z[inside], TABLE_Z + sz)
    pts = np.column_stack([x, y, z + rng.normal(0.0, noise_m, size=len(z))])
    if nan_fraction:
        pts[rng.random(len(pts)) < nan_fraction] = np.nan
    return pts


def lzf_literal(data: bytes) -> bytes:
    """An LZF stream of literal runs only (valid liblzf input)."""
    out = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i : i + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


def write_pcd(path: Path, points: np.ndarray, fmt: str = "binary", organized: tuple[int, int] | None = None) -> Path:
    """Write x, y, z (float32) and a dummy rgb as PCD ``ascii``, ``binary`` or ``binary_compressed``."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = len(pts)
    width, height = organized if organized else (n, 1)
    rgb = np.full(n, 0x00FF8040, dtype=np.uint32)
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\n"
        f"COUNT 1 1 1 1\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {fmt}\n"
    )
    if fmt == "ascii":
        body = "".join(f"{p[0]:.7g} {p[1]:.7g} {p[2]:.7g} {c}\n" for p, c in zip(pts, rgb)).encode()
    elif fmt == "binary":
        rec = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
        rec["x"], rec["y"], rec["z"], rec["rgb"] = pts[:, 0], pts[:, 1], pts[:, 2], rgb
        body = rec.tobytes()
    else:  # binary_compressed: each field a column, then LZF
        raw = b"".join(np.ascontiguousarray(pts[:, k]).astype("<f4").tobytes() for k in range(3)) + rgb.tobytes()
        packed = lzf_literal(raw)
        body = struct.pack("<II", len(packed), len(raw)) + packed
    path.write_bytes(head.encode() + body)
    return path


def write_ply(path: Path, points: np.ndarray, fmt: str = "binary_little_endian") -> Path:
    """Write x, y, z (float32) as PLY ``ascii``, ``binary_little_endian`` or ``binary_big_endian``."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    head = (
        f"ply\nformat {fmt} 1.0\ncomment lfd test\nelement vertex {len(pts)}\n"
        "property float x\nproperty float y\nproperty float z\nproperty uchar red\nend_header\n"
    )
    if fmt == "ascii":
        body = "".join(f"{p[0]:.7g} {p[1]:.7g} {p[2]:.7g} 7\n" for p in pts).encode()
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        rec = np.zeros(len(pts), dtype=[("x", order + "f4"), ("y", order + "f4"), ("z", order + "f4"), ("r", "u1")])
        rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
        body = rec.tobytes()
    path.write_bytes(head.encode() + body)
    return path
