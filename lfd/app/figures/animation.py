"""Writing the preview animation (GIF) from rendered frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def save_animation(path: Path, frames: np.ndarray, frame_times: np.ndarray | None = None) -> Path:
    """Save ``frames`` (F, H, W, 3) uint8 as an animated GIF at the frames' own pace.

    Returns
    -------
    Path
        ``path``.
    """
    from PIL import Image

    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    if frame_times is not None and len(frame_times) > 1:
        duration_ms = max(20, int(1000 * float(np.median(np.diff(frame_times)))))
    else:
        duration_ms = 100
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration_ms, loop=0)
    return path
