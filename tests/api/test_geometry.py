"""Box geometry of the plugin-author API (lfd/geometry.py): symmetric turns, relations, distances."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import geometry


def test_box_symmetry_picks_the_smallest_turn(synth):
    demo = synth.box("B")
    for deg, want in ((170.0, -10.0), (80.0, -10.0), (30.0, 30.0)):
        assert np.degrees(geometry.box_yaw_delta(demo, synth.box("B", yaw_rad=np.radians(deg)))) == pytest.approx(want)
    long_box = synth.box("B").__class__("L", synth.box("B").pose, [0.1, 0.05, 0.05])
    turned = long_box.__class__("L", synth.box("B", yaw_rad=np.radians(100.0)).pose, long_box.size)
    assert np.degrees(geometry.box_yaw_delta(long_box, turned)) == pytest.approx(-80.0)


def test_relation_and_distance(synth):
    c = synth.box("C")
    top = c.pose[2] + c.size[2] / 2
    on = synth.box("A", c.pose[:2])
    on = on.__class__("A", np.r_[on.pose[:2], top + 0.03, on.pose[3:]], on.size)
    beside = synth.box("B", (c.pose[0], c.pose[1] - 0.12))
    far = synth.box("B", (c.pose[0], c.pose[1] - 0.4))
    assert [geometry.relation(o, c) for o in (on, beside, far)] == ["on", "next_to", "apart"]
    assert geometry.footprint_gap(beside, c) == pytest.approx(0.02)
    assert geometry.point_box_distance(c.pose[:3], c) == 0.0
    assert geometry.point_box_distance(c.pose[:3] + [0, 0, 0.1], c) == pytest.approx(0.07)
