"""Arm models for the simulated cell: where their URDFs are and how to fit a vacuum gripper.

``ur10`` (the default) is the paper's arm: Universal Robots UR10, from the
``example-robot-data`` package (PyPI, installed offline through cmeel; its URDF
and meshes live under ``site-packages/cmeel.prefix/share/example-robot-data``).
When that package is absent, ``ur10`` falls back to ``kuka_iiwa`` from
``pybullet_data`` (always there with pybullet) with a warning. Both get the same
vacuum gripper: a cylinder on the flange with a ``vacuum_tip`` link at its suction face.
This module reads files only; it does not import pybullet.
"""

from __future__ import annotations

import importlib.metadata
import warnings
from dataclasses import dataclass
from pathlib import Path

from lfd.errors import ParameterError

ROBOTS = ("ur10", "ur5", "kuka_iiwa")
GRIPPER_LENGTH_M = 0.10
GRIPPER_RADIUS_M = 0.03
_ERD_SHARE = "cmeel.prefix/share/example-robot-data"

_GRIPPER_URDF = """
  <joint name="vacuum_joint" type="fixed">
    <parent link="{parent}"/><child link="vacuum_gripper"/><origin xyz="0 0 {flange}" rpy="0 0 0"/>
  </joint>
  <link name="vacuum_gripper">
    <visual><origin xyz="0 0 {half}"/><geometry><cylinder radius="{radius}" length="{length}"/></geometry>
      <material name="vacuum_grey"><color rgba="0.25 0.25 0.28 1"/></material></visual>
    <collision><origin xyz="0 0 {half}"/><geometry><cylinder radius="{radius}" length="{length}"/></geometry>
      </collision>
    <inertial><mass value="0.3"/><origin xyz="0 0 {half}"/>
      <inertia ixx="0.0003" iyy="0.0003" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="vacuum_tip_joint" type="fixed">
    <parent link="vacuum_gripper"/><child link="vacuum_tip"/><origin xyz="0 0 {length}" rpy="0 0 0"/>
  </joint>
  <link name="vacuum_tip">
    <inertial><mass value="0.01"/><origin xyz="0 0 0"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>"""


@dataclass(frozen=True)
class RobotModel:
    """One arm model, ready to load.

    Attributes
    ----------
    name : str
        ``"ur10"``, ``"ur5"`` or ``"kuka_iiwa"``.
    urdf_text : str
        URDF with absolute mesh paths and the vacuum gripper appended.
    seed_joints : tuple of float
        A joint configuration near the home pose (tool down, elbow up) that inverse
        kinematics starts from, so that every run ends on the same IK branch.
    base_yaw : float
        Rotation (rad) of the base about z so that the arm faces the table (+x).
    """

    name: str
    urdf_text: str
    seed_joints: tuple[float, ...]
    base_yaw: float = 0.0
    tip_link: str = "vacuum_tip"


def example_robot_data_share() -> Path | None:
    """Where ``example-robot-data`` keeps its robots, or None when it is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    share = Path(str(dist.locate_file(_ERD_SHARE)))
    return share if (share / "robots" / "ur_description").is_dir() else None


def _pybullet_data() -> Path:
    import pybullet_data  # small pure-data package shipped with pybullet

    return Path(pybullet_data.getDataPath())


def _with_gripper(urdf: str, parent: str, flange: float) -> str:
    extra = _GRIPPER_URDF.format(
        parent=parent, flange=flange, half=GRIPPER_LENGTH_M / 2.0, length=GRIPPER_LENGTH_M, radius=GRIPPER_RADIUS_M
    )
    head, sep, _ = urdf.rpartition("</robot>")
    return head + extra if sep else urdf


def _universal_robot(name: str, share: Path) -> RobotModel:
    # The joint-limited variant (+-pi) keeps IK away from wrapped-around solutions.
    path = share / "robots" / "ur_description" / "urdf" / f"{name}_joint_limited_robot.urdf"
    text = path.read_text().replace("package://example-robot-data/", str(share) + "/")
    seed = (0.0, -1.9, 1.9, -1.57, -1.57, 0.0)
    return RobotModel(name, _with_gripper(text, "tool0", 0.0), seed)


def _kuka_iiwa() -> RobotModel:
    folder = _pybullet_data() / "kuka_iiwa"
    text = (folder / "model.urdf").read_text().replace('filename="meshes/', f'filename="{folder}/meshes/')
    seed = (0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0)
    return RobotModel("kuka_iiwa", _with_gripper(text, "lbr_iiwa_link_7", 0.045), seed)


def robot_model(name: str, owner: str = "World") -> RobotModel:
    """The arm model called ``name`` (see :data:`ROBOTS`), with the vacuum gripper.

    ``ur10`` / ``ur5`` fall back to ``kuka_iiwa`` with a :class:`RuntimeWarning`
    when ``example-robot-data`` is not installed.
    """
    if name not in ROBOTS:
        raise ParameterError(f"The 'robot' parameter of {owner} must be one of {list(ROBOTS)}. Got {name!r} instead.")
    if name in ("ur10", "ur5"):
        share = example_robot_data_share()
        if share is not None:
            return _universal_robot(name, share)
        warnings.warn(
            f"robot={name!r} needs the UR URDFs of the 'example-robot-data' package, which is not "
            "installed: falling back to robot='kuka_iiwa' from pybullet_data. Install it with "
            "'pip install example-robot-data' to simulate the paper's UR10 arms.",
            RuntimeWarning,
            stacklevel=3,
        )
    return _kuka_iiwa()
