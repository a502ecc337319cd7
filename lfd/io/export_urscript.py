"""A stored task version as URScript: one program per arm for the UR10 of the paper.

``<task>_v<n>_<arm>.script`` defines and calls ``lfd_<task>_v<n>_<arm>()``, which plays the
arm's program (:mod:`lfd.io.joint_program`: the previewed plan, within the robot's limits):

- ``set_tcp`` to the gripper's tip (from the robot model's flange to the tool tip);
- a check that the robot stands at the program's start configuration (``export.start``, within
  :data:`START_TOLERANCE_RAD` on every joint), else a popup and ``halt``;
- ``sleep`` until the arm's turn (a later arm waits while the one before it works), before it moves;
- ``motion="servoj"``: one ``servoj(q, 0, 0, dt, lookahead, gain)`` per controller tick
  (``controller="cb3"``: 125 Hz, ``"e-series"``: 500 Hz) from the start configuration, through
  the approach and the plan, the holds streamed as the same setpoint (no ``sleep`` once it
  streams), the gripper switched between two setpoints, and ``stopj`` at the end;
- ``motion="movel"``: the approach by ``movej`` to the plan's first joint configuration (at
  ``scale`` times the slowest joint's limits), then ``movel(p[x, y, z, rx, ry, rz], a, v, r)``
  through the previewed plan's tool-tip poses (forward kinematics of its joints, given as
  ``tips``), a waypoint every ``step_m`` of travel and at every gripper switch, poses in the
  robot's base frame (metres, rotation vector), and at every corner where a straight line would
  pass more than :data:`CORNER_TOLERANCE_M` from the plan (blends kept within it too); at each gripper switch
  ``set_standard_digital_out(gripper_output, True|False)`` and a ``sleep(dwell_s)``.

Poses are expressed in the base frame given by ``base`` (the robot's base in the world,
from the robot model); :func:`read_movel` and :func:`read_servoj` parse a program back.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd._version import __version__
from lfd.errors import ParameterError
from lfd.geometry import compose, relative
from lfd.io.export_files import file_part, stem
from lfd.io.joint_program import ArmProgram, JointLimits, resample
from lfd.types import Task

__all__ = [
    "CONTROLLER_HZ",
    "CORNER_TOLERANCE_M",
    "check_robot",
    "movel_waypoints",
    "START_TOLERANCE_RAD",
    "rotation_vector",
    "from_rotation_vector",
    "program",
    "servoj_stream",
    "file_names",
    "write_scripts",
    "read_movel",
    "read_servoj",
]

#: the controller's rate (Hz): what servoj streams at
CONTROLLER_HZ = {"cb3": 125.0, "e-series": 500.0}
#: how far (m) movel's straight lines and blends may pass from the plan's tool path
CORNER_TOLERANCE_M = 0.0002
#: how far (rad) a joint may stand from the start configuration when the program starts
START_TOLERANCE_RAD = 0.01


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) of a unit quaternion (x, y, z, w): axis times angle (rad)."""
    q = np.asarray(q, float) * (1.0 if q[3] >= 0 else -1.0)
    s = float(np.linalg.norm(q[:3]))
    if s < 1e-12:
        return np.zeros(3)
    return q[:3] / s * 2.0 * np.arctan2(s, q[3])


def from_rotation_vector(r: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return quat.from_axis_angle(np.asarray(r, float) / angle, angle)


def _p(pose: np.ndarray) -> str:
    return "p[" + ", ".join(f"{v:.6f}" for v in (*pose[:3], *rotation_vector(pose[3:]))) + "]"


def _q(q: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6f}" for v in q) + "]"


def check_robot(limits: JointLimits, robot_option: str = "") -> None:
    """Refuse a URScript program for an arm that is not a Universal Robots one (a UR controller runs URScript)."""
    if not limits.robot.upper().startswith("UR"):
        said = f" (executor.robot={robot_option})" if robot_option else ""
        raise ParameterError(
            f"export.format=urscript writes programs for a Universal Robots controller: expected the cell's robot "
            f"model to be a UR arm (executor.robot=ur10 or ur5), received the {limits.robot}{said}. "
            "Use export.format=ros2 for it, or executor.robot=ur10."
        )


def servoj_stream(program: ArmProgram, controller: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the servoj program streams: one setpoint per controller tick, from the arm's turn to its end.

    Returns ``t`` (k,) s on the program's clock, ``q`` (k, n) rad and ``gripper`` (k,) bool.
    """
    dt = 1.0 / CONTROLLER_HZ[controller]
    t, q, g = resample(program, dt)
    keep = t > program.turn + 1e-9
    return t[keep], q[keep], g[keep]


def program(
    task: Task,
    arm: str,
    base: np.ndarray,
    tcp: np.ndarray,
    plan: ArmProgram,
    tips: np.ndarray | None = None,
    limits: JointLimits | None = None,
    motion: str = "movel",
    controller: str = "cb3",
    scale: float = 0.5,
    gripper_output: int = 0,
    speed: float = 0.25,
    acceleration: float = 0.5,
    blend_m: float = 0.005,
    step_m: float = 0.01,
    dwell_s: float = 0.4,
    lookahead_s: float = 0.1,
    gain: int = 300,
) -> str:
    """The URScript program of ``arm`` (see the module docstring).

    Parameters
    ----------
    plan : ArmProgram
        The arm's program.
    tips : ndarray (k, 7), optional
        The tool tip's world pose at each of ``plan``'s points (forward kinematics); needed by movel.
    limits : JointLimits, optional
        The movej approach's speed and acceleration (``scale`` times the slowest joint's); else 0.5, 1.0.
    """
    name = re.sub(r"\W", "_", f"lfd_{task.name}_v{task.version}_{arm}")
    start = plan.q[0]
    lines = [
        f"# generated by lfd {__version__}: task {task.name!r} v{task.version}, {arm} arm, motion={motion}"
        + (f", {controller} at {CONTROLLER_HZ[controller]:g} Hz" if motion == "servoj" else ""),
        "# joints in rad; poses in the robot's base frame: metres and rotation vectors (rad)",
        f"def {name}():",
        f"  set_tcp({_p(tcp)})",
        f"  lfd_start = {_q(start)}",
        "  lfd_now = get_actual_joint_positions()",
        "  lfd_i = 0",
        f"  while lfd_i < {len(start)}:",
        f"    if norm(lfd_now[lfd_i] - lfd_start[lfd_i]) > {START_TOLERANCE_RAD}:",
        '      popup("lfd: the robot is not at the start configuration (export.start). Move it there first.", '
        '"lfd", error=True)',
        "      halt",
        "    end",
        "    lfd_i = lfd_i + 1",
        "  end",
        f"  set_standard_digital_out({gripper_output}, False)",
    ]
    if plan.turn > 0:
        lines.append(f"  sleep({plan.turn:.3f})")
    if motion == "servoj":
        t, q, g = servoj_stream(plan, controller)
        dt = 1.0 / CONTROLLER_HZ[controller]
        state = False
        for k in range(len(t)):
            if bool(g[k]) != state:
                state = bool(g[k])
                lines.append(f"  set_standard_digital_out({gripper_output}, {state})")
            lines.append(f"  servoj({_q(q[k])}, 0, 0, {dt:g}, {lookahead_s:g}, {gain})")
        lines.append("  stopj(2.0)")
    else:
        if tips is None:
            raise ValueError("motion='movel' needs the plan's tool-tip poses (tips)")  # lfd's own bug
        v = 0.5 if limits is None else scale * float(np.min(limits.velocity))
        a = 1.0 if limits is None else scale * float(np.min(limits.acceleration))
        first = int(np.searchsorted(plan.t, plan.reached - 1e-9))
        lines.append(f"  movej({_q(plan.q[first])}, a={a:.4f}, v={v:.4f})")
        local = relative(base, np.asarray(tips, float))
        grip = plan.gripper
        if grip[first]:
            lines.append(f"  set_standard_digital_out({gripper_output}, True)")
        chosen = movel_waypoints(local[:, :3], grip, first, step_m)
        radii = _blends(local[:, :3], chosen, grip, blend_m)
        for k, r in zip(chosen[1:], radii):
            lines.append(f"  movel({_p(local[k])}, a={acceleration}, v={speed}, r={r:.6f})")
            if grip[k] != grip[k - 1]:
                lines += [f"  set_standard_digital_out({gripper_output}, {bool(grip[k])})", f"  sleep({dwell_s})"]
    lines += ["end", f"{name}()", ""]
    return "\n".join(lines)


def _strays(pos: np.ndarray, a: int, b: int, tol: float) -> bool:
    """Whether a point between ``a`` and ``b`` lies more than ``tol`` from the straight line ``pos[a]``-``pos[b]``."""
    if b - a < 2:
        return False
    ab = pos[b] - pos[a]
    rel = pos[a + 1 : b] - pos[a]
    s = np.clip(rel @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    return bool(np.max(np.linalg.norm(rel - s[:, None] * ab, axis=1)) > tol)


def movel_waypoints(pos: np.ndarray, grip: np.ndarray, first: int, step_m: float) -> list[int]:
    """The points (indices into ``pos`` (k, 3)) that movel goes through, from ``first`` to the last.

    One every ``step_m`` of travel, at every gripper switch, and wherever a straight line on to
    the next would pass more than :data:`CORNER_TOLERANCE_M` from a point of the plan (a corner).
    """
    travel = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
    chosen = [first]
    last = len(pos) - 1
    for k in range(first + 1, last + 1):
        if k - 1 > chosen[-1] and _strays(pos, chosen[-1], k, CORNER_TOLERANCE_M):
            chosen.append(k - 1)
        if grip[k] != grip[k - 1] or k == last or travel[k] - travel[chosen[-1]] >= step_m:
            chosen.append(k)
    return chosen


def _blends(pos: np.ndarray, chosen: list[int], grip: np.ndarray, blend_m: float) -> list[float]:
    """Each movel's blend radius: ``blend_m`` at most, 0 where it stops (a switch, the end), less at a corner
    (a blend of radius r cuts a corner that turns by phi by about r sin(phi / 2): kept within
    :data:`CORNER_TOLERANCE_M`), and at most half of either segment."""
    radii = []
    for i in range(1, len(chosen)):
        k = chosen[i]
        if i == len(chosen) - 1 or grip[k] != grip[k - 1]:
            radii.append(0.0)
            continue
        into, out = pos[k] - pos[chosen[i - 1]], pos[chosen[i + 1]] - pos[k]
        n_in, n_out = float(np.linalg.norm(into)), float(np.linalg.norm(out))
        if n_in < 1e-9 or n_out < 1e-9:
            radii.append(0.0)
            continue
        turn = float(np.arccos(np.clip(into @ out / (n_in * n_out), -1.0, 1.0)))
        corner = CORNER_TOLERANCE_M / max(float(np.sin(turn / 2)), 1e-9)
        radii.append(round(min(blend_m, corner, n_in / 2, n_out / 2), 6))
    return radii


def file_names(task: Task) -> list[str]:
    """The names of the programs :func:`write_scripts` writes for ``task``, one per arm."""
    return [f"{stem(task)}_{file_part(arm)}.script" for arm in task.arms]


def write_scripts(task: Task, folder: Path, frames: dict[str, dict[str, Any]], **options: Any) -> list[Path]:
    """One ``.script`` per arm into ``folder``; ``frames[arm]`` holds ``base`` (7,), ``tcp`` (7,), ``plan``
    (the arm's :class:`~lfd.io.joint_program.ArmProgram`) and, for movel, ``tips`` and ``limits``."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for arm, file_name in zip(task.arms, file_names(task)):
        f = frames[arm]
        path = folder / file_name
        text = program(task, arm, f["base"], f["tcp"], f["plan"], f.get("tips"), f.get("limits"), **options)
        path.write_text(text)
        out.append(path)
    return out


_MOVEL = re.compile(r"movel\(p\[([^\]]+)\]")
_SERVOJ = re.compile(r"servoj\(\[([^\]]+)\]")


def read_movel(text: str, base: np.ndarray) -> np.ndarray:
    """The ``movel`` waypoints of a program as world poses (k, 7), given the robot's ``base`` (7,)."""
    rows = []
    for match in _MOVEL.finditer(text):
        v = np.array([float(x) for x in match.group(1).split(",")])
        rows.append(compose(base, np.concatenate([v[:3], from_rotation_vector(v[3:])])))
    return np.array(rows)


def read_servoj(text: str) -> np.ndarray:
    """The ``servoj`` setpoints of a program (k, n), rad."""
    return np.array([[float(x) for x in m.group(1).split(",")] for m in _SERVOJ.finditer(text)])
