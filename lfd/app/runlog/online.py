"""What the run log writes for the steps of the online phase and of ``stage=correct``.

The handlers register in :data:`lfd.app.runlog.toolkit.HANDLERS`; :mod:`lfd.app.runlog.log` imports this module.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import geometry as geo
from lfd.app.runlog.toolkit import DEFAULT_SIZE, OBJECT_COLOR, Toolkit, color_of, handles
from lfd.io import foxglove
from lfd.io.jsonable import jsonable


@handles("perceive")
def log_perceive(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    scene = tuple(out["scene"])
    log.json("/scene", [vars(o) for o in scene])
    log.cubes("/scene/objects", scene)
    obstacles = tuple(out.get("obstacles") or ())
    if obstacles:
        log.json("/scene/obstacles_list", [vars(o) for o in obstacles])
        log.cubes("/scene/obstacles", obstacles)
    seen = out.get("perception") or {}
    if seen.get("cloud") is not None:  # the camera's view (downsampled), and the boxes fitted in it
        log.writer.write(
            "/scene/cloud", "foxglove.PointCloud", log.now(), foxglove.point_cloud(log.now(), seen["cloud"])
        )
    if seen.get("detections") is not None:
        log.json("/scene/perceived", {"detections": seen["detections"], "errors": seen.get("errors")})


@handles("match")
def log_match(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log.json(
        "/match",
        {
            "task": out["task"].name,
            "version": out.get("version"),
            "score": out.get("score"),
            "candidates": out.get("candidates", []),
        },
    )


@handles("confirm")
def log_confirm(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log.json(
        "/confirm",
        {
            "decision": out.get("decision"),
            "decided_by": out.get("decided_by"),
            "seconds": out.get("seconds"),
            "decided_at": out.get("decided_at"),  # ISO 8601, UTC; also the message's (wall-clock) log time
        },
    )


@handles("preview")
def log_preview(log: Toolkit, arm: str, out: dict[str, Any], stage: str = "preview") -> None:
    """The report, then every frame, all at the moment the preview (or execution) ended: a frame's own
    time on the plan (``t = 0 .. T``) is in ``frame_times_s`` and its entities' ``plan_t_s`` (see
    :mod:`lfd.app.runlog.log`, "Clock")."""
    rep, at = out["report"], log.now()
    tracks = {**rep.object_tracks, **rep.arm_tracks}
    n = min((len(v) for v in tracks.values()), default=0)
    ft = np.arange(n) / 30.0 if rep.frame_times is None else np.asarray(rep.frame_times, float)[:n]
    rel = ft - ft[0] if n else ft
    report = {"success": rep.success, "checks": rep.checks, "failed": rep.failed, "details": rep.details}
    log.writer.write(f"/{stage}/report", "lfd.Json", at, jsonable({**report, "frame_times_s": rel}))
    for name, a in (rep.details.get("avoidance") or {}).items():  # the learned path next to the one played
        for kind, topic in (("learned_path", "learned_path"), ("path", "bent_path")):
            if a.get(kind):
                xyz = np.asarray(a[kind], float)
                pose = np.column_stack([xyz, np.tile([0.0, 0.0, 0.0, 1.0], (len(xyz), 1))])
                log.writer.write(
                    f"/{stage}/{name}/avoidance/{topic}",
                    "foxglove.PosesInFrame",
                    at,
                    foxglove.poses_in_frame(at, pose),
                )
    for f in range(n):
        plan_t = {"plan_t_s": f"{rel[f]:.6f}"}  # where on the plan this frame is
        ents = [
            foxglove.entity(
                at,
                f"object/{name}",
                metadata=plan_t,
                cubes=[foxglove.shape(track[f], log.sizes.get(name, DEFAULT_SIZE), OBJECT_COLOR)],
            )
            for name, track in rep.object_tracks.items()
        ]
        ents += [
            foxglove.entity(
                at,
                f"arm/{name}",
                metadata=plan_t,
                arrows=[
                    {
                        "pose": foxglove.pose_msg(track[f]),
                        "shaft_length": 0.06,
                        "shaft_diameter": 0.01,
                        "head_length": 0.03,
                        "head_diameter": 0.025,
                        "color": color_of(name),
                    }
                ],
            )
            for name, track in rep.arm_tracks.items()
        ]
        log.writer.write(f"/{stage}/scene", "foxglove.SceneUpdate", at, foxglove.scene_update(ents))
    for name, track in rep.arm_tracks.items():
        log.series(f"/{stage}/{name}", ft, np.asarray(track)[:n], at)
        for f in range(n):  # the end effector as a frame, for Foxglove's transform tree
            log.writer.write(
                f"/{stage}/tf", "foxglove.FrameTransform", at, foxglove.frame_transform(at, track[f], f"{name}_ee")
            )
    log_robot(log, rep, stage, n, at)


def log_robot(log: Toolkit, rep: Any, stage: str, n: int, at: float) -> None:
    """The robot model once (``/robot_description`` and the attachment ``robot_description.urdf``), then
    each of the ``n`` frames' joint transforms, parent link -> child link, on ``/<stage>/robot``
    (``FrameTransforms``), logged at ``at``."""
    if not rep.robot_description or not rep.link_tracks:
        return
    if not log.robot_described:
        log.writer.write("/robot_description", "std_msgs/String", at, {"data": rep.robot_description})
        log.writer.attach("robot_description.urdf", rep.robot_description.encode(), "application/xml")
        log.robot_described = True
    tracks, parents = rep.link_tracks, rep.link_parents
    joints = {c: p for c, p in parents.items() if c in tracks and (p == foxglove.FRAME or p in tracks)}
    # each joint's transform over all frames at once: the child's pose in its parent's frame
    local = {c: tracks[c] if p == foxglove.FRAME else geo.relative(tracks[p], tracks[c]) for c, p in joints.items()}
    for f in range(min(n, min(len(v) for v in tracks.values()))):
        steps = {child: (parent, local[child][f]) for child, parent in joints.items()}
        log.writer.write(f"/{stage}/robot", "foxglove.FrameTransforms", at, foxglove.frame_transforms(at, steps))


@handles("execute")
def log_execute(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log_preview(log, arm, out, stage="execute")


@handles("correct")
def log_correct(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    # what changed, and the corrected arm's new path (the stored one is in the library's earlier version)
    record = out["record"]
    log.json("/correct", record)
    traj = out["task"].arms[record["arm"]].trajectory
    log.series(f"/correct/{record['arm']}", traj.t, traj.pose)
