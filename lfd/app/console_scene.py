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

__all__ = ["Visual", "link_visuals", "wxyz"]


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
