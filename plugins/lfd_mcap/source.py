"""The ``mcap`` source: lfd recording files and ROS 2 bags, one file or a folder of them.

An ``.mcap`` file holding lfd's ``lfd/recording.json`` attachment is read
exactly (:mod:`lfd.io.recordings`). Any other ``.mcap`` file must be a ROS 2 bag
(profile ``ros2`` or ``ros2msg`` schemas), read as one recording per bag from:

- ``left_pose_topic`` / ``right_pose_topic``: ``geometry_msgs/msg/PoseStamped``, the
  end-effector poses. Their log times are the recording's time base: ``t`` is
  seconds since the first pose message of the bag.
- ``left_gripper_topic`` / ``right_gripper_topic``: ``std_msgs/msg/Bool`` (True = gripping),
  aligned to the pose times by holding the last value (False before the first message).
- ``joint_states_topic``: ``sensor_msgs/msg/JointState``. Joints whose name starts with
  ``left_joint_prefix`` belong to the left arm, ``right_joint_prefix`` to the right
  (in the order of the first message naming them); the last message with all of an
  arm's joints is held, and the first one is used before it arrives.
- ``objects_topic``: ``std_msgs/msg/String`` whose first message is the JSON list
  ``[{"name": "A", "pose": [x, y, z, qx, qy, qz, qw], "size": [sx, sy, sz]}, ...]``.

Every topic that is not ``null`` must be in the bag; set the topics of an arm
(or the joints and objects) to ``null`` when a bag does not have them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

from lfd.errors import DataError
from lfd.stages import Source
from lfd.types import Recording

_TOPIC = [str, None]


class McapSource(Source):
    """Recordings from MCAP files: lfd recordings (exact) and ROS 2 bags.

    Parameters
    ----------
    path : str
        An ``.mcap`` file or a folder of them (the recordings store's order, then by name).
    left_pose_topic, right_pose_topic : str or None
        ``geometry_msgs/msg/PoseStamped`` topics of the end effectors.
    joint_states_topic : str or None
        ``sensor_msgs/msg/JointState`` topic; split per arm by name prefix.
    left_joint_prefix, right_joint_prefix : str
        Name prefixes of each arm's joints in the joint states.
    left_gripper_topic, right_gripper_topic : str or None
        ``std_msgs/msg/Bool`` topics (True = gripping).
    objects_topic : str or None
        ``std_msgs/msg/String`` topic with the JSON list of objects.
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str],
        "left_pose_topic": _TOPIC,
        "right_pose_topic": _TOPIC,
        "joint_states_topic": _TOPIC,
        "left_joint_prefix": [str],
        "right_joint_prefix": [str],
        "left_gripper_topic": _TOPIC,
        "right_gripper_topic": _TOPIC,
        "objects_topic": _TOPIC,
    }

    def __init__(
        self,
        path: str = "",
        left_pose_topic: str | None = "/left/ee_pose",
        right_pose_topic: str | None = "/right/ee_pose",
        joint_states_topic: str | None = None,
        left_joint_prefix: str = "left_",
        right_joint_prefix: str = "right_",
        left_gripper_topic: str | None = "/left/gripper",
        right_gripper_topic: str | None = "/right/gripper",
        objects_topic: str | None = None,
    ) -> None:
        self.path = path
        self.left_pose_topic = left_pose_topic
        self.right_pose_topic = right_pose_topic
        self.joint_states_topic = joint_states_topic
        self.left_joint_prefix = left_joint_prefix
        self.right_joint_prefix = right_joint_prefix
        self.left_gripper_topic = left_gripper_topic
        self.right_gripper_topic = right_gripper_topic
        self.objects_topic = objects_topic

    def files(self) -> list[Path]:
        """The ``.mcap`` files this source reads, in order."""
        from lfd.io.store import store_order

        if not self.path:
            raise DataError(
                "McapSource has no path: expected an .mcap file or a folder of them, received path=''. "
                "Set source.path=<file or folder> (conf/source/mcap.yaml defaults to the recordings store)."
            )
        path = Path(self.path)
        if path.is_dir():
            try:
                entries = list(path.iterdir())
            except OSError as exc:
                raise DataError(
                    f"McapSource cannot list the folder {self.path!r}: expected a folder lfd can read, received "
                    f"{type(exc).__name__}: {exc}. Check its permissions or point source.path elsewhere."
                ) from exc
            found = sorted((p for p in entries if p.suffix == ".mcap" and not p.name.startswith(".")), key=store_order)
        else:
            found = [path] if path.is_file() else []
        if not found:
            what = "a folder without .mcap files" if path.is_dir() else "a path that does not exist"
            raise DataError(
                f"McapSource found no MCAP file at {self.path!r}: expected an .mcap file or a folder holding some, "
                f"received {what}. Check source.path, or record demonstrations first (stage=acquire)."
            )
        return found

    def load(self, *, seed: int = 0, start: int = 0) -> list[Recording]:
        """Read every file (``seed`` and ``start`` are unused: nothing is random or numbered here).

        In a folder, a file that cannot be read or learned from is skipped with a logged
        warning, as in the recordings store (:func:`lfd.io.store.read_each`); a file named
        by ``path`` itself is never skipped.
        """
        from lfd.io.store import read_each

        files = self.files()
        folder = Path(self.path)
        if not folder.is_dir():
            return [self._read(files[0])]
        recordings, self.skipped_ = read_each(files, self._read, folder)
        return recordings

    def _read(self, path: Path) -> Recording:
        """One file as one checked recording; errors name the file."""
        from lfd.checks import check_recordings
        from lfd.io import mcap
        from lfd.io.recordings import decode_recording, is_lfd_recording

        contents = mcap.check_readable(path)
        if is_lfd_recording(contents) or not contents.is_ros2:
            rec = decode_recording(path, contents)  # explains what a non-lfd file holds
        else:
            from lfd_mcap.ros2 import read_bag

            rec = read_bag(path, contents, self)
        try:
            check_recordings([rec])
        except DataError as exc:
            raise DataError(f"MCAP file {str(path)!r}: {exc}") from exc
        return rec
