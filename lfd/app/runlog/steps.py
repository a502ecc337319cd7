"""What the run log writes for each step: one handler per step of :data:`lfd.steps.STEPS`.

The learning's steps here, the online phase's in :mod:`lfd.app.runlog.online`. A handler is a function
``(log, arm, outputs)`` registered with :func:`lfd.app.runlog.toolkit.handles`;
:class:`lfd.app.runlog.log.RunLog` calls it when the step has ended. The topics are listed in
:mod:`lfd.app.runlog.log`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import quaternion
from lfd.app.runlog.toolkit import N_STD, Toolkit, color_of, handles
from lfd.io import foxglove
from lfd.types import POSE_DIMS


@handles("acquire")
def log_acquire(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    # each new recording is an MCAP file of its own in the store: log where, and what, not every sample again
    log.json(
        "/acquire",
        {
            "paths": out.get("paths", []),
            "recordings": [
                {"name": r.name, "teacher": r.teacher, "meta": r.meta, "arms": {a: len(st) for a, st in r.arms.items()}}
                for r in out["recordings"]
            ],
        },
    )


@handles("load")
def log_load(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log.recordings("/recordings", out["recordings"])


@handles("learn")
def log_learn(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    # each arm's distances, selection, GMM and GMR are logged by their own steps; here the outcome per arm
    log.json(
        "/learn",
        {
            a: {
                "reference": r.recording_of(r.selection.reference),
                "n_components": r.model.n_components,
                "rmse_position_m": r.rmse_position_m,
                "rmse_orientation_deg": r.rmse_orientation_deg,
            }
            for a, r in out["results"].items()
        },
    )


@handles("figures")
def log_figures(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log.json("/figures", {"files": out["files"]})


@handles("distances")
def log_distances(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    d = np.asarray(out["distances"])
    log.json(f"/{arm}/distances", {"dims": POSE_DIMS[: d.shape[2]], "distances": d, "summed": d.sum(axis=2)})


@handles("select")
def log_select(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    sel, ids = out["selection"], tuple(out.get("recording_ids", ()))
    rec = (lambda i: ids[i]) if ids else (lambda i: i)
    log.json(
        f"/{arm}/selection",
        {
            "reference": sel.reference,
            "partners": sel.partners,
            "similarity": sel.similarity,
            "dims": sel.dims,
            "recording_ids": ids,
            "reference_recording": rec(sel.reference),
            "partner_recordings": [rec(p) for p in sel.partners],
        },
    )
    log.json(f"/{arm}/aligned", {"t": sel.t, "path": sel.path, "aligned": sel.aligned})
    at = log.now()  # the aligned demonstrations share one moment, as they share one time axis
    for k, demo in enumerate(sel.aligned):
        role = "reference" if k == 0 else f"partner_{k}"
        log.series(f"/{arm}/aligned/{role}", sel.t, demo, at)


@handles("gmm")
def log_gmm(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    model = out["model"]
    log.json(
        f"/{arm}/gmm",
        {
            "priors": model.priors,
            "means": model.means,
            "covariances": model.covariances,
            "log_likelihood": out.get("log_likelihood"),
        },
    )
    first = model.means.shape[1] - 7  # the pose is the last 7 columns (after t)
    if first < 0:
        return
    ents, at = [], log.now()
    for k in range(model.n_components):
        vals, vecs = np.linalg.eigh(model.covariances[k, first : first + 3, first : first + 3])
        if np.linalg.det(vecs) < 0:  # a rotation, not a reflection
            vecs[:, 0] = -vecs[:, 0]
        pose = np.concatenate([model.means[k, first : first + 3], quaternion.from_matrix(vecs)])
        size = 2 * N_STD * np.sqrt(np.clip(vals, 0, None))
        ents.append(foxglove.entity(at, f"{arm}/gmm/{k}", spheres=[foxglove.shape(pose, size, color_of(arm, 0.3))]))
    log.writer.write(f"/{arm}/gmm/ellipsoids", "foxglove.SceneUpdate", at, foxglove.scene_update(ents))


@handles("gmr")
def log_gmr(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    traj = out["trajectory"]
    log.json(f"/{arm}/gmr", {"t": traj.t, "pose": traj.pose, "covariance": traj.covariance})
    picks = np.unique(np.linspace(0, len(traj.t) - 1, min(40, len(traj.t))).astype(int))
    tube = [
        foxglove.shape(
            traj.pose[i], 2 * N_STD * np.sqrt(np.clip(np.diag(traj.covariance[i])[:3], 0, None)), color_of(arm, 0.2)
        )
        for i in picks
    ]
    at = log.now()
    ent = foxglove.entity(at, f"{arm}/gmr", spheres=tube, lines=[foxglove.line_strip(traj.pose[:, :3], color_of(arm))])
    log.writer.write(f"/{arm}/gmr/covariance", "foxglove.SceneUpdate", at, foxglove.scene_update([ent]))
    log.series(f"/{arm}/gmr", traj.t, traj.pose, at)


@handles("quality")
def log_quality(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    log.json("/quality", out["report"])


@handles("segment")
def log_segment(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    seg = out["segmentation"]
    log.json(
        "/segmentation",
        {
            "objects": [vars(o) for o in seg.objects],
            "actions": [vars(a) for a in seg.actions],
            "labels": seg.labels,
            "arm_order": seg.arm_order,
            "action_points": {a: [p.to_json() for p in points] for a, points in seg.action_points.items()},
        },
    )
    log.cubes("/segmentation/objects", seg.objects)


@handles("store")
def log_store(log: Toolkit, arm: str, out: dict[str, Any]) -> None:
    task = out["task"]
    log.json(
        "/library",
        {
            "task": task.name,
            "version": out.get("version", task.version),
            "path": out.get("path"),
            "objects": [o.name for o in task.objects],
            "actions": [vars(a) for a in task.actions],
            "labels": task.labels,
            "provenance": task.provenance,
        },
    )
