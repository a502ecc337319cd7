"""The ``mcap`` source: lfd recording files and ROS 2 bags as ROS users record them.

``path`` is an ``.mcap`` or ``.db3`` file, a bag folder (``ros2 bag record``, with
``metadata.yaml``; MCAP or sqlite3 storage, :mod:`lfd_mcap.sqlite`), or a folder searched
recursively for both (``pattern``); a split bag is one recording (:mod:`lfd_mcap.bags`).
A file holding lfd's ``lfd/recording.json`` attachment is read
exactly (:mod:`lfd.io.recordings`); every other bag is read per arm as ``source.<arm>``
says (:mod:`lfd_mcap.ros2`):

- ``pose_topic``: ``geometry_msgs/msg/PoseStamped``, ``PoseWithCovarianceStamped``,
  ``TransformStamped``, ``nav_msgs/msg/Odometry``, or ``tf2_msgs/msg/TFMessage`` (``/tf``,
  with ``/tf_static``): then ``parent_frame`` and ``child_frame`` name the chain to look
  up, composed through the frames in between. With a pose topic, ``parent_frame`` (when
  set and not the message's ``header.frame_id``) is reached through ``/tf``.
- ``gripper_topic``: ``std_msgs/msg/Bool`` (true = gripping), ``sensor_msgs/msg/JointState``
  (the finger joint ``gripper_joint``) or ``control_msgs/msg/GripperCommand``: gripping while
  the position is at or below ``gripper_threshold``.
- ``joint_prefix``: which joints of ``joint_states_topic`` are the arm's.

Time is ``header.stamp`` (``time=header``, the default) or the MCAP log time (``time=log``);
both arms end up in one frame (``base_frame``, default the left arm's), through ``/tf``.
Objects come from ``objects_topic`` (``vision_msgs/msg/Detection3DArray`` or lfd's JSON
``std_msgs/msg/String``), or a sidecar file given as ``objects``, or the configured perception
(``perception``, e.g. ``perception=rgbd``) applied to the bag's first ``sensor_msgs/msg/PointCloud2``
(or depth ``Image`` with its ``CameraInfo``) on ``cloud_topic``, placed by the bag's tf
(:mod:`lfd_mcap.cloud`), or a sidecar beside the bag (``<bag>.objects.yaml|json``;
:mod:`lfd.io.sidecar`), in that order: an explicit sidecar wins over the cloud, the cloud over
a sidecar found beside the bag; ``objects_topic`` and ``cloud_topic`` together are refused.
lfd 0.1's flat names (``left_pose_topic``, ...) still work (set, they win over ``source.<arm>``) and warn:
they are removed in lfd 0.3.0.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

from lfd._version import deprecated
from lfd.errors import DataError, ParameterError
from lfd.params import Options
from lfd.stages import Source
from lfd.types import Recording

_TOPIC = [str, None]
#: what ``source.<arm>`` may hold, with the built-in defaults (``<arm>`` is replaced by the arm's name)
ARM_KEYS: dict[str, Any] = {
    "pose_topic": "/<arm>/ee_pose",
    "parent_frame": None,
    "child_frame": None,
    "gripper_topic": "/<arm>/gripper",
    "gripper_joint": None,
    "gripper_threshold": 0.01,
    "joint_prefix": "<arm>_",
}
#: lfd 0.1's flat names and the key of ``source.<arm>`` they stand for ('' = not set)
OLD_NAMES = {"pose_topic": "pose_topic", "gripper_topic": "gripper_topic", "joint_prefix": "joint_prefix"}
UNSET = ""


class McapSource(Source):
    """Recordings from MCAP files: lfd recordings (exact) and ROS 2 bags (see the module docstring).

    Parameters
    ----------
    path : str
        An ``.mcap`` file, a bag folder, or a folder of them (searched recursively).
    pattern : str
        Glob of the bags and files to read inside a folder (relative to it); ``*``: all.
    time : {"header", "log"}
        The time base: the messages' ``header.stamp``, or the MCAP log time.
    base_frame : str or None
        The frame both arms' poses are expressed in; None: the left arm's.
    left, right : dict, optional
        ``pose_topic``, ``parent_frame``, ``child_frame``, ``gripper_topic``, ``gripper_joint``,
        ``gripper_threshold``, ``joint_prefix`` (:data:`ARM_KEYS`); a key left out keeps its default.
    joint_states_topic : str or None
        ``sensor_msgs/msg/JointState`` topic; split per arm by ``joint_prefix``.
    objects_topic : str or None
        ``vision_msgs/msg/Detection3DArray`` or ``std_msgs/msg/String`` (lfd's JSON list).
    objects : str or None
        A sidecar file of objects (JSON or YAML) for bags without an objects topic (wins over ``cloud_topic``).
    cloud_topic : str or None
        ``sensor_msgs/msg/PointCloud2`` or depth ``sensor_msgs/msg/Image`` topic: each bag's objects are
        perceived in its first message (:mod:`lfd_mcap.cloud`).
    perception : dict or None
        The perception's config (``${perception}``) that ``cloud_topic`` uses; None: ``rgbd``'s defaults.
    left_pose_topic, right_pose_topic, left_gripper_topic, right_gripper_topic, left_joint_prefix, \
right_joint_prefix : str or None
        lfd 0.1's names, deprecated (removed in lfd 0.3.0); ``''`` (the default) leaves the choice to
        ``left`` / ``right``.
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str],
        "pattern": [str],
        "time": [Options(("header", "log"))],
        "base_frame": _TOPIC,
        "left": [dict, None],
        "right": [dict, None],
        "joint_states_topic": _TOPIC,
        "objects_topic": _TOPIC,
        "objects": _TOPIC,
        "cloud_topic": _TOPIC,
        "perception": [dict, None],
        "left_pose_topic": _TOPIC,
        "right_pose_topic": _TOPIC,
        "left_gripper_topic": _TOPIC,
        "right_gripper_topic": _TOPIC,
        "left_joint_prefix": _TOPIC,
        "right_joint_prefix": _TOPIC,
    }

    def __init__(
        self,
        path: str = "",
        pattern: str = "*",
        time: str = "header",
        base_frame: str | None = None,
        left: dict | None = None,
        right: dict | None = None,
        joint_states_topic: str | None = None,
        objects_topic: str | None = None,
        objects: str | None = None,
        cloud_topic: str | None = None,
        perception: dict | None = None,
        left_pose_topic: str | None = UNSET,
        right_pose_topic: str | None = UNSET,
        left_gripper_topic: str | None = UNSET,
        right_gripper_topic: str | None = UNSET,
        left_joint_prefix: str | None = UNSET,
        right_joint_prefix: str | None = UNSET,
    ) -> None:
        self.path = path
        self.pattern = pattern
        self.time = time
        self.base_frame = base_frame
        self.left = left
        self.right = right
        self.joint_states_topic = joint_states_topic
        self.objects_topic = objects_topic
        self.objects = objects
        self.cloud_topic = cloud_topic
        self.perception = perception
        self.left_pose_topic = left_pose_topic
        self.right_pose_topic = right_pose_topic
        self.left_gripper_topic = left_gripper_topic
        self.right_gripper_topic = right_gripper_topic
        self.left_joint_prefix = left_joint_prefix
        self.right_joint_prefix = right_joint_prefix

    def arm(self, arm: str) -> dict[str, Any]:
        """``source.<arm>`` resolved: the defaults, then the given keys, then lfd 0.1's names where set.

        Also ``role``: per key, the name it was set under (for messages).
        """
        given = dict(getattr(self, arm) or {})
        unknown = sorted(set(given) - set(ARM_KEYS))
        if unknown:
            raise DataError(
                f"source.{arm} has unknown keys {unknown}: expected some of {list(ARM_KEYS)}. "
                f"Fix the key, e.g. source.{arm}.pose_topic=/tf source.{arm}.child_frame=tool0."
            )
        out = {k: (v.replace("<arm>", arm) if isinstance(v, str) else v) for k, v in ARM_KEYS.items()}
        out.update(given)
        role = {k: f"{arm}.{k}" for k in ARM_KEYS}
        for key in OLD_NAMES:
            old = getattr(self, f"{arm}_{key}")
            if old != UNSET:
                deprecated(f"source.{arm}_{key}", f"source.{arm}.{key}")
                out[key], role[key] = old, f"{arm}_{key}"
        out["role"] = role
        return out

    def bags(self) -> list[Any]:
        """The bags (:class:`lfd_mcap.bags.Bag`) this source reads, in order."""
        from lfd_mcap.bags import find_bags

        if self.objects_topic is not None and self.cloud_topic is not None:
            raise ParameterError(
                f"McapSource has both objects_topic={self.objects_topic!r} and cloud_topic={self.cloud_topic!r}: "
                "expected one place for the recordings' objects, received two. Set one of them to null."
            )
        if not self.path:
            raise DataError(
                "McapSource has no path: expected an .mcap file or a folder of them, received path=''. "
                "Set source.path=<file or folder> (conf/source/mcap.yaml defaults to the recordings store)."
            )
        path = Path(self.path)
        try:
            found = find_bags(path, self.pattern) if path.exists() else []
        except OSError as exc:
            raise DataError(
                f"McapSource cannot list the folder {self.path!r}: expected a folder lfd can read, received "
                f"{type(exc).__name__}: {exc}. Check its permissions or point source.path elsewhere."
            ) from exc
        if not found:
            what = "a folder without .mcap files" if path.is_dir() else "a path that does not exist"
            raise DataError(
                f"McapSource found no MCAP file at {self.path!r}: expected an .mcap file, a bag folder or a folder "
                f"holding some (pattern {self.pattern!r}), received {what}. Check source.path, or record "
                "demonstrations first (stage=acquire)."
            )
        return found

    def files(self) -> list[Path]:
        """Every ``.mcap`` file this source reads, in order."""
        return [f for bag in self.bags() for f in bag.files]

    def load(
        self, *, seed: int = 0, start: int = 0, progress: Callable[[int, int], None] | None = None
    ) -> list[Recording]:
        """Read every bag (``seed``, ``start`` and ``progress`` are unused: nothing is random or numbered here).

        In a folder, a bag that cannot be read or learned from is skipped with a logged
        warning, as in the recordings store (:func:`lfd.io.store.read_each`); a bag named
        by ``path`` itself is never skipped.
        """
        from lfd.io.store import read_each

        bags = self.bags()
        folder = Path(self.path)
        if not folder.is_dir() or (folder / "metadata.yaml").is_file():
            return [self._read_bag(bags[0])]
        by_path = {Path(bag.where): bag for bag in bags}
        recordings, self.skipped_ = read_each(list(by_path), lambda f: self._read_bag(by_path[f]), folder)
        return recordings

    def _read_bag(self, bag: Any) -> Recording:
        if bag.problem:
            raise DataError(bag.problem)
        if len(bag.files) == 1 and bag.folder is None and bag.files[0].suffix != ".db3":
            return self._read(bag.files[0])
        from lfd.checks import check_recordings
        from lfd_mcap.ros2 import read_bag

        rec = read_bag(bag, self)
        try:
            check_recordings([rec])
        except DataError as exc:
            raise DataError(f"ROS 2 bag {bag.where!r}: {exc}") from exc
        return rec

    def _read(self, path: Path) -> Recording:
        """One file as one checked recording; errors name the file."""
        from lfd.checks import check_recordings
        from lfd.io import mcap
        from lfd.io.recordings import decode_recording, is_lfd_recording

        contents = mcap.check_readable(path)
        if is_lfd_recording(contents) or not contents.is_ros2:
            rec = decode_recording(path, contents)  # explains what a non-lfd file holds
        else:
            from lfd_mcap.bags import Bag
            from lfd_mcap.ros2 import read_bag

            rec = read_bag(Bag(path.stem, (path,)), self, contents)
        try:
            check_recordings([rec])
        except DataError as exc:
            raise DataError(f"MCAP file {str(path)!r}: {exc}") from exc
        return rec
