"""Where each arm puts what it picked (lfd/online/placements.py)."""

from __future__ import annotations

from lfd.online.placements import placements


def test_placements_describe_the_demonstration(assembly):
    got = [(p.arm, p.pick, p.place, p.relation) for p in placements(assembly)]
    assert got == [("left", "left_pick_1", "left_place_1", "on"), ("right", "right_pick_1", "right_place_1", "next_to")]
