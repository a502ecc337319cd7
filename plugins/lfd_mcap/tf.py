"""A transform tree from ``/tf`` and ``/tf_static`` (tf2_msgs/TFMessage), and poses looked up through it.

Each edge ``parent -> child`` holds the transforms published for it (one for a static
edge). A lookup of ``child_frame`` in ``parent_frame`` finds the chain of edges between
the two frames (through any intermediate frames, in either direction) and composes
them; a dynamic edge is interpolated at the requested times (positions linearly,
orientations by normalised lerp in one hemisphere), held at its first and last value
outside the time it was published. Poses are (..., 7): x, y, z, qx, qy, qz, qw.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from lfd.errors import DataError
from lfd.geometry import compose, relative
from lfd.quaternion import normalize

__all__ = ["invert", "TfTree"]


def invert(a: np.ndarray) -> np.ndarray:
    """The inverse poses (..., 7)."""
    return relative(a, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))


@dataclass
class _Edge:
    times: list[float] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)
    static: bool = False

    def at(self, t: np.ndarray) -> np.ndarray:
        """The edge's transform at the times ``t`` (m,), shape (m, 7)."""
        if self.static or len(self.times) == 1:
            return np.repeat(self.poses[-1][None], len(t), axis=0)
        order = np.argsort(self.times, kind="stable")
        times, poses = np.asarray(self.times)[order], np.asarray(self.poses)[order]
        q = poses[:, 3:].copy()
        for k in range(1, len(q)):  # one hemisphere along the edge's history, for the interpolation
            if np.dot(q[k], q[k - 1]) < 0:
                q[k] = -q[k]
        out = np.empty((len(t), 7))
        for d in range(3):
            out[:, d] = np.interp(t, times, poses[:, d])
        for d in range(4):
            out[:, 3 + d] = np.interp(t, times, q[:, d])
        out[:, 3:] = normalize(out[:, 3:])
        return out


class TfTree:
    """The transforms of a bag's ``/tf`` and ``/tf_static``, by edge."""

    def __init__(self) -> None:
        self.edges: dict[tuple[str, str], _Edge] = {}

    def add(self, parent: str, child: str, t: float, pose: np.ndarray, static: bool = False) -> None:
        edge = self.edges.setdefault((parent.lstrip("/"), child.lstrip("/")), _Edge())
        edge.times.append(float(t))
        edge.poses.append(np.asarray(pose, float))
        edge.static = edge.static or static

    @property
    def frames(self) -> list[str]:
        return sorted({f for edge in self.edges for f in edge})

    def chain(self, parent: str, child: str, where: str = "") -> list[tuple[str, str, bool]]:
        """The edges from ``parent`` to ``child`` as ``(edge parent, edge child, forward)``.

        Raises
        ------
        DataError
            No chain links the two frames (the message lists the frames the tree has).
        """
        parent, child = parent.lstrip("/"), child.lstrip("/")
        links: dict[str, list[tuple[str, str, bool]]] = {}
        for p, c in self.edges:
            links.setdefault(p, []).append((p, c, True))
            links.setdefault(c, []).append((p, c, False))
        came: dict[str, tuple[str, tuple[str, str, bool]] | None] = {parent: None}
        todo = deque([parent])
        while todo:
            frame = todo.popleft()
            if frame == child:
                break
            for p, c, forward in links.get(frame, []):
                nxt = c if forward else p
                if nxt not in came:
                    came[nxt] = (frame, (p, c, forward))
                    todo.append(nxt)
        if child not in came:
            raise DataError(
                f"{where}no transform chain from frame {parent!r} to frame {child!r} in /tf and /tf_static: expected "
                f"the two frames linked through published transforms, received a tree of the frames {self.frames}. "
                "Set the frames (source.<arm>.parent_frame / child_frame) to frames of that tree, or record the "
                "missing transforms."
            )
        path: list[tuple[str, str, bool]] = []
        frame = child
        while came[frame] is not None:
            prev, edge = came[frame]  # type: ignore[misc]
            path.append(edge)
            frame = prev
        return path[::-1]

    def lookup(self, parent: str, child: str, times: np.ndarray, where: str = "") -> np.ndarray:
        """Poses (m, 7) of ``child`` in ``parent`` at ``times`` (m,), seconds."""
        out = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (len(times), 1))
        for p, c, forward in self.chain(parent, child, where):
            step = self.edges[(p, c)].at(np.asarray(times, float))
            out = compose(out, step if forward else invert(step))
        return out

    def sample_times(self, parent: str, child: str, where: str = "") -> np.ndarray:
        """The times of the chain's dynamic edge nearest to ``child``: when its pose was measured.

        Raises
        ------
        DataError
            Every edge of the chain is static: the pose never changes, there is no trajectory.
        """
        for p, c, _ in reversed(self.chain(parent, child, where)):
            edge = self.edges[(p, c)]
            if not edge.static and len(edge.times) > 1:
                return np.sort(np.asarray(edge.times))
        raise DataError(
            f"{where}the chain from {parent!r} to {child!r} is static (only /tf_static or single transforms): "
            "expected a moving end effector, received a pose that never changes. Set source.<arm>.child_frame "
            "to the end-effector frame that /tf publishes."
        )
