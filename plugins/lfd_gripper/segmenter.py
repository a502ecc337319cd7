"""Segmenter ``gripper``: the paper's high-level learning (section 3.2).

Three steps, per arm, on the recordings the selector chose for that arm:

1. **Object labelling.** At each gripper ON event (the gripper closes) the
   object nearest to the gripper is the *picked* one; it must lie within
   ``grasp_tolerance_m`` of the gripper (distance to the box surface, 0
   inside). At the following OFF event the *place* object is the nearest
   other object to the release point, within ``place_tolerance_m``: the one
   the released object is assembled with (put on top of, or next to). The
   k-th grasp of an arm labels ``<arm>_pick_<k>`` and ``<arm>_place_<k>``;
   one perceived object may carry several labels. The object poses and sizes
   are the ones perceived at the start of the arm's *reference* recording.
   Only the carried object is excluded from the place search (an object moved
   earlier is still seen where it stood at the start of the recording). A
   release over the picked object's own footprint followed by a new grasp of
   it (a box lost and regrasped) counts as one grasp, from the last close.
2. **Mapping the gripper status onto the learned trajectory.** Each event's
   end-effector pose is compared with the GMR trajectory; the closest point
   (position distance plus ``orientation_weight_m`` metres per radian of
   orientation difference, searched forward from the previous event so that
   the points stay in order) is that recording's action point. The grasp and
   release points are the rounded mean over the selected recordings. Beyond
   the paper, the gripper's pose relative to the objects at each event is
   recorded too (``grasp_offset``, ``release_offset``, ``placed_offset``,
   ``relation``; see :func:`lfd_gripper.mapping.offsets`): the executors pin the
   action points to the perceived objects with them.
3. **Splitting into actions.** Per arm and grasp k, in trajectory order:
   ``approach`` (from the previous action's end to the grasp point, object
   = pick), ``grasp`` (the single sample where the gripper closes),
   ``carry`` (grasp to release, object = place), ``release`` (the single
   sample where it opens), and after the arm's last release ``retreat`` (to
   the end). Empty approach/carry/retreat ranges are dropped. The arms act
   one after the other, ordered by the mean time of their first grasp in the
   selected recordings.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError
from lfd.params import Interval
from lfd.stages import Segmenter
from lfd.types import Action, ActionPoint, ArmResult, ObjectObservation, Recording, Segmentation
from lfd_gripper.events import find_grasps
from lfd_gripper.mapping import map_events, offsets


class GripperSegmenter(Segmenter):
    """Label objects from gripper events and split the task into actions (paper section 3.2).

    Parameters
    ----------
    grasp_tolerance_m : float
        Largest distance (m) from the gripper to the picked object's box at a grasp.
    place_tolerance_m : float
        Largest distance (m) from the release point to the place object's box.
    orientation_weight_m : float
        Metres of position distance one radian of orientation difference counts
        for when mapping an event onto the learned trajectory (a weak term).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "grasp_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "place_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "orientation_weight_m": [Interval(float, 0.0, None)],
    }

    def __init__(
        self, grasp_tolerance_m: float = 0.05, place_tolerance_m: float = 0.15, orientation_weight_m: float = 0.02
    ) -> None:
        self.grasp_tolerance_m = grasp_tolerance_m
        self.place_tolerance_m = place_tolerance_m
        self.orientation_weight_m = orientation_weight_m

    # ------------------------------------------------------------------ public
    def segment(self, recordings: Sequence[Recording], arms: dict[str, ArmResult]) -> Segmentation:
        """Label the objects and order the actions of both arms.

        Returns
        -------
        Segmentation
            ``objects`` labelled ``<arm>_pick_<k>`` / ``<arm>_place_<k>``;
            ``actions`` over both arms; ``labels`` (label -> perceived name),
            ``arm_order``, and per arm ``first_grasp_s``, ``action_points`` and ``recordings``.
        """
        self.validate_params()
        per_arm = {arm: self._arm(recordings, arm, result) for arm, result in arms.items()}
        order = sorted(per_arm, key=lambda arm: per_arm[arm]["first_grasp_s"])
        objects: list[ObjectObservation] = []
        actions: list[Action] = []
        labels: dict[str, str] = {}
        for arm in order:
            info = per_arm[arm]
            objects.extend(info["objects"])
            actions.extend(info["actions"])
            labels.update(info["labels"])
        return Segmentation(
            objects=tuple(objects),
            actions=tuple(actions),
            labels=labels,
            arm_order=tuple(order),
            first_grasp_s={arm: per_arm[arm]["first_grasp_s"] for arm in order},
            action_points={arm: tuple(per_arm[arm]["points"]) for arm in order},
            recordings={arm: tuple(per_arm[arm]["names"]) for arm in order},
        )

    # ------------------------------------------------------------------ per arm
    def _arm(self, recordings: Sequence[Recording], arm: str, result: ArmResult) -> dict:
        recs = [recordings[result.recording_of(i)] for i in result.selection.selected]
        grasps = [find_grasps(rec, arm, self.grasp_tolerance_m, self.place_tolerance_m) for rec in recs]
        counts = [len(g) for g in grasps]
        if len(set(counts)) > 1:
            listing = ", ".join(f"{rec.name!r}: {n}" for rec, n in zip(recs, counts))
            raise DataError(
                f"The selected recordings of arm {arm!r} disagree on the number of grasps: expected the "
                f"same number in each, received {listing}. Remove the recording with the extra or missing "
                "grasp, or record the task again the same way."
            )
        ref_grasps = grasps[0]
        for rec, found in zip(recs[1:], grasps[1:]):
            for k, (want, got) in enumerate(zip(ref_grasps, found), start=1):
                if (want.pick, want.place) != (got.pick, got.place):
                    raise DataError(
                        f"Grasp {k} of arm {arm!r} moves {got.pick!r} to {got.place!r} in recording "
                        f"{rec.name!r}: expected {want.pick!r} to {want.place!r} as in the reference "
                        f"recording {recs[0].name!r}. The selected demonstrations show different tasks; "
                        "remove the odd recording."
                    )
        traj = result.trajectory
        weight = self.orientation_weight_m
        per_rec = [map_events(rec.arms[arm], found, traj.pose, weight) for rec, found in zip(recs, grasps)]
        m = len(traj.t)
        perceived = {o.name: o for o in recs[0].objects}
        objects: list[ObjectObservation] = []
        actions: list[Action] = []
        points: list[ActionPoint] = []
        labels: dict[str, str] = {}
        start = 0
        for k, g in enumerate(ref_grasps, start=1):
            on = int(round(np.mean([p[k - 1][0] for p in per_rec])))
            off = int(round(np.mean([p[k - 1][1] for p in per_rec])))
            on = min(max(on, start), m - 2)
            off = min(max(off, on + 1), m - 1)
            pick, place = f"{arm}_pick_{k}", f"{arm}_place_{k}"
            for label, name in ((pick, g.pick), (place, g.place)):
                labels[label] = name
                objects.append(ObjectObservation(label, perceived[name].pose, perceived[name].size))
            steps = [
                ("approach", pick, start, on),
                ("grasp", pick, on, on + 1),
                ("carry", place, on + 1, off),
                ("release", place, off, off + 1),
            ]
            actions.extend(Action(kind, arm, obj, a, b) for kind, obj, a, b in steps if b > a)
            points.append(
                ActionPoint(
                    on,
                    off,
                    pick,
                    place,
                    grasp_per_recording=tuple(int(p[k - 1][0]) for p in per_rec),
                    release_per_recording=tuple(int(p[k - 1][1]) for p in per_rec),
                    **offsets(recs, arm, [found[k - 1] for found in grasps]),
                )
            )
            start = off + 1
        if start < m:
            actions.append(Action("retreat", arm, f"{arm}_place_{len(ref_grasps)}", start, m))
        first = [float(rec.arms[arm].t[g[0].on] - rec.arms[arm].t[0]) for rec, g in zip(recs, grasps)]
        return {
            "objects": objects,
            "actions": actions,
            "points": points,
            "labels": labels,
            "first_grasp_s": float(np.mean(first)),
            "names": [rec.name for rec in recs],
        }
