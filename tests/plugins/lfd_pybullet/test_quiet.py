"""pybullet's C-level console output (the build banner, ``argv[0]=``) goes to lfd's DEBUG log, not the console."""

from __future__ import annotations

import logging
import os

import pytest

pytest.importorskip("pybullet")

from lfd_pybullet.quiet import quiet_stdio


def test_what_c_code_writes_to_the_descriptors_is_logged_at_debug(capfd, caplog):
    with caplog.at_level(logging.DEBUG, logger="lfd.pybullet"), quiet_stdio():
        os.write(1, b"argv[0]=\n")
        os.write(2, b"pybullet build time: today\n")
    os.write(1, b"after\n")
    out, err = capfd.readouterr()
    assert out == "after\n" and err == ""  # the descriptors are back
    assert caplog.messages == ["pybullet printed: argv[0]= | pybullet build time: today"]


def test_building_a_world_prints_nothing(capfd):
    from lfd_pybullet.world import World

    world = World(robot="kuka_iiwa")
    world.close()
    out, err = capfd.readouterr()
    assert "argv[0]" not in out + err and "build time" not in out + err
