"""The simulated cell's robot as Foxglove shows it: one URDF for both arms and the pose of every link.

:func:`cell_urdf` joins the arm model twice under a ``world`` link, each arm's links and
joints prefixed with the arm (``left_shoulder_link``) and fixed at its mount, with mesh paths as
``file://`` URLs; it is what the run log puts on ``/robot_description``. :func:`link_frames`
reads every link's frame (the URDF link frame, not pybullet's centre of mass) in the world, and
:func:`link_parents` names each link's parent, so that the run log can publish each joint's
transform (parent -> child) as ``foxglove.FrameTransform``, as robot_state_publisher does for rviz.
The URDF is the package's own file (``lfd_pybullet.robots``), parsed as data.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from lfd import geometry as geo

__all__ = ["cell_urdf", "link_frames", "link_parents"]

_KEPT = ("link", "joint", "material")


def _prefixed(robot: ET.Element, arm: str) -> tuple[list[ET.Element], str]:
    """The arm's links, joints and materials renamed ``<arm>_<name>``, and the name of its root link."""
    out, children = [], set()
    for element in robot:
        if element.tag not in _KEPT:  # gazebo plugins and transmissions: nothing a viewer draws
            continue
        element.set("name", f"{arm}_{element.get('name')}")
        for ref in element.iter():
            if ref.tag in ("parent", "child") and ref.get("link"):
                ref.set("link", f"{arm}_{ref.get('link')}")
                if ref.tag == "child":
                    children.add(ref.get("link"))
            if ref.tag == "material" and ref is not element and ref.get("name"):
                ref.set("name", f"{arm}_{ref.get('name')}")
            if ref.tag == "mesh" and ref.get("filename", "").startswith("/"):
                ref.set("filename", Path(ref.get("filename", "")).as_uri())
        out.append(element)
    links = [e.get("name") for e in out if e.tag == "link"]
    root = next(name for name in links if name not in children)
    return out, str(root)


def _rpy(q: np.ndarray) -> tuple[float, float, float]:
    """URDF's fixed-axis roll, pitch, yaw of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


def cell_urdf(urdf_text: str, mounts: dict[str, np.ndarray]) -> str:
    """One URDF of the cell: a ``world`` link and, per arm, the arm model fixed at ``mounts[arm]`` (7,)."""
    cell = ET.Element("robot", name="lfd_cell")
    ET.SubElement(cell, "link", name="world")
    for arm, mount in mounts.items():
        elements, root = _prefixed(ET.fromstring(urdf_text.encode()), arm)
        joint = ET.SubElement(cell, "joint", name=f"{arm}_mount", type="fixed")
        ET.SubElement(joint, "parent", link="world")
        ET.SubElement(joint, "child", link=root)
        x, y, z = (float(v) for v in mount[:3])
        roll, pitch, yaw = _rpy(np.asarray(mount[3:], float))
        ET.SubElement(joint, "origin", xyz=f"{x:.9g} {y:.9g} {z:.9g}", rpy=f"{roll:.9g} {pitch:.9g} {yaw:.9g}")
        cell.extend(elements)
    return ET.tostring(cell, encoding="unicode")


def _root_frame(client: Any, body: int) -> np.ndarray:
    """The root link's URDF frame (7,): pybullet's base pose is that of its centre of mass."""
    pos, q = client.getBasePositionAndOrientation(body)
    local = client.getDynamicsInfo(body, -1)
    inertial = np.array([*local[3], *local[4]])
    return geo.compose(np.array([*pos, *q]), geo.relative(inertial, np.array([0, 0, 0, 0, 0, 0, 1.0])))


def link_frames(client: Any, body: int, arm: str) -> dict[str, np.ndarray]:
    """World pose (7,) of every link of the arm ``body``, named ``<arm>_<link>``."""
    frames = {f"{arm}_{client.getBodyInfo(body)[0].decode()}": _root_frame(client, body)}
    for j in range(client.getNumJoints(body)):
        state = client.getLinkState(body, j, computeForwardKinematics=1)
        frames[f"{arm}_{client.getJointInfo(body, j)[12].decode()}"] = np.array([*state[4], *state[5]])
    return frames


def link_parents(client: Any, body: int, arm: str) -> dict[str, str]:
    """Each link's parent link (``<arm>_<link>``); the root's is ``world``."""
    root = f"{arm}_{client.getBodyInfo(body)[0].decode()}"
    names = {-1: root}
    names.update({j: f"{arm}_{client.getJointInfo(body, j)[12].decode()}" for j in range(client.getNumJoints(body))})
    parents = {root: "world"}
    for j in range(client.getNumJoints(body)):
        parents[names[j]] = names[client.getJointInfo(body, j)[16]]
    return parents
