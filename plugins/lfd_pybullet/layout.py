"""The simulated work cell, as plain data: table, torso, arm mounts, the three boxes.

Nothing here imports pybullet: the scene perception, the teachers and the
executor all read the same :class:`WorldLayout`. World frame: x points from the
robot's torso towards the table, y to the robot's LEFT, z up; metres.

Default world (the paper's assembly of three parts, Fig. 2):

======  ======================  ==================  =======  ==================================
box     size (x, y, z) m        position (x, y) m   mass kg  role
======  ======================  ==================  =======  ==================================
A       0.06 x 0.06 x 0.06      (0.65, 0.30)        0.2      left arm places it on top of C
B       0.08 x 0.08 x 0.06      (0.65, -0.30)       0.3      right arm places it next to C (-y)
C       0.12 x 0.12 x 0.06      (0.75, 0.00)        1.0      the base
======  ======================  ==================  =======  ==================================
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd.errors import ParameterError
from lfd.quaternion import angle_deg, conjugate, from_axis_angle, multiply, normalize, rotate
from lfd.types import ObjectObservation

#: Tool pointing straight down (tool z = world -z): a half turn about world x.
TOOL_DOWN = np.array([1.0, 0.0, 0.0, 0.0])

#: The default boxes, exactly as written in conf/source/sim.yaml and conf/scene/sim.yaml.
DEFAULT_OBJECTS: dict[str, dict[str, Any]] = {
    "A": {"size": [0.06, 0.06, 0.06], "position": [0.65, 0.30], "yaw_deg": 0.0, "mass": 0.2},
    "B": {"size": [0.08, 0.08, 0.06], "position": [0.65, -0.30], "yaw_deg": 0.0, "mass": 0.3},
    "C": {"size": [0.12, 0.12, 0.06], "position": [0.75, 0.0], "yaw_deg": 0.0, "mass": 1.0},
}
DEFAULT_TABLE_HEIGHT = 0.75
#: Gap the teachers leave between B and C when they place B next to C.
PLACE_GAP_M = 0.02
_OBJECT_KEYS = ("size", "position", "yaw_deg", "mass")


@dataclass(frozen=True)
class BoxSpec:
    """One box of the world, resting on the table.

    Attributes
    ----------
    name : str
    size : ndarray, shape (3,)
        Edge lengths along the box's own x, y, z (metres).
    position : ndarray, shape (2,)
        Centre on the table plane (x, y).
    yaw_deg : float
        Rotation about the world z axis.
    mass : float
        Kilograms.
    """

    name: str
    size: np.ndarray
    position: np.ndarray
    yaw_deg: float = 0.0
    mass: float = 0.3

    def pose(self, table_height: float) -> np.ndarray:
        """Pose (7,) of the box resting flat on a table whose top is at ``table_height``."""
        q = from_axis_angle([0.0, 0.0, 1.0], np.radians(self.yaw_deg))
        return np.concatenate([[*self.position, table_height + self.size[2] / 2.0], q])


@dataclass(frozen=True)
class WorldLayout:
    """Everything the simulated cell is made of, and where.

    Attributes
    ----------
    objects : tuple of BoxSpec
        ``A``, ``B``, ``C`` by default.
    table_height : float
        Height of the table top (m).
    table_center : ndarray, shape (2,)
    table_size : ndarray, shape (2,)
        Table top extent along x and y (m).
    torso_size : ndarray, shape (3,)
        The fixed torso the arms are mounted on; it stands at the world origin.
    arm_mounts : dict of str to ndarray, shape (3,)
        Base position of each arm on the torso's shoulders.
    home : dict of str to ndarray, shape (7,)
        Home pose of each arm's tool tip: where it starts and where it retreats to,
        above the table's side edge, away from the workspace.
    """

    objects: tuple[BoxSpec, ...]
    table_height: float = DEFAULT_TABLE_HEIGHT
    table_center: np.ndarray = field(default_factory=lambda: np.array([0.75, 0.0]))
    table_size: np.ndarray = field(default_factory=lambda: np.array([0.8, 1.4]))
    torso_size: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.9, 0.95]))
    arm_mounts: dict[str, np.ndarray] = field(
        default_factory=lambda: {"left": np.array([0.0, 0.30, 0.95]), "right": np.array([0.0, -0.30, 0.95])}
    )
    home: dict[str, np.ndarray] = field(
        default_factory=lambda: {
            "left": np.array([0.40, 0.55, 1.15, *TOOL_DOWN]),
            "right": np.array([0.40, -0.55, 1.15, *TOOL_DOWN]),
        }
    )

    def box(self, name: str) -> BoxSpec:
        """The box called ``name``."""
        for spec in self.objects:
            if spec.name == name:
                return spec
        raise ParameterError(
            f"The world has no box {name!r}: expected one of {[b.name for b in self.objects]}, "
            f"received {name!r}. Add it to the 'objects' parameter or use one of those names."
        )

    def poses(self) -> dict[str, np.ndarray]:
        """The resting pose (7,) of every box, by name."""
        return {b.name: b.pose(self.table_height) for b in self.objects}

    def observations(self) -> tuple[ObjectObservation, ...]:
        """The true (noise-free) objects as :class:`ObjectObservation`."""
        return tuple(ObjectObservation(b.name, b.pose(self.table_height), b.size) for b in self.objects)


def layout_from_params(
    objects: Mapping[str, Any] | None = None, table_height: float = DEFAULT_TABLE_HEIGHT, owner: str = "SimSource"
) -> WorldLayout:
    """Build a :class:`WorldLayout` from the YAML-style ``objects`` mapping.

    Parameters
    ----------
    objects : mapping of str to mapping, optional
        ``{name: {size: [sx, sy, sz], position: [x, y], yaw_deg: float, mass: float}}``;
        None gives :data:`DEFAULT_OBJECTS`. The task needs boxes named A, B and C.
    table_height : float
    owner : str
        The stage class name, for error messages.
    """
    objects = DEFAULT_OBJECTS if objects is None else objects
    specs = []
    for name, spec in dict(objects).items():
        spec = dict(spec)
        missing = [k for k in _OBJECT_KEYS if k not in spec]
        unknown = [k for k in spec if k not in _OBJECT_KEYS]
        if missing or unknown:
            raise ParameterError(
                f"The 'objects' parameter of {owner} has a malformed entry {name!r}: expected the keys "
                f"{list(_OBJECT_KEYS)}, received {sorted(spec)} (missing {missing}, unknown {unknown}). "
                "Write each box as {size: [sx, sy, sz], position: [x, y], yaw_deg: 0.0, mass: 0.3}."
            )
        size = np.asarray(list(spec["size"]), float)
        position = np.asarray(list(spec["position"]), float)
        if size.shape != (3,) or position.shape != (2,) or (size <= 0).any() or float(spec["mass"]) <= 0:
            raise ParameterError(
                f"The 'objects' parameter of {owner} has an invalid box {name!r}: expected a positive "
                f"size of 3 numbers, a position of 2 numbers and a positive mass, received size "
                f"{size.tolist()}, position {position.tolist()}, mass {spec['mass']!r}. Fix that entry."
            )
        specs.append(BoxSpec(str(name), size, position, float(spec["yaw_deg"]), float(spec["mass"])))
    names = {s.name for s in specs}
    if not {"A", "B", "C"} <= names:
        raise ParameterError(
            f"The 'objects' parameter of {owner} must describe the boxes 'A', 'B' and 'C' of the "
            f"assembly task: expected those names, received {sorted(names)}. Add the missing boxes."
        )
    return WorldLayout(objects=tuple(specs), table_height=float(table_height))


def goal_poses(layout: WorldLayout, poses: Mapping[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Where the task puts A and B, given where C is (paper actions 2 and 5).

    A goes centred on top of C; B goes next to C on C's -y side (the right arm's side),
    :data:`PLACE_GAP_M` away, with C's yaw.

    Returns
    -------
    dict with keys "A" and "B", each ndarray of shape (7,)
    """
    poses = layout.poses() if poses is None else poses
    c_pose = np.asarray(poses["C"], float)
    a, b, c = layout.box("A"), layout.box("B"), layout.box("C")
    q_c = c_pose[3:]
    top_c = c_pose[2] + c.size[2] / 2.0
    goal_a = np.concatenate([[c_pose[0], c_pose[1], top_c + a.size[2] / 2.0], q_c])
    side = rotate(q_c, [0.0, -(c.size[1] / 2.0 + PLACE_GAP_M + b.size[1] / 2.0), 0.0])
    goal_b = np.concatenate([[c_pose[0] + side[0], c_pose[1] + side[1], layout.table_height + b.size[2] / 2.0], q_c])
    return {"A": goal_a, "B": goal_b}


def task_checks(layout: WorldLayout, poses: Mapping[str, np.ndarray]) -> tuple[dict[str, bool], dict[str, float]]:
    """Success checks of the assembly on final object poses (each (7,), by name).

    ``A_on_C``: A rests on C's top (height within 1 cm, centre over C's top face).
    ``B_next_to_C``: B stands on the table beside C within 3 cm of the goal, not on C.
    ``C_in_place``: C moved less than 2 cm.

    Returns
    -------
    checks : dict of str to bool
    details : dict of str to float
        The measured distances (m) behind the checks.
    """
    a, c = layout.box("A"), layout.box("C")
    pa, pb, pc = (np.asarray(poses[n], float) for n in ("A", "B", "C"))
    local_a = rotate(conjugate(normalize(pc[3:])), pa[:3] - pc[:3])
    height_error = abs(local_a[2] - (c.size[2] + a.size[2]) / 2.0)
    goal_b = goal_poses(layout, poses)["B"]
    b_error = float(np.linalg.norm(pb[:2] - goal_b[:2]))
    b_height = abs(pb[2] - goal_b[2])
    c_shift = float(np.linalg.norm(pc[:2] - layout.box("C").position))
    checks = {
        "A_on_C": bool(height_error < 0.01 and np.all(np.abs(local_a[:2]) <= c.size[:2] / 2.0)),
        "B_next_to_C": bool(b_error < 0.03 and b_height < 0.01),
        "C_in_place": bool(c_shift < 0.02),
    }
    details = {
        "A_height_error_m": float(height_error),
        "A_offset_m": float(np.linalg.norm(local_a[:2])),
        "B_goal_error_m": b_error,
        "C_shift_m": c_shift,
    }
    return checks, details


def perceive(
    objects: Sequence[ObjectObservation], rng: np.random.Generator, noise_m: float, noise_deg: float
) -> tuple[ObjectObservation, ...]:
    """What the (simulated Kinect) camera reports: true objects plus Gaussian noise.

    Positions and sizes get independent noise of standard deviation ``noise_m``; the
    orientation is turned by an angle of standard deviation ``noise_deg`` about a
    random axis.
    """
    seen = []
    for obj in objects:
        pos = obj.pose[:3] + rng.normal(0.0, noise_m, 3) if noise_m > 0 else obj.pose[:3]
        q = obj.pose[3:]
        if noise_deg > 0:
            axis = rng.normal(size=3)
            q = multiply(from_axis_angle(axis, np.radians(rng.normal(0.0, noise_deg))), q)
        size = np.abs(obj.size + rng.normal(0.0, noise_m, 3)) if noise_m > 0 else obj.size
        seen.append(ObjectObservation(obj.name, np.concatenate([pos, normalize(q)]), size))
    return tuple(seen)


def yaw_deg_of(q: np.ndarray) -> float:
    """Rotation about world z (degrees) of a quaternion whose z axis is near world z."""
    x_axis = rotate(q, [1.0, 0.0, 0.0])
    return float(np.degrees(np.arctan2(x_axis[1], x_axis[0])))


def tilt_deg_of(q: np.ndarray) -> float:
    """How far (degrees) the box's own z axis leans away from world z."""
    return float(angle_deg(q, from_axis_angle([0.0, 0.0, 1.0], np.radians(yaw_deg_of(q)))))
