"""lfd.io.foxglove: the encoded messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd.io import foxglove
from lfd.io.mcap_writer import shift_stamps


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


@pytest.mark.parametrize("n", [0, 1, 40])
def test_the_path_template_writes_the_bytes_of_the_shifted_dicts(n):
    rng = np.random.default_rng(n)
    poses = np.column_stack([rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-12, 6, (n, 1)), rng.normal(size=(n, 4))])
    if n:
        poses[0] = [0.0, -0.0, 1e-300, 1e300, 1.0, 0.1, 1 / 3]
    origin = 1_766_419_200_123_456_789
    fast = foxglove.poses_in_frame_encoded(12.345678901, poses, "base", origin_ns=origin)
    slow = json.dumps(
        shift_stamps(foxglove.poses_in_frame(12.345678901, poses, "base"), origin), separators=(",", ":")
    ).encode()
    assert fast == slow
    assert json.loads(fast)["timestamp"] == {"sec": 1_766_419_212, "nsec": 469_135_690}
    if n:
        poses[-1, 5] = np.inf
        with pytest.raises(ValueError, match="not JSON compliant"):
            foxglove.poses_in_frame_encoded(0.0, poses)


def test_the_stamp_shift_reaches_stamps_under_lists_and_leaves_numbers_alone():
    message = {
        "timestamp": {"sec": 1, "nsec": 999_999_999},
        "data": [1.5, [2, 3]],
        "entities": [{"timestamp": {"sec": 0, "nsec": 5}}],
    }
    shifted = shift_stamps(message, 1)
    assert shifted == {
        "timestamp": {"sec": 2, "nsec": 0},
        "data": [1.5, [2, 3]],
        "entities": [{"timestamp": {"sec": 0, "nsec": 6}}],
    }
    assert message["timestamp"] == {"sec": 1, "nsec": 999_999_999}  # the caller's message is not changed
