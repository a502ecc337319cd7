"""A URDF's joint transforms from joint positions: what Foxglove needs to move a robot model.

Foxglove's URDF layer places each link by the transform of the joint above it (parent link ->
child link), as robot_state_publisher publishes them for rviz. That transform is the joint's
``<origin>`` followed by its motion: a rotation about ``<axis>`` by the joint position
(``revolute``, ``continuous``) or a translation along it (``prismatic``); ``fixed`` joints (and
movable ones without a position) are their origin alone. No chain is composed here: each joint
stands on its own, so the recordings store can show a recorded robot without a simulator.
The URDF is parsed as data (ElementTree); nothing in it is executed or fetched.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfd import geometry as geo
from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.io import foxglove

__all__ = ["Joint", "joint_tracks", "parse_joints", "robot_transforms", "rpy_quaternion", "urdf_numbers"]


@dataclass(frozen=True)
class Joint:
    """One URDF joint: its links, origin pose (7,) in the parent link, kind and unit axis (3,)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray


def urdf_numbers(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    """A URDF attribute's numbers (``"0 0.1 0"``), or ``default`` when it is absent."""
    if not text:
        return np.array(default, float)
    try:
        values = np.array([float(v) for v in text.split()], float)
    except ValueError:
        values = np.array([])
    if len(values) != len(default) or not np.isfinite(values).all():
        raise DataError(
            f"The robot description has the attribute value {text!r}: expected {len(default)} finite numbers "
            "separated by spaces, as URDF writes them. Correct the URDF."
        )
    return values


def rpy_quaternion(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw as a quaternion (x, y, z, w): ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    roll, pitch, yaw = (float(v) for v in rpy)
    qx = quat.from_axis_angle([1.0, 0.0, 0.0], roll)
    qy = quat.from_axis_angle([0.0, 1.0, 0.0], pitch)
    qz = quat.from_axis_angle([0.0, 0.0, 1.0], yaw)
    return np.asarray(quat.multiply(qz, quat.multiply(qy, qx)), float)


def parse_joints(urdf: str) -> list[Joint]:
    """Every ``<joint>`` of ``urdf`` (text), in document order; :class:`DataError` for a URDF that does not parse."""
    try:
        root = ET.fromstring(urdf.encode())
    except ET.ParseError as exc:
        raise DataError(
            f"The robot description is not readable URDF ({exc}): expected an XML <robot> document. "
            "Record again, or store the recording without a robot description."
        ) from exc
    joints = []
    for joint in root.iter("joint"):
        parent, child, origin = joint.find("parent"), joint.find("child"), joint.find("origin")
        if parent is None or child is None:
            continue  # a transmission's <joint> reference, not a kinematic joint
        xyz = urdf_numbers(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0))
        rpy = urdf_numbers(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0))
        axis_node = joint.find("axis")
        axis = urdf_numbers(axis_node.get("xyz") if axis_node is not None else None, (1.0, 0.0, 0.0))
        joints.append(
            Joint(
                name=str(joint.get("name")),
                kind=str(joint.get("type", "fixed")),
                parent=str(parent.get("link")),
                child=str(child.get("link")),
                origin=np.concatenate([xyz, rpy_quaternion(rpy)]),
                axis=axis / max(float(np.linalg.norm(axis)), 1e-12),
            )
        )
    return joints


def joint_tracks(urdf: str, names: Sequence[str], positions: np.ndarray) -> dict[str, tuple[str, np.ndarray]]:
    """Per child link, ``(parent link, its pose in the parent (n, 7))`` for joint ``positions`` (n, len(names)).

    Joints of ``urdf`` not in ``names`` keep position 0 (fixed ones: their origin).
    """
    return _tracks(parse_joints(urdf), names, positions)


def _tracks(joints: Sequence[Joint], names: Sequence[str], positions: np.ndarray) -> dict[str, tuple[str, np.ndarray]]:
    """:func:`joint_tracks` of already parsed ``joints``."""
    positions = np.asarray(positions, float)
    if positions.ndim != 2 or positions.shape[1] != len(names):
        raise DataError(
            f"Joint positions of shape {positions.shape} do not match the {len(names)} joint names: "
            "expected one column per named joint. Store the joint names of the recorded joints, in their order."
        )
    column = {name: k for k, name in enumerate(names)}
    n = len(positions)
    tracks = {}
    for joint in joints:
        q = positions[:, column[joint.name]] if joint.name in column else np.zeros(n)
        motion = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (n, 1))
        if joint.kind in ("revolute", "continuous"):
            motion[:, 3:6] = joint.axis * np.sin(q / 2)[:, None]
            motion[:, 6] = np.cos(q / 2)
        elif joint.kind == "prismatic":
            motion[:, :3] = joint.axis * q[:, None]
        tracks[joint.child] = (joint.parent, geo.compose(joint.origin, motion))
    return tracks


def robot_transforms(
    urdf: str, arms: dict[str, tuple[np.ndarray, np.ndarray, Sequence[str]]], max_hz: float = 30.0
) -> list[tuple[str, float, dict]]:
    """The Foxglove messages that move ``urdf`` through a recording: ``(topic, t, FrameTransforms)``.

    ``arms`` maps an arm to its sample times (n,), joint positions (n, J) and the J joint names.
    Each arm's named joints go on ``/<arm>/robot`` at most ``max_hz`` times a second (a recording at
    125 Hz would otherwise write 125 transforms of every joint a second); every other joint of the
    URDF (the mounts, the tools) once, at the first sample, on ``/robot``.
    """
    joints = parse_joints(urdf)  # once: each arm below computes only its own joints
    named = {name for _t, _q, names in arms.values() for name in names}
    t0 = min((float(t[0]) for t, _q, _names in arms.values() if len(t)), default=0.0)
    out: list[tuple[str, float, dict]] = []
    still: dict[str, Any] = {j.child: (j.parent, j.origin) for j in joints if j.name not in named}  # position 0
    if still:
        out.append(("/robot", t0, foxglove.frame_transforms(t0, still)))
    for arm, (t, q, names) in arms.items():
        tracks = _tracks([j for j in joints if j.name in names], names, q)
        keep, last = [], -np.inf
        for i, ti in enumerate(np.asarray(t, float)):
            if ti - last >= 1.0 / max_hz - 1e-9:
                keep.append(i)
                last = ti
        for i in keep:
            ti = float(t[i])
            steps = {child: (parent, poses[i]) for child, (parent, poses) in tracks.items()}
            out.append((f"/{arm}/robot", ti, foxglove.frame_transforms(ti, steps)))
    return out
