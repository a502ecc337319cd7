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
   ``relation``; see :meth:`GripperSegmenter._offsets`): the executors pin the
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
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.geometry import compose, flat_pose, point_box_distance, relation, relative
from lfd.params import Interval
from lfd.stages import Segmenter
from lfd.types import Action, ActionPoint, ArmResult, ArmStream, ObjectObservation, Recording, Segmentation


@dataclass(frozen=True)
class _Grasp:
    """One grasp-release pair in one recording (sample indices and labelled object names)."""

    on: int
    off: int
    pick: str
    place: str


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
        grasps = [self._grasps(rec, arm) for rec in recs]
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
        per_rec = [self._map(rec.arms[arm], found, traj.pose) for rec, found in zip(recs, grasps)]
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
                    **self._offsets(recs, arm, [found[k - 1] for found in grasps]),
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

    @staticmethod
    def _offsets(recs: list[Recording], arm: str, grasps: list[_Grasp]) -> dict:
        """How the gripper sat on the objects at one grasp and its release, averaged over the recordings.

        Poses are in the objects' table frames (:func:`lfd.geometry.flat_pose`):
        ``grasp_offset`` (gripper at the close, from the picked object),
        ``release_offset`` (gripper at the open, from the place object),
        ``placed_offset`` (the released object, carried rigidly, from the place
        object) and the reference recording's ``relation`` ("on", "next_to").
        """
        rows, rel = [], None
        for rec, g in zip(recs, grasps):
            stream, objs = rec.arms[arm], {o.name: o for o in rec.objects}
            pick, place = objs[g.pick], objs[g.place]
            base, held = flat_pose(place.pose), relative(stream.pose[g.on], flat_pose(pick.pose))
            placed = compose(stream.pose[g.off], held)
            rows.append(
                [
                    relative(flat_pose(pick.pose), stream.pose[g.on]),
                    relative(base, stream.pose[g.off]),
                    relative(base, placed),
                ]
            )
            rel = rel or relation(ObjectObservation(pick.name, placed, pick.size), place)
        mean = []
        for poses in zip(*rows):
            poses = np.array(poses)
            q = poses[:, 3:] * np.sign(poses[:, 3:] @ poses[0, 3:])[:, None]  # one hemisphere
            mean.append([float(v) for v in (*poses[:, :3].mean(axis=0), *quat.normalize(q.mean(axis=0)))])
        return {"grasp_offset": mean[0], "release_offset": mean[1], "placed_offset": mean[2], "relation": rel}

    def _grasps(self, rec: Recording, arm: str) -> list[_Grasp]:
        """The grasp-release pairs of one recording with their picked and place objects."""
        stream = rec.arms[arm]
        where = f"Recording {rec.name!r}, arm {arm!r},"
        if not stream.has_gripper_events:
            state = "closed" if stream.gripper[0] else "open"
            raise DataError(
                f"{where} has no gripper event: expected the gripper to close (grasp) and open (release) at "
                f"least once, received a gripper that stays {state} for all {len(stream)} samples. Record the "
                "gripper status with the demonstration, or leave this recording out."
            )
        grip = stream.gripper.astype(int)
        ons = np.flatnonzero(np.diff(grip) == 1) + 1
        offs = np.flatnonzero(np.diff(grip) == -1) + 1
        if stream.gripper[0] or stream.gripper[-1] or len(ons) != len(offs):
            raise DataError(
                f"{where} has unpaired gripper events: expected the gripper open at the start and the end and "
                f"every close followed by an open, received closes at samples {ons.tolist()} and opens at "
                f"samples {offs.tolist()} (gripper {'closed' if stream.gripper[0] else 'open'} at the start, "
                f"{'closed' if stream.gripper[-1] else 'open'} at the end). Trim or fix the recording."
            )
        if not rec.objects:
            raise DataError(
                f"{where} has no perceived objects: expected the objects on the table at the start of the "
                "recording (Recording.objects), received none. Record the scene with the demonstration "
                "(a source that perceives objects), or add them to the recording."
            )
        found = []
        picks = [
            self._nearest(
                rec,
                where,
                stream.pose[on, :3],
                exclude=None,
                kind="grasp",
                sample=int(on),
                tolerance=self.grasp_tolerance_m,
                key="grasp_tolerance_m",
            )
            for on in ons
        ]
        by_name = {o.name: o for o in rec.objects}
        k = 0
        while k < len(ons):
            # A release over the picked box's own place, followed by a new grasp of it, is a lost
            # (dropped) and regrasped box: one grasp (from the last close), not a placement.
            while (
                k + 1 < len(ons)
                and picks[k + 1] == picks[k]
                and self._above(stream.pose[offs[k], :3], by_name[picks[k]])
            ):
                k += 1
            place = self._nearest(
                rec,
                where,
                stream.pose[offs[k], :3],
                exclude=picks[k],
                kind="release",
                sample=int(offs[k]),
                tolerance=self.place_tolerance_m,
                key="place_tolerance_m",
            )
            found.append(_Grasp(int(ons[k]), int(offs[k]), picks[k], place))
            k += 1
        return found

    def _above(self, point: np.ndarray, box: ObjectObservation) -> bool:
        """True when ``point`` is over ``box``'s footprint (within ``grasp_tolerance_m``), at any height."""
        level = np.array([point[0], point[1], box.pose[2]])
        return float(point_box_distance(level, box)) <= self.grasp_tolerance_m

    def _nearest(
        self,
        rec: Recording,
        where: str,
        point: np.ndarray,
        exclude: str | None,
        kind: str,
        sample: int,
        tolerance: float,
        key: str,
    ) -> str:
        """Name of the object nearest to ``point``, within ``tolerance``."""
        candidates = [o for o in rec.objects if o.name != exclude]
        if not candidates:
            raise DataError(
                f"{where} {kind} at sample {sample}: expected another object besides {exclude!r} to place it "
                f"with, received only {[o.name for o in rec.objects]}. Perceive every object on the table."
            )
        dist = np.array([float(point_box_distance(point, o)) for o in candidates])
        best = int(np.argmin(dist))
        if dist[best] > tolerance:
            raise DataError(
                f"{where} {kind} at sample {sample} has no object within {key}={tolerance:g} m: expected one "
                f"there, received the nearest, {candidates[best].name!r}, {dist[best]:.3f} m away from the "
                f"gripper at {np.round(point, 3).tolist()}. Check the object poses and the gripper channel, or "
                f"raise segmenter.{key}."
            )
        return candidates[best].name

    def _map(self, stream: ArmStream, grasps: list[_Grasp], traj_pose: np.ndarray) -> list[tuple[int, int]]:
        """Closest learned-trajectory index of every grasp and release of one recording, in order."""
        out, start = [], 0
        for g in grasps:
            pair = []
            for sample in (g.on, g.off):
                i = self._closest(stream.pose[sample], traj_pose, start)
                pair.append(i)
                start = min(i + 1, len(traj_pose) - 1)
            out.append((pair[0], pair[1]))
        return out

    def _closest(self, pose: np.ndarray, traj_pose: np.ndarray, start: int) -> int:
        cand = traj_pose[start:]
        cost = np.linalg.norm(cand[:, :3] - pose[:3], axis=1)
        cost += self.orientation_weight_m * np.radians(quat.angle_deg(cand[:, 3:], pose[3:]))
        return start + int(np.argmin(cost))
