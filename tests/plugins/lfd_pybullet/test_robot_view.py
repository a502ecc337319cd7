"""The robot as Foxglove shows it: one URDF of the cell and every link's frame per preview frame."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import lfd
from lfd import geometry as geo


@pytest.fixture(scope="module")
def report(synth, assembly):
    ex = lfd.create("executor", "pybullet", width=64, height=48, fps=10.0)
    try:
        return ex.preview(assembly, synth.scene(0.0))
    finally:
        ex.close()


@pytest.mark.slow
def test_the_cell_urdf_has_both_arms_under_world_with_prefixed_names(report):
    root = ET.fromstring(report.robot_description)
    links = [e.get("name") for e in root.findall("link")]
    joints = {e.get("name"): e for e in root.findall("joint")}
    assert links[0] == "world" and len(links) == len(set(links))
    assert {n.split("_", 1)[0] for n in links[1:]} == {"left", "right"}
    assert joints["left_mount"].find("parent").get("link") == "world"
    # every link of the URDF has a track and a parent, and every parent is a link of the URDF (or world)
    assert set(report.link_tracks) == set(links[1:]) == set(report.link_parents)
    assert set(report.link_parents.values()) <= set(links)
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(m.startswith("file://") for m in meshes)


def test_the_links_follow_the_tool_and_the_joint_transforms_chain_up_to_it(report):
    n = len(report.frame_times)
    tip = report.link_tracks["left_vacuum_tip"]
    assert tip.shape == (n, 7)
    np.testing.assert_allclose(tip[:, :3], report.arm_tracks["left"][:, :3], atol=1e-9)
    # composing the parent -> child transforms from world gives each link's world pose back
    frame = n // 2
    world = {link: track[frame] for link, track in report.link_tracks.items()}
    chain, link = [], "left_vacuum_tip"
    while link != "world":
        chain.append(link)
        link = report.link_parents[link]
    pose = np.array([0, 0, 0, 0, 0, 0, 1.0])
    parent_pose = pose
    for child in reversed(chain):
        parent = report.link_parents[child]
        step = geo.relative(world[parent], world[child]) if parent != "world" else world[child]
        pose = geo.compose(parent_pose, step)
        parent_pose = pose
    np.testing.assert_allclose(pose[:3], tip[frame, :3], atol=1e-6)  # pybullet keeps link frames in float32
    assert len(chain) >= 6  # base, shoulder, upper arm, forearm, wrists, flange, gripper, tip


def test_the_run_log_carries_the_urdf_and_a_transform_tree_per_frame(tmp_path, report):
    from mcap.reader import make_reader

    from lfd.app.runlog.log import RunLog
    from lfd.app.runlog.online import log_preview
    from tests.io.helpers import conforms, read_messages, schema_of

    path = tmp_path / "run.mcap"
    with RunLog(path) as log:
        log_preview(log, "arm", {"report": report})
        log_preview(log, "arm", {"report": report}, stage="execute")
    msgs = read_messages(path)
    assert [m[0] for m in msgs["/robot_description"]] == ["std_msgs/String"]  # once, not per stage
    assert msgs["/robot_description"][0][3] == {"data": report.robot_description}
    with open(path, "rb") as f:
        attachments = {a.name: a for a in make_reader(f).iter_attachments()}
    assert attachments["robot_description.urdf"].data.decode() == report.robot_description
    frames = msgs["/preview/robot"]
    assert len(frames) == len(report.frame_times) == len(msgs["/execute/robot"])
    assert conforms(frames[0][3], schema_of(path, "foxglove.FrameTransforms")) == []
    transforms = {t["child_frame_id"]: t for t in frames[-1][3]["transforms"]}
    assert set(transforms) == set(report.link_parents)
    assert transforms["left_vacuum_tip"]["parent_frame_id"] == report.link_parents["left_vacuum_tip"]
    assert conforms(frames[-1][3]["transforms"][0], schema_of(path, "foxglove.FrameTransform")) == []
