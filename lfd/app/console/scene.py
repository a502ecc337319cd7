"""What the operator console draws: the robot's links, the perceived boxes, the paths.

The robot is drawn from the executor's URDF (``ExecutionReport.robot_description``): every
link's visual meshes, placed at the link's world pose of the current frame
(``ExecutionReport.link_tracks``), so the browser needs no kinematics of its own and shows
exactly what the simulation did. Mesh files are read as data (``trimesh``), never executed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlsplit

import numpy as np

from lfd.io.urdf_joints import rpy_quaternion, urdf_numbers

__all__ = ["ARM_COLOURS", "Visual", "link_visuals", "wxyz", "draw_paths", "frame_index"]

ARM_COLOURS = {"left": (41, 128, 185), "right": (192, 57, 43)}


@dataclass(frozen=True)
class Visual:
    """One visual of a link: triangles (vertices (V, 3), faces (F, 3)) in the link's frame."""

    link: str
    vertices: np.ndarray
    faces: np.ndarray


def wxyz(pose: np.ndarray) -> tuple[float, float, float, float]:
    """viser's (w, x, y, z) of lfd's pose (7,) or quaternion (4,) in (x, y, z, w)."""
    q = np.asarray(pose, float)[-4:]
    return float(q[3]), float(q[0]), float(q[1]), float(q[2])


def _origin(visual: ET.Element) -> np.ndarray:
    """The visual's ``<origin>`` as a 4x4 matrix (URDF's fixed-axis roll, pitch, yaw, as the joints read it)."""
    from scipy.spatial.transform import Rotation

    origin = visual.find("origin")
    xyz = urdf_numbers(origin.get("xyz") if origin is not None else None, (0, 0, 0))
    rpy = urdf_numbers(origin.get("rpy") if origin is not None else None, (0, 0, 0))
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat(rpy_quaternion(rpy)).as_matrix()  # (x, y, z, w), as lfd's
    matrix[:3, 3] = xyz
    return matrix


@lru_cache(maxsize=32)
def _mesh(path: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    mesh: Any = trimesh.load(path, force="mesh")  # force="mesh": one Trimesh, the file's parts joined
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)


def _geometry(geometry: ET.Element) -> Any:
    """A trimesh of one ``<geometry>`` child: a mesh file, a box, a cylinder or a sphere."""
    import trimesh

    if geometry.tag == "mesh":
        filename = geometry.get("filename", "")
        path = unquote(urlsplit(filename).path) if filename.startswith("file://") else filename
        if not Path(path).is_file():  # package:// or a missing file: nothing to draw for it
            return None
        vertices, faces = _mesh(path)
        return trimesh.Trimesh(vertices * urdf_numbers(geometry.get("scale"), (1, 1, 1)), faces, process=False)
    if geometry.tag == "box":
        return trimesh.creation.box(extents=urdf_numbers(geometry.get("size"), (0.1, 0.1, 0.1)))
    if geometry.tag == "cylinder":
        return trimesh.creation.cylinder(float(geometry.get("radius", 0.05)), float(geometry.get("length", 0.1)))
    if geometry.tag == "sphere":
        return trimesh.creation.icosphere(radius=float(geometry.get("radius", 0.05)))
    return None


def link_visuals(urdf: str) -> list[Visual]:
    """Every link's visuals in its frame, from the URDF's text (parsed as data)."""
    visuals = []
    for link in ET.fromstring(urdf.encode()).iter("link"):
        for visual in link.findall("visual"):
            geometry = visual.find("geometry")
            mesh = _geometry(geometry[0]) if geometry is not None and len(geometry) else None
            if mesh is None:
                continue
            mesh.apply_transform(_origin(visual))
            faces = np.asarray(mesh.faces, np.uint32)
            visuals.append(Visual(str(link.get("name")), np.asarray(mesh.vertices, np.float32), faces))
    return visuals


def draw_paths(scene: Any, task: Any, report: Any, assignment: dict[str, str]) -> None:
    """Each arm's learned path (pale) and adapted path in viser's ``scene``, its grasp and release labelled."""
    for arm, model in task.arms.items():
        colour = ARM_COLOURS.get(arm, (40, 40, 40))
        learned = np.asarray(model.trajectory.pose[:, :3], float)
        scene.add_spline_catmull_rom(
            f"/paths/{arm}/learned", learned, thickness=0.004, color=tuple(c // 2 + 110 for c in colour)
        )
        adapted = np.asarray(report.planned_paths.get(arm, learned)[:, :3], float)
        scene.add_spline_catmull_rom(f"/paths/{arm}/adapted", adapted, thickness=0.008, color=colour)
        for k, action in enumerate(a for a in task.actions if a.arm == arm and a.kind in ("grasp", "release")):
            at = adapted[min(action.start, len(adapted) - 1)]
            seen = assignment.get(action.object_id, action.object_id)
            text = f"{arm} {action.kind} {seen}"
            scene.add_label(f"/paths/{arm}/actions/{k}", text, position=tuple(float(v) for v in at))


def frame_index(times: np.ndarray | None, t: float) -> int:
    """The preview frame shown at time ``t`` of the timeline: the first at or after it (0 without frames)."""
    if times is None or not len(times):
        return 0
    return int(np.clip(np.searchsorted(times, t - 1e-9), 0, len(times) - 1))
