"""``within_joint_limits``: a joint target on its limit is inside (pybullet's IK clamps to the range)."""

from __future__ import annotations

import types

import numpy as np

from lfd_pybullet.limits import position_margins


def _world(lower: list[float], upper: list[float]) -> types.SimpleNamespace:
    names = [f"joint_{i}" for i in range(len(lower))]
    return types.SimpleNamespace(_limits=np.column_stack([lower, upper]), joint_names=lambda arm: names)


def test_a_target_on_the_limit_is_inside_and_one_beyond_is_not():
    world = _world([-1.0, -2.0], [1.0, 2.0])
    on = {"left": [(0.0, np.array([0.0, 0.0]), False), (7.64, np.array([0.5, 2.0]), False)]}
    ok, out = position_margins(world, on)
    assert ok and out["left"] == {"margin_rad": 0.0, "joint": "joint_1", "t": 7.64, "inside": True}
    beyond = {"left": [(1.0, np.array([-1.001, 0.0]), False)]}
    ok, out = position_margins(world, beyond)
    assert not ok and out["left"]["joint"] == "joint_0" and out["left"]["margin_rad"] < 0
