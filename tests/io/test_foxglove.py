"""lfd.io.foxglove: the encoded messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd.io import foxglove


def test_the_pose_template_writes_the_bytes_json_dumps_writes():
    rng = np.random.default_rng(5)
    poses = np.column_stack(
        [rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-12, 6, (50, 1)), rng.normal(size=(50, 4))]
    )
    poses[0] = [0.0, -0.0, 1e-300, 1e300, 1.0, 0.1, 1 / 3]
    times = np.cumsum(rng.random(50) * 1e3).tolist()
    fast = foxglove.poses_in_frame_json(times, poses, "base")
    slow = [
        json.dumps(foxglove.pose_in_frame(t, p, "base"), separators=(",", ":")).encode() for t, p in zip(times, poses)
    ]
    assert fast == slow
    poses[3, 2] = np.nan
    with pytest.raises(ValueError, match="not JSON compliant"):
        foxglove.poses_in_frame_json(times, poses)
