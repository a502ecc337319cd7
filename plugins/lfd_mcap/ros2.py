"""Reading one ROS 2 bag (one or more MCAP or sqlite3 files, CDR messages) into a :class:`~lfd.types.Recording`.

MCAP files are decoded with ``mcap-ros2-support`` (``mcap_ros2.decoder.DecoderFactory``),
sqlite3 files (``.db3``) with ``rosbags`` (:mod:`lfd_mcap.sqlite`), each imported
here only, so that ``import lfd`` and plugin registration stay cheap. What is read
from which topic is documented in :mod:`lfd_mcap.source`; the message fields in
:mod:`lfd_mcap.messages`; the time checks in :mod:`lfd_mcap.stamps`.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError, StageUnavailableError
from lfd.geometry import compose
from lfd.types import ArmStream, ObjectObservation, Recording
from lfd_mcap import messages as msgs
from lfd_mcap import sqlite
from lfd_mcap.stamps import check_series, check_splits
from lfd_mcap.tf import TfTree

__all__ = ["read_bag"]

log = logging.getLogger("lfd.mcap")

TF_TOPICS = ("/tf", "/tf_static")


def _decoder_factory() -> Any:
    try:
        from mcap_ros2.decoder import DecoderFactory
    except ImportError as exc:
        raise StageUnavailableError(
            f"Reading ROS 2 bags needs the mcap-ros2-support package: expected it to be importable, received "
            f"ImportError ({exc}). Install the ROS extra: pip install 'lfd[ros]'."
        ) from exc
    return DecoderFactory()


def _wanted(source: Any, arms: dict[str, dict[str, Any]]) -> list[tuple[str, str, tuple[str, ...]]]:
    """``(topic, role, accepted types)`` of every configured topic."""
    out: list[tuple[str, str, tuple[str, ...]]] = []
    for cfg in arms.values():
        if cfg["pose_topic"] is not None:
            out.append((cfg["pose_topic"], cfg["role"]["pose_topic"], msgs.POSE_TYPES))
        if cfg["gripper_topic"] is not None:
            out.append((cfg["gripper_topic"], cfg["role"]["gripper_topic"], msgs.GRIPPER_TYPES))
    if source.joint_states_topic is not None:
        out.append((source.joint_states_topic, "joint_states_topic", (msgs.JOINTS,)))
    if source.objects_topic is not None:
        out.append((source.objects_topic, "objects_topic", msgs.OBJECT_TYPES))
    return out


def _check_topics(where: str, topics: dict[str, str], wanted: list[tuple[str, str, tuple[str, ...]]]) -> None:
    available = ", ".join(f"{t} ({s})" for t, s in sorted(topics.items())) or "none"
    for topic, role, accepted in wanted:
        if topic not in topics:
            raise DataError(
                f"ROS 2 bag {where!r} has no topic {topic!r} (source.{role}): expected a {' or '.join(accepted)} "
                f"topic, received a bag with the topics: {available}. Set source.{role} to one of those, or to null "
                "if the bag does not have it."
            )
        if msgs.norm(topics[topic]) not in {msgs.norm(a) for a in accepted}:
            raise DataError(
                f"ROS 2 bag {where!r}: topic {topic!r} (source.{role}) has the type {topics[topic]}: expected "
                f"{' or '.join(accepted)}, received {topics[topic]}. Point source.{role} at such a topic."
            )
    if not any(role.endswith("pose_topic") for _, role, _ in wanted):
        raise DataError(
            f"ROS 2 bag {where!r}: no pose topic is configured: expected source.left.pose_topic and/or "
            f"source.right.pose_topic, received both null. Set one of them; the bag has: {available}."
        )


def _read(bag: Any, wanted: list[str]) -> tuple[dict[str, list], list[tuple[int, int]]]:
    """Every message of the wanted topics over the bag's files: ``{topic: [(log_ns, msg), ...]}``, file spans."""
    from lfd.io import mcap

    out: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
    spans = []
    for path in bag.files:
        first: int | None = None
        last: int | None = None
        if sqlite.is_sqlite(path):  # rosbag2's sqlite3 storage, read with rosbags (lfd_mcap.sqlite)
            decoded = sqlite.iter_decoded(path, wanted)
        else:  # one factory per file: it caches decoders by schema id, which each file numbers anew
            decoded = mcap.iter_decoded(path, [_decoder_factory()], topics=wanted)
        for topic, log_ns, msg in decoded:
            out[topic].append((int(log_ns), msg))
            first = log_ns if first is None else min(first, log_ns)
            last = log_ns if last is None else max(last, log_ns)
        spans.append((int(first or 0), int(last or 0)))
    return out, spans


def _stamped(messages: dict[str, list], topics: list[str]) -> bool:
    """True when some message of ``topics`` carries a non-zero ``header.stamp`` (a /tf topic counts as stamped)."""
    for topic in topics:
        for _, msg in messages.get(topic, []):
            header = getattr(msg, "header", None)
            if header is None or not hasattr(header, "stamp") or msgs.stamp_ns(header):
                return True
    return False


def _clock(messages: dict[str, list], use_header: bool, pose_topics: list[str]) -> msgs.Clock:
    """Origins: the first log time, and the first header stamp of the pose topics (of /tf for a tf pose)."""
    logs = [m[0][0] for m in messages.values() if m]
    stamps = []
    for items in [messages[t] for t in pose_topics if t in messages] + [messages.get(t, []) for t in TF_TOPICS]:
        for _, msg in items[:1]:
            header = getattr(msg, "header", None)
            if header is not None and hasattr(header, "stamp"):
                stamps.append(msgs.stamp_ns(header))
            for tr in getattr(msg, "transforms", [])[:1]:
                stamps.append(msgs.stamp_ns(tr.header))
    return msgs.Clock(use_header, min(stamps, default=0), min(logs, default=0))


def _tf_tree(messages: dict[str, list], clock: msgs.Clock) -> TfTree:
    tree = TfTree()
    for topic in TF_TOPICS:
        for log_ns, msg in messages.get(topic, []):
            for tr in msg.transforms:
                pose = msgs.transform_pose(tr.transform)
                tree.add(
                    tr.header.frame_id, tr.child_frame_id, clock.of(log_ns, tr.header), pose, topic == TF_TOPICS[1]
                )
    return tree


def _arm_pose(where: str, arm: str, cfg: dict, messages: list, type_: str, tree: TfTree, clock: msgs.Clock):
    """``(t (n,), log_s (n,), pose (n, 7), frame)`` of one arm."""
    role = cfg["role"]
    topic = cfg["pose_topic"]
    if msgs.norm(type_) == msgs.norm(msgs.TF):
        parent, child = cfg["parent_frame"], cfg["child_frame"]
        if not parent or not child:
            raise DataError(
                f"ROS 2 bag {where!r}: the {arm} arm's poses come from {topic!r} (tf2_msgs/TFMessage): expected "
                f"source.{arm}.parent_frame and source.{arm}.child_frame (the chain to look up), received "
                f"{parent!r} and {child!r}. The tree has the frames {tree.frames}."
            )
        t = tree.sample_times(parent, child, f"ROS 2 bag {where!r}, {arm} arm: ")
        return t, t, tree.lookup(parent, child, t, f"ROS 2 bag {where!r}, {arm} arm: "), parent
    with msgs.fields(where, topic, role["pose_topic"], type_):
        rows = [msgs.pose_of(m, type_) for _, m in messages]
    log_s = np.array([clock.log(m[0]) for m in messages])
    t = np.array([clock.header(r[0]) for r in rows]) if clock.use_header else log_s
    pose = np.array([r[2] for r in rows], dtype=np.float64)
    frames = sorted({r[1] for r in rows})
    if len(frames) > 1:
        raise DataError(
            f"ROS 2 bag {where!r}: the poses on {topic!r} ({arm} arm) are in several frames {frames}: expected one "
            "header.frame_id. Record the end effector in one frame, or publish it on /tf and look it up "
            f"(source.{arm}.pose_topic=/tf with parent_frame and child_frame)."
        )
    frame = frames[0]
    if msgs.norm(type_) == msgs.norm(msgs.TRANSFORM) and cfg["child_frame"] and rows[0][3] != cfg["child_frame"]:
        raise DataError(
            f"ROS 2 bag {where!r}: {topic!r} carries the transform of {rows[0][3]!r}, not of source.{arm}.child_frame "
            f"= {cfg['child_frame']!r}. Set child_frame to {rows[0][3]!r}, or point the pose topic elsewhere."
        )
    if clock.use_header and not any(msgs.stamp_ns(r[0]) for r in rows):
        raise DataError(
            f"ROS 2 bag {where!r}: every header.stamp on {topic!r} is zero: expected stamped poses. "
            "Use the log time instead (source.time=log)."
        )
    check_series(where, topic, t, pose, log_s if clock.use_header else None)
    parent = cfg["parent_frame"]
    if parent and frame and parent.lstrip("/") != frame.lstrip("/"):
        pose = compose(tree.lookup(parent, frame, t, f"ROS 2 bag {where!r}, {arm} arm: "), pose)
        frame = parent
    return t, log_s, pose, frame


def read_bag(bag: Any, source: Any, contents: Any = None) -> Recording:
    """One recording from ``bag`` (a :class:`lfd_mcap.bags.Bag`) as configured by ``source`` (an McapSource)."""
    from lfd.io import mcap

    where = bag.where
    use_header = source.time == "header"
    arms = {arm: cfg for arm in ("left", "right") if (cfg := source.arm(arm))["pose_topic"] is not None}
    topics: dict[str, str] = {}
    for path in bag.files:
        if sqlite.is_sqlite(path):
            topics.update(sqlite.read_topics(path))
        else:
            single = contents is not None and len(bag.files) == 1
            topics.update((contents if single else mcap.check_readable(path)).topics)
    wanted = _wanted(source, arms)
    _check_topics(where, topics, wanted)
    names = list(dict.fromkeys([t for t, _, _ in wanted] + [t for t in TF_TOPICS if t in topics]))
    messages, spans = _read(bag, names)
    if use_header and not _stamped(messages, [cfg["pose_topic"] for cfg in arms.values()]):
        log.warning("ROS 2 bag %r: every header.stamp of its pose topics is zero: reading the log times", where)
        use_header = False
    clock = _clock(messages, use_header, [cfg["pose_topic"] for cfg in arms.values()])
    pose_logs = next((messages[c["pose_topic"]] for c in arms.values() if messages[c["pose_topic"]]), [])
    steps = np.diff([clock.log(ns) for ns, _ in pose_logs])
    check_splits(where, list(bag.files), [(clock.log(a), clock.log(b)) for a, b in spans], steps)
    tree = _tf_tree(messages, clock)
    poses = {}
    for arm, cfg in arms.items():
        if not messages[cfg["pose_topic"]] and msgs.norm(topics[cfg["pose_topic"]]) != msgs.norm(msgs.TF):
            raise DataError(
                f"ROS 2 bag {where!r}: pose topic {cfg['pose_topic']!r} of the {arm} arm has no messages: expected "
                f"at least one {topics[cfg['pose_topic']]}, received 0. Record the end-effector poses, or set "
                f"source.{cfg['role']['pose_topic']}=null."
            )
        topic = cfg["pose_topic"]
        poses[arm] = _arm_pose(where, arm, cfg, messages[topic], topics[topic], tree, clock)
    first = next(iter(poses.values()))
    base = source.base_frame or first[3]
    for arm, (t, log_s, pose, frame) in poses.items():
        if frame and base and frame.lstrip("/") != base.lstrip("/"):
            if not tree.edges:
                raise DataError(
                    f"ROS 2 bag {where!r}: the {arm} arm's poses are in frame {frame!r}, the base frame is {base!r}: "
                    "expected both arms in one base frame, received two and no /tf or /tf_static to relate them. "
                    f"Record /tf_static with the transform between {base!r} and {frame!r}, or set "
                    f"source.{arm}.parent_frame / source.base_frame to one frame."
                )
            poses[arm] = (t, log_s, compose(tree.lookup(base, frame, t, f"ROS 2 bag {where!r}: "), pose), base)
    clock.offset_s = float(np.median(first[0] - first[1]))  # header time minus log time
    t0 = min(float(p[0][0]) for p in poses.values())
    streams = {}
    for arm, (t, _, pose, _) in poses.items():
        cfg = arms[arm]
        gripper = np.zeros(len(t), bool)
        topic = cfg["gripper_topic"]
        if topic is not None and messages[topic]:
            g_t, g_val = msgs.gripper_series(where, topic, cfg, messages[topic], topics[topic], clock)
            idx = np.searchsorted(g_t, t, side="right") - 1
            gripper = np.where(idx >= 0, g_val[np.maximum(idx, 0)], False)
        joints = None
        if source.joint_states_topic is not None:
            with msgs.fields(where, source.joint_states_topic, "joint_states_topic", msgs.JOINTS):
                joints = msgs.arm_joints(where, messages[source.joint_states_topic], t, cfg["joint_prefix"], arm, clock)
        streams[arm] = ArmStream(t=t - t0, pose=pose, gripper=gripper, joints=joints)
    objects = _objects(where, source, messages, topics, tree, base, bag, clock)
    meta = {
        "source": "ros2",
        "path": where,
        "files": [str(p) for p in bag.files],
        "time": "header" if use_header else "log",
        "frame": base,
        "topics": {role: topic for topic, role, _ in wanted},
    }
    recorded_at_ns = _recorded_at_ns(clock, t0)
    if recorded_at_ns is not None:  # the recordings store dates the file by it
        meta["recorded_at_ns"] = recorded_at_ns
    return Recording(arms=streams, objects=objects, teacher="", name=bag.name, meta=meta)


_WALL_CLOCK_NS = 946_684_800 * 10**9  # 2000-01-01: earlier stamps are simulated time (use_sim_time), not dates


def _recorded_at_ns(clock: msgs.Clock, t0: float) -> int | None:
    """The Unix time (ns) of the recording's ``t = 0``: the bag's first stamp when its stamps are wall-clock
    times (else its log times', which rosbag2 takes from the recorder's clock), None when neither is."""
    base = clock.header0 if clock.use_header else clock.log0
    if base >= _WALL_CLOCK_NS:
        return base + round(t0 * 1e9)
    if clock.log0 >= _WALL_CLOCK_NS:  # simulated header stamps: the same instant on the log clock
        return clock.log0 + round((t0 - clock.offset_s) * 1e9)
    return None


def _objects(where: str, source: Any, messages: dict, topics: dict, tree: TfTree, base: str, bag: Any, clock: Any):
    """The objects: from the objects topic; else the sidecar ``source.objects``; else perceived in the first
    cloud of ``source.cloud_topic`` (:mod:`lfd_mcap.cloud`); else the sidecar beside the bag, if any."""
    from lfd.io.sidecar import read_objects, sidecar_for

    if source.objects_topic is not None:
        found, frame = msgs.objects_of(
            where, source.objects_topic, messages[source.objects_topic], topics[source.objects_topic]
        )
        if frame and base and frame.lstrip("/") != base.lstrip("/") and found:
            T = tree.lookup(base, frame, np.zeros(1), f"ROS 2 bag {where!r}, objects: ")[0]
            found = tuple(ObjectObservation(o.name, compose(T, o.pose), o.size) for o in found)
        return found
    if not source.objects and getattr(source, "cloud_topic", None) is not None:
        from lfd_mcap.cloud import cloud_objects

        return cloud_objects(bag, source, topics, tree, base, clock)
    path = Path(source.objects) if source.objects else sidecar_for(bag.folder or bag.files[0])
    return read_objects(path) if path is not None else ()
