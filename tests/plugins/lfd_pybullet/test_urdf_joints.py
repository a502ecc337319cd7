"""lfd.io.urdf_joints against pybullet: the joint transforms of the cell's URDF, composed from ``world``,
put every link where the simulator has it, for random joint angles of both arms."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import geometry as geo
from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.io.urdf_joints import joint_tracks, parse_joints

pytest.importorskip("pybullet", reason="the comparison needs the simulated cell")

from lfd_pybullet.world import World


@pytest.mark.parametrize("robot", ["ur10", "kuka_iiwa"])
def test_composed_joint_transforms_match_pybullets_link_frames(robot):
    world = World(robot=robot)
    rng = np.random.default_rng(3)
    names, angles = [], []
    for arm in ("left", "right"):
        q = rng.uniform(-1.5, 1.5, len(world._joints[arm]))
        for j, a in zip(world._joints[arm], q):
            world._client.resetJointState(world._arms[arm], j, float(a))
        names += world.joint_names(arm)
        angles += list(world.joints(arm))
    tracks = joint_tracks(world.robot_description(), names, np.array([angles]))
    placed = {"world": np.array([0, 0, 0, 0, 0, 0, 1.0])}

    def pose_of(link: str) -> np.ndarray:
        if link not in placed:
            parent, local = tracks[link]
            placed[link] = geo.compose(pose_of(parent), local[0])
        return placed[link]

    for arm in ("left", "right"):
        for link, expected in world.link_frames(arm).items():
            got = pose_of(link)
            np.testing.assert_allclose(got[:3], expected[:3], atol=1e-5, err_msg=link)
            assert float(quat.angle_deg(got[3:], expected[3:])) < 1e-3, link
    world.close()


def test_unnamed_and_fixed_joints_keep_their_origin():
    urdf = """<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <origin xyz="1 0 0" rpy="0 0 0"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 0 2"/></joint>
    </robot>"""
    assert [j.name for j in parse_joints(urdf)] == ["j1", "j2"]
    tracks = joint_tracks(urdf, ["j2", "j1"], np.array([[0.5, np.pi / 2]]))
    parent, pose = tracks["b"]
    assert parent == "a"
    np.testing.assert_allclose(pose[0], [1, 0, 0, 0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], atol=1e-12)
    np.testing.assert_allclose(tracks["c"][1][0], [0, 0, 0.5, 0, 0, 0, 1], atol=1e-12)  # the axis is made unit
    np.testing.assert_allclose(joint_tracks(urdf, [], np.zeros((2, 0)))["b"][1][1], [1, 0, 0, 0, 0, 0, 1])


def test_a_broken_urdf_or_mismatched_positions_say_so():
    with pytest.raises(DataError, match=r"not readable URDF .*expected an XML <robot> document"):
        parse_joints("<robot><joint")
    bad = '<robot><joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 x 0"/></joint></robot>'
    with pytest.raises(DataError, match=r"attribute value '0 x 0': expected 3 finite numbers"):
        parse_joints(bad)
    with pytest.raises(DataError, match=r"shape \(3, 2\) do not match the 1 joint names"):
        joint_tracks("<robot/>", ["j"], np.zeros((3, 2)))
