"""ROS 2 bags in rosbag2's sqlite3 storage (``.db3``, the default before Jazzy), read with ``rosbags``.

A bag folder's ``metadata.yaml`` names its storage (``storage_identifier: sqlite3``) and its
files (``<name>_0.db3``, ...). Each file is a SQLite database: ``topics`` (name, type),
``messages`` (topic, log time, CDR bytes) and, from Iron on, ``message_definitions``.

Why ``rosbags`` here and lfd's own reader for MCAP (README, "From your robot"): a ``.db3``
file holds no message definitions before Iron, so a decoder needs the distribution's
definitions; ``rosbags`` (pure Python, Apache-2.0, maintained) ships them as type stores,
reads every sqlite3 schema rosbag2 has written (1 to 4), opens the database read-only
and immutable, and decodes CDR. lfd reads only the types of :mod:`lfd_mcap.messages`; it
adds the definitions of those that ROS 2's type store lacks (``vision_msgs`` detections,
``control_msgs/GripperCommand``; their definitions have not changed between Humble and
Jazzy). MCAP stays on lfd's reader, which bounds what a
file may inflate (:data:`lfd.io.mcap.LIMITS`) and is what the fuzz suite covers; a ``.db3``
file is not compressed, so its bytes bound its messages. A compressed sqlite3 bag
(``compression_format: zstd``) is refused with the command that decompresses it.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from lfd.errors import DataError, StageUnavailableError

__all__ = ["SUFFIX", "is_sqlite", "read_topics", "iter_decoded", "span_ns"]

SUFFIX = ".db3"

#: definitions of the types lfd reads that ROS 2's type stores lack (vision_msgs 4, control_msgs 4)
EXTRA_TYPES = {
    "control_msgs/msg/GripperCommand": "float64 position\nfloat64 max_effort\n",
    "vision_msgs/msg/ObjectHypothesis": "string class_id\nfloat64 score\n",
    "vision_msgs/msg/ObjectHypothesisWithPose": (
        "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n"
    ),
    "vision_msgs/msg/BoundingBox3D": "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size\n",
    "vision_msgs/msg/Detection3D": (
        "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\n"
        "vision_msgs/BoundingBox3D bbox\nstring id\n"
    ),
    "vision_msgs/msg/Detection3DArray": "std_msgs/Header header\nvision_msgs/Detection3D[] detections\n",
}


def is_sqlite(path: Path) -> bool:
    """True for a file of rosbag2's sqlite3 storage (by its ``.db3`` suffix, as rosbag2 names them)."""
    return path.suffix == SUFFIX


def _rosbags() -> Any:
    try:
        from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
    except ImportError as exc:
        raise StageUnavailableError(
            f"Reading ROS 2 bags in the sqlite3 storage (.db3) needs the rosbags package: expected it to be "
            f"importable, received ImportError ({exc}). Install the ROS extra: pip install 'lfd[ros]'."
        ) from exc
    return Sqlite3Reader


@lru_cache(maxsize=1)
def _base_store() -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    extra: dict = {}
    for name, text in EXTRA_TYPES.items():
        extra.update(get_types_from_msg(text, name))
    store.register(extra)
    return store


class _Db3:
    """One ``.db3`` file opened read-only; errors name the file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.reader: Any = None

    def __enter__(self) -> _Db3:
        reader = _rosbags()(self.path)
        try:
            reader.open()
        except Exception as exc:  # rosbags' ReaderError, apsw's errors for a damaged database
            raise _damaged(self.path, exc) from exc
        self.reader = reader
        return self

    def __exit__(self, *exc: object) -> None:
        if self.reader is not None and self.reader.dbconn is not None:
            self.reader.close()

    @property
    def connections(self) -> list[Any]:
        return list(self.reader.connections)


def _damaged(path: Path, exc: BaseException) -> DataError:
    return DataError(
        f"ROS 2 bag file {str(path)!r} (sqlite3 storage) cannot be read: expected a rosbag2 SQLite database with "
        f"the tables topics and messages, received one that fails with {type(exc).__name__}: {str(exc)[:200]}. "
        "Re-copy the file (a .db3 copied while it was recorded is incomplete), or remove it from the folder."
    )


def read_topics(path: Path) -> dict[str, str]:
    """``{topic: type}`` of one ``.db3`` file."""
    with _Db3(path) as db:  # str(): a damaged database may hold NULL or a number where a name belongs
        return {str(c.topic): str(c.msgtype) for c in db.connections}


def span_ns(path: Path) -> tuple[int, int] | None:
    """The first and last log time (ns) of one ``.db3`` file, None when it has no message or cannot be read."""
    try:
        with _Db3(path) as db:
            meta = db.reader.metadata
            return (int(meta.start_time), int(meta.end_time) - 1) if meta.message_count else None
    except (DataError, StageUnavailableError):
        return None


def iter_decoded(path: Path, topics: Sequence[str]) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, message)`` of the wanted ``topics`` of one ``.db3`` file, in log-time order.

    The topics' types are among those lfd reads (:mod:`lfd_mcap.messages`; the source checks them
    first). :class:`DataError` naming the file (and the topic and time) for a damaged database, a
    serialisation other than CDR, or bytes that do not decode.
    """
    with _Db3(path) as db:
        wanted = [c for c in db.connections if c.topic in set(topics)]
        store = _base_store()  # every type lfd reads (the source checked the topics' types before)
        for c in wanted:
            if c.ext.serialization_format != "cdr":
                raise DataError(
                    f"ROS 2 bag file {str(path)!r}: topic {c.topic!r} is serialised as "
                    f"{c.ext.serialization_format!r}: expected 'cdr', the ROS 2 serialisation. Re-record the bag."
                )
        if not wanted:
            return
        try:
            rows = db.reader.messages(wanted)
            for conn, log_ns, data in rows:
                try:
                    msg = store.deserialize_cdr(data, conn.msgtype)
                except Exception as exc:  # malformed CDR bytes
                    raise DataError(
                        f"ROS 2 bag file {str(path)!r}: the message on topic {conn.topic!r} at log time {log_ns} ns "
                        f"cannot be decoded: expected a valid {conn.msgtype} message, received bytes that fail with "
                        f"{type(exc).__name__}: {str(exc)[:200]}. Re-record or re-copy the bag, or set the "
                        "source's topic for it to null."
                    ) from exc
                yield conn.topic, int(log_ns), msg
        except DataError:
            raise
        except Exception as exc:  # the database breaks off while its messages are read
            raise _damaged(path, exc) from exc
