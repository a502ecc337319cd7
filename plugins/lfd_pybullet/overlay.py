"""What a person needs on the preview's frames: the time, each arm's phase, the predicted outcome, the path.

:func:`camera` is the view of :meth:`lfd_pybullet.world.World.render` (eye, target, field of
view) as matrices, :func:`project` takes world points to pixels with them (OpenGL's lookAt and
perspective, as ``pybullet.computeViewMatrix`` and ``computeProjectionMatrixFOV`` build them),
and :func:`draw_overlays` draws, on every frame, each arm's planned tool path (the whole run's,
in the arm's colour, with the part already travelled drawn bold), the time, the phase of each arm
and the predicted outcome.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["EYE", "TARGET", "FOV_DEG", "camera", "project", "draw_overlays"]

EYE = (2.35, -1.45, 2.05)
TARGET = (0.55, 0.0, 0.95)
FOV_DEG = 50.0
ARM_RGB = {"left": (40, 110, 230), "right": (230, 120, 30)}


def camera(width: int, height: int, eye: Sequence[float] = EYE, target: Sequence[float] = TARGET) -> np.ndarray:
    """The (4, 4) matrix ``projection @ view`` of the rendering camera."""
    e, c, up = np.asarray(eye, float), np.asarray(target, float), np.array([0.0, 0.0, 1.0])
    f = (c - e) / np.linalg.norm(c - e)
    s = np.cross(f, up) / np.linalg.norm(np.cross(f, up))
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ e
    near, far, aspect = 0.05, 10.0, width / height
    top = 1.0 / np.tan(np.radians(FOV_DEG) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = top / aspect, top
    proj[2, 2], proj[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj @ view


def project(matrix: np.ndarray, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (n, 2) of world points (n, 3); points behind the camera are NaN."""
    h = np.column_stack([points, np.ones(len(points))]) @ matrix.T
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = h[:, :2] / h[:, 3:4]
    px = np.column_stack([(ndc[:, 0] + 1) * 0.5 * width, (1 - ndc[:, 1]) * 0.5 * height])
    px[h[:, 3] <= 0] = np.nan
    return px


def draw_overlays(
    frames: np.ndarray,
    times: np.ndarray,
    phases: list[dict[str, str]],
    tracks: dict[str, np.ndarray],
    outcome: str,
    ok: bool,
    indices: Sequence[int] | None = None,
) -> np.ndarray:
    """``frames`` (F, H, W, 3) with the overlays drawn; ``phases[f]`` is each arm's phase at frame ``f``.

    ``indices`` (F,): the frame number of each of ``frames`` among ``times`` (default 0, 1, ...), when
    they are a share of the run's frames.
    """
    from PIL import Image, ImageDraw, ImageFont

    n, height, width = frames.shape[:3]
    scale = max(1, width // 320)
    font = ImageFont.load_default(size=11 * scale)
    matrix = camera(width, height)
    paths = {arm: project(matrix, np.asarray(track)[:, :3], width, height) for arm, track in tracks.items()}
    out = np.empty_like(frames)
    for i, f in enumerate(range(n) if indices is None else indices):
        image = Image.fromarray(frames[i])
        draw = ImageDraw.Draw(image)
        for arm, px in paths.items():
            colour = ARM_RGB.get(arm, (200, 200, 200))
            points = [tuple(p) for p in px.tolist() if np.isfinite(p).all()]
            if len(points) > 1:
                draw.line(points, fill=colour, width=scale)
                done = [tuple(p) for p in px[: f + 1].tolist() if np.isfinite(p).all()]
                if len(done) > 1:
                    draw.line(done, fill=colour, width=3 * scale)
        lines = [f"t = {times[f] - times[0]:5.1f} s"]
        lines += [f"{arm}: {phase}" for arm, phase in phases[f].items()]
        draw.rectangle((0, 0, 150 * scale, (12 * len(lines) + 6) * scale), fill=(0, 0, 0))
        for k, text in enumerate(lines):
            arm = text.split(":", 1)[0]
            draw.text((4 * scale, (3 + 12 * k) * scale), text, fill=ARM_RGB.get(arm, (255, 255, 255)), font=font)
        band = (30, 140, 60) if ok else (190, 40, 40)
        draw.rectangle((0, height - 16 * scale, width, height), fill=band)
        draw.text((4 * scale, height - 14 * scale), f"predicted: {outcome}", fill=(255, 255, 255), font=font)
        out[i] = np.asarray(image)
    return out
