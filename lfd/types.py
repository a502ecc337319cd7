"""lfd's data types: frozen dataclasses over float64 numpy arrays.

Time runs along axis 0. A pose is ``(x, y, z, qx, qy, qz, qw)``: metres and a
unit quaternion with the scalar LAST (the paper's, pybullet's and ROS's order).
Shapes are checked on construction; a wrong one raises
:class:`lfd.errors.DataError` naming the field, the expected and the received
shape. Content checks (NaN, time order, quaternion norm) live in
:mod:`lfd.checks`, because they need the recording's name to be useful.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from lfd.errors import DataError

__all__ = [
    "POSE_DIMS",
    "ARMS",
    "ArmStream",
    "ObjectObservation",
    "Recording",
    "Selection",
    "MixtureModel",
    "LearnedTrajectory",
    "Action",
    "ArmModel",
    "ActionPoint",
    "Task",
    "ArmResult",
    "Segmentation",
    "ExecutionReport",
    "StoredObject",
    "Candidate",
    "CandidateScore",
    "MatchResult",
    "Reproduction",
    "Placement",
    # step records
    "Acquired",
    "Loaded",
    "Learned",
    "Distances",
    "Selected",
    "Fitted",
    "Reproduced",
    "Segmented",
    "Stored",
    "Figures",
    "Perceived",
    "Matched",
    "Played",
    "Corrected",
    "Quality",
    "Decided",
]

POSE_DIMS = ("x", "y", "z", "qx", "qy", "qz", "qw")
ARMS = ("left", "right")


def _array(owner: str, name: str, value: Any, shape: tuple[int | None, ...], dtype: Any = np.float64) -> np.ndarray:
    """Return ``value`` as a read-only array of ``dtype``; check its shape (None = any)."""
    kind = value.dtype.kind if isinstance(value, np.ndarray) else ""
    if kind == "c" and np.dtype(dtype).kind != "c":  # np.array(..., float) would drop the imaginary part
        raise DataError(
            f"{owner}.{name} holds complex values ({value.dtype}): expected real numbers, received complex ones. "
            "Pass the real values (np.real(x) if the imaginary part is zero on purpose)."
        )
    try:
        arr = np.array(value, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:  # complex Python numbers, strings, ragged lists
        raise DataError(
            f"{owner}.{name} is not an array of {np.dtype(dtype)}: expected numbers, received {type(value).__name__} "
            f"({exc}). Pass a numeric array."
        ) from exc
    ok = arr.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, arr.shape))
    if not ok:
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise DataError(
            f"{owner}.{name} has the wrong shape: expected {want}, received {arr.shape}. Pass an array of shape {want}."
        )
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, init=False)
class ArmStream:
    """What one arm's own sensors recorded during a demonstration.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Seconds, strictly increasing.
    pose : ndarray, shape (n, 7)
        End-effector pose ``(x, y, z, qx, qy, qz, qw)``.
    gripper : ndarray of bool, shape (n,)
        True while the gripper grips.
    joints : ndarray, shape (n, n_joints), optional
        Joint angles in radians.
    """

    t: np.ndarray
    pose: np.ndarray
    gripper: np.ndarray
    joints: np.ndarray | None = None

    # init=False: the constructor takes gripper=None (never gripped: all False); the attribute is always an array
    def __init__(
        self, t: np.ndarray, pose: np.ndarray, gripper: np.ndarray | None = None, joints: np.ndarray | None = None
    ) -> None:
        t = _array("ArmStream", "t", t, (None,))
        n = t.shape[0]
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "pose", _array("ArmStream", "pose", pose, (n, 7)))
        grip = np.zeros(n, bool) if gripper is None else gripper
        object.__setattr__(self, "gripper", _array("ArmStream", "gripper", grip, (n,), bool))
        if joints is not None:
            joints = _array("ArmStream", "joints", joints, (n, None))
        object.__setattr__(self, "joints", joints)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def has_gripper_events(self) -> bool:
        """True when the gripper status changes at least once."""
        return bool(np.any(self.gripper[1:] != self.gripper[:-1]))


@dataclass(frozen=True)
class ObjectObservation:
    """One perceived object: a box with a pose and a size.

    Attributes
    ----------
    name : str
        The perception's name for it (``"A"``), or its label in a task (``"left_pick_1"``).
    pose : ndarray, shape (7,)
    size : ndarray, shape (3,)
        Box dimensions in metres.
    """

    name: str
    pose: np.ndarray
    size: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", _array(f"ObjectObservation({self.name!r})", "pose", self.pose, (7,)))
        object.__setattr__(self, "size", _array(f"ObjectObservation({self.name!r})", "size", self.size, (3,)))


@dataclass(frozen=True)
class Recording:
    """One demonstration session by one teacher.

    Attributes
    ----------
    arms : dict of str to ArmStream
        ``"left"`` and/or ``"right"``.
    objects : tuple of ObjectObservation
        The objects as perceived at the start of the recording.
    teacher : str
    name : str
        Where it came from (file name, ``sim-teacher-3``); used in error messages.
    meta : dict
        JSON-serialisable extras (teacher style, mistakes, source).
    robot_description : str
        The URDF of the robot that recorded it (its links named as in ``ArmStream.joints``'
        model), where the source knows it; ``""`` otherwise. Recording files carry it for Foxglove.
    """

    arms: dict[str, ArmStream]
    objects: tuple[ObjectObservation, ...] = ()
    teacher: str = ""
    name: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    robot_description: str = ""

    def __post_init__(self) -> None:
        if not self.arms:
            raise DataError(
                f"Recording {self.name!r} has no arm streams: expected at least one of {ARMS}, received none."
            )
        object.__setattr__(self, "objects", tuple(self.objects))


@dataclass(frozen=True)
class Selection:
    """The result of selecting and aligning demonstrations (paper eq. 1-2).

    Attributes
    ----------
    distances : ndarray, shape (N, N, D)
        Per-dimension DTW distances.
    similarity : ndarray, shape (N,)
        ``similarity[i] = sum_j distances[i, j, dims].sum()``.
    reference : int
    partners : tuple of int
        The recordings aligned to the reference (the paper: the single most similar one).
    path : ndarray of int, shape (P, 2)
        Warping path between the reference and the first partner.
    aligned : ndarray, shape (1 + len(partners), P, 7)
        The reference and its partners on the common time base.
    t : ndarray, shape (P,)
        The common time base (seconds, from the reference's clock).
    dims : tuple of int
        The pose dimensions the distances were summed over.
    """

    distances: np.ndarray
    similarity: np.ndarray
    reference: int
    partners: tuple[int, ...]
    path: np.ndarray
    aligned: np.ndarray
    t: np.ndarray
    dims: tuple[int, ...] = tuple(range(7))

    def __post_init__(self) -> None:
        d = _array("Selection", "distances", self.distances, (None, None, None))
        n = d.shape[0]
        object.__setattr__(self, "distances", d)
        object.__setattr__(self, "similarity", _array("Selection", "similarity", self.similarity, (n,)))
        object.__setattr__(self, "path", _array("Selection", "path", self.path, (None, 2), np.int64))
        p = self.path.shape[0]
        object.__setattr__(
            self, "aligned", _array("Selection", "aligned", self.aligned, (1 + len(self.partners), p, 7))
        )
        object.__setattr__(self, "t", _array("Selection", "t", self.t, (p,)))
        object.__setattr__(self, "partners", tuple(int(i) for i in self.partners))
        object.__setattr__(self, "reference", int(self.reference))

    @property
    def selected(self) -> tuple[int, ...]:
        """The reference followed by its partners."""
        return (self.reference, *self.partners)


@dataclass(frozen=True)
class MixtureModel:
    """A Gaussian mixture over ``[t, x, y, z, qx, qy, qz, qw]`` (paper eq. 3).

    Attributes
    ----------
    priors : ndarray, shape (K,)
    means : ndarray, shape (K, D)
    covariances : ndarray, shape (K, D, D)
    """

    priors: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    def __post_init__(self) -> None:
        pri = _array("MixtureModel", "priors", self.priors, (None,))
        k = pri.shape[0]
        object.__setattr__(self, "priors", pri)
        means = _array("MixtureModel", "means", self.means, (k, None))
        dim = means.shape[1]
        object.__setattr__(self, "means", means)
        object.__setattr__(self, "covariances", _array("MixtureModel", "covariances", self.covariances, (k, dim, dim)))

    @property
    def n_components(self) -> int:
        return int(self.priors.shape[0])


@dataclass(frozen=True)
class LearnedTrajectory:
    """The GMR output (paper eq. 4).

    Attributes
    ----------
    t : ndarray, shape (m,)
    pose : ndarray, shape (m, 7)
        Unit quaternions.
    covariance : ndarray, shape (m, 7, 7)
    """

    t: np.ndarray
    pose: np.ndarray
    covariance: np.ndarray

    def __post_init__(self) -> None:
        t = _array("LearnedTrajectory", "t", self.t, (None,))
        m = t.shape[0]
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "pose", _array("LearnedTrajectory", "pose", self.pose, (m, 7)))
        object.__setattr__(self, "covariance", _array("LearnedTrajectory", "covariance", self.covariance, (m, 7, 7)))


@dataclass(frozen=True)
class Action:
    """One step of a task: ``kind`` in (grasp, carry, release, retreat, ...).

    ``start`` and ``stop`` index the arm's learned trajectory (``stop`` exclusive).
    """

    kind: str
    arm: str
    object_id: str
    start: int
    stop: int


@dataclass(frozen=True)
class ArmModel:
    """What was learned for one arm."""

    model: MixtureModel
    trajectory: LearnedTrajectory


@dataclass(frozen=True)
class ActionPoint:
    """One grasp of an arm and its release, as indices of the arm's learned trajectory.

    Beyond the paper, the gripper's pose relative to the boxes at both events
    (poses (7,) in the boxes' table frames, :func:`lfd.geometry.flat_pose`):
    the executors pin the action points to the perceived boxes with them.

    Attributes
    ----------
    grasp, release : int
        The trajectory samples where the gripper closes and opens.
    pick, place : str
        The labels of the picked object and of the object it is placed on or next to.
    grasp_offset : ndarray, shape (7,), optional
        The gripper at the close, in the picked object's frame.
    release_offset : ndarray, shape (7,), optional
        The gripper at the open, in the place object's frame.
    placed_offset : ndarray, shape (7,), optional
        The released object (carried rigidly), in the place object's frame.
    relation : str
        ``"on"``, ``"next_to"`` or ``"apart"`` (:func:`lfd.geometry.relation`); ``""`` when unknown.
    grasp_per_recording, release_per_recording : tuple of int
        The action point found in each selected recording (their rounded mean is ``grasp`` / ``release``).
    """

    grasp: int
    release: int
    pick: str
    place: str
    grasp_offset: np.ndarray | None = None
    release_offset: np.ndarray | None = None
    placed_offset: np.ndarray | None = None
    relation: str = ""
    grasp_per_recording: tuple[int, ...] = ()
    release_per_recording: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "grasp", int(self.grasp))
        object.__setattr__(self, "release", int(self.release))
        for name in ("grasp_offset", "release_offset", "placed_offset"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _array("ActionPoint", name, getattr(self, name), (7,)))
        object.__setattr__(self, "grasp_per_recording", tuple(int(i) for i in self.grasp_per_recording))
        object.__setattr__(self, "release_per_recording", tuple(int(i) for i in self.release_per_recording))

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data (the task library stores it so)."""
        out: dict[str, Any] = {
            "grasp": self.grasp,
            "release": self.release,
            "pick": self.pick,
            "place": self.place,
            "relation": self.relation,
            "grasp_per_recording": list(self.grasp_per_recording),
            "release_per_recording": list(self.release_per_recording),
        }
        for name in ("grasp_offset", "release_offset", "placed_offset"):
            value = getattr(self, name)
            out[name] = None if value is None else value.tolist()
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ActionPoint:
        """Inverse of :meth:`to_json`; also reads the library's schema-1 records (``per_recording``)."""
        per = data.get("per_recording") or {}
        return cls(
            grasp=data["grasp"],
            release=data["release"],
            pick=data["pick"],
            place=data["place"],
            grasp_offset=data.get("grasp_offset"),
            release_offset=data.get("release_offset"),
            placed_offset=data.get("placed_offset"),
            relation=data.get("relation") or "",
            grasp_per_recording=data.get("grasp_per_recording", per.get("grasp", ())),
            release_per_recording=data.get("release_per_recording", per.get("release", ())),
        )


@dataclass(frozen=True)
class Task:
    """A learned task, as stored in the Task Robot Library.

    Attributes
    ----------
    name : str
    objects : tuple of ObjectObservation
        Labelled objects (``left_pick_1``, ...). One perceived object may appear
        under several labels (C is ``left_place_1`` and ``right_place_1``).
    arms : dict of str to ArmModel
    actions : tuple of Action
        The ordered sequence over both arms.
    provenance : dict
        Recordings used and selected, the composed config, lfd's version (JSON data).
    version : int
        Set by the library; 0 before it is stored.
    labels : dict of str to str
        Label -> the perceived object's name (``{"left_place_1": "C", "right_place_1": "C"}``):
        which labels are one object, for matching.
    action_points : dict of str to tuple of ActionPoint
        Per arm, its grasp-release pairs in trajectory order.
    """

    name: str
    objects: tuple[ObjectObservation, ...]
    arms: dict[str, ArmModel]
    actions: tuple[Action, ...]
    provenance: dict[str, Any] = field(default_factory=dict)
    version: int = 0
    labels: dict[str, str] = field(default_factory=dict)
    action_points: dict[str, tuple[ActionPoint, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class ArmResult:
    """What the low-level learning produced for one arm.

    Attributes
    ----------
    arm : str
    recording_ids : tuple of int
        Which recordings (indices in load order) had this arm; ``selection``'s
        indices index this tuple.
    selection : Selection
    model : MixtureModel
    trajectory : LearnedTrajectory
    log_likelihood : float
        Mean log-likelihood per training sample of the fitted GMM.
    rmse_position_m, rmse_orientation_deg : float
        The learned trajectory's error against the aligned demonstrations (NaN when not measured).
    """

    arm: str
    recording_ids: tuple[int, ...]
    selection: Selection
    model: MixtureModel
    trajectory: LearnedTrajectory
    log_likelihood: float
    rmse_position_m: float = float("nan")
    rmse_orientation_deg: float = float("nan")
    n_components_scores: dict[int, float] = field(default_factory=dict)

    def recording_of(self, selection_index: int) -> int:
        """Index in load order of the recording at ``selection_index``."""
        return self.recording_ids[selection_index]


@dataclass(frozen=True)
class Segmentation:
    """High-level learning output (paper section 3.2).

    Attributes
    ----------
    objects : tuple of ObjectObservation
        The labelled objects (``left_pick_1``, ...), as perceived in each arm's reference recording.
    actions : tuple of Action
        The ordered actions over both arms.
    labels : dict of str to str
        Label -> perceived object name.
    arm_order : tuple of str
        The arms in the order they act.
    first_grasp_s : dict of str to float
        Per arm, the mean time of its first grasp in the selected recordings (orders the arms).
    action_points : dict of str to tuple of ActionPoint
        Per arm, its grasp-release pairs.
    recordings : dict of str to tuple of str
        Per arm, the names of the recordings the action points were found in.
    """

    objects: tuple[ObjectObservation, ...]
    actions: tuple[Action, ...]
    labels: dict[str, str] = field(default_factory=dict)
    arm_order: tuple[str, ...] = ()
    first_grasp_s: dict[str, float] = field(default_factory=dict)
    action_points: dict[str, tuple[ActionPoint, ...]] = field(default_factory=dict)
    recordings: dict[str, tuple[str, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class ExecutionReport:
    """What a preview or an execution did.

    Attributes
    ----------
    success : bool
        All checks passed.
    checks : dict of str to bool
        Each success check by name (``"A_on_C"``, ``"left_retreated"``, ...).
    details : dict
        JSON-serialisable measurements behind the checks.
    frames : ndarray of uint8, shape (F, H, W, 3), optional
        Rendered images for the animation (preview).
    object_tracks : dict of str to ndarray, shape (F, 7)
        Object poses per frame, for the run log.
    arm_tracks : dict of str to ndarray, shape (F, 7)
        End-effector poses per frame.
    frame_times : ndarray, shape (F,)
    link_tracks : dict of str to ndarray, shape (F, 7)
        The robot model's links (``left_shoulder_link``, ...) in the world per frame, where the
        executor has a model; with ``link_parents`` (link -> parent link, ``world`` for a root) and
        ``robot_description`` (its URDF) they show the robot moving in Foxglove.
    planned_paths : dict of str to ndarray, shape (m, 7)
        Per arm, the tool path the run followed: the learned trajectory adapted to the perceived
        objects (and bent around obstacles), on the learned trajectory's samples.
    phases : list of dict of str to str
        Per frame, each arm's phase (``carry A``, ``waiting``, ``done``), where the executor knows it.
    """

    success: bool
    checks: dict[str, bool]
    details: dict[str, Any] = field(default_factory=dict)
    frames: np.ndarray | None = None
    object_tracks: dict[str, np.ndarray] = field(default_factory=dict)
    arm_tracks: dict[str, np.ndarray] = field(default_factory=dict)
    frame_times: np.ndarray | None = None
    link_tracks: dict[str, np.ndarray] = field(default_factory=dict)
    link_parents: dict[str, str] = field(default_factory=dict)
    robot_description: str = ""
    planned_paths: dict[str, np.ndarray] = field(default_factory=dict)
    phases: list[dict[str, str]] = field(default_factory=list)

    @property
    def failed(self) -> list[str]:
        return [name for name, ok in self.checks.items() if not ok]


# --------------------------------------------------------------------------- matching
@dataclass(frozen=True)
class StoredObject:
    """One distinct object of a task: its labels, perceived name, centre (3,) and size (3,)."""

    labels: tuple[str, ...]
    perceived: str
    position: np.ndarray
    size: np.ndarray


@dataclass(frozen=True)
class Candidate:
    """A task as matching sees it: name, version and distinct objects."""

    name: str
    version: int
    objects: tuple[StoredObject, ...]


@dataclass(frozen=True)
class CandidateScore:
    """How one candidate compares with the scene.

    ``assignment`` maps each label to a scene object's name; ``differences``
    lists, per distinct object, what differed (empty when it matches).
    """

    name: str
    version: int
    matched: bool
    score: float
    cost: float
    assignment: dict[str, str]
    differences: tuple[str, ...] = ()
    refused: tuple[str, ...] = ()  # why the scene is beyond the task's reach, where sizes and relations match


@dataclass(frozen=True)
class MatchResult:
    """The best matching task and how well it matches.

    Attributes
    ----------
    task : str
        The task's name (``library.get(result.task, result.version)``).
    version : int
    score : float in [0, 1]
    assignment : dict of str to str
        Task label -> scene object name.
    candidates : tuple of CandidateScore
        Every candidate scored, best first.
    why : str
        What was compared (sizes, relations, the rigid move, the pose distance, the reach).
    loaded : Task or None
        The stored task, filled by :func:`lfd.online.matching.match`.
    """

    task: str
    version: int
    score: float
    assignment: dict[str, str]
    candidates: tuple[CandidateScore, ...]
    why: str = ""
    loaded: Task | None = field(default=None, compare=False)


# --------------------------------------------------------------------------- reproduction
@dataclass(frozen=True)
class Reproduction:
    """What an executor plays: per arm, poses and gripper commands on the learned time base.

    Attributes
    ----------
    t : dict of str to ndarray, shape (m,)
    pose : dict of str to ndarray, shape (m, 7)
    gripper : dict of str to ndarray of bool, shape (m,)
    arm_order : tuple of str
        The arms in the order they act (from the task's action sequence).
    assignment : dict of str to ObjectObservation
        The perceived object behind each task label.
    adapted : bool
    window : dict of str to (int, int)
        The arm's active samples ``[start, stop)`` (:func:`active_window`): the arms
        act one after the other, so the waiting at home is not played.
    """

    t: dict[str, np.ndarray]
    pose: dict[str, np.ndarray]
    gripper: dict[str, np.ndarray]
    arm_order: tuple[str, ...]
    assignment: dict[str, ObjectObservation]
    adapted: bool
    window: dict[str, tuple[int, int]]


@dataclass(frozen=True)
class Placement:
    """One grasp-release of a task and what it did in the demonstration.

    Attributes
    ----------
    arm, pick, place : str
        The arm and the labels of the picked and the place object.
    grasp, release : int
        Indices of the action points on the arm's learned trajectory.
    relation : str
        ``"on"``, ``"next_to"`` or ``"apart"`` (:func:`relation`): how the
        picked object stood relative to the place object once released.
    offset : ndarray, shape (7,)
        The released object's pose in the place object's frame.
    """

    arm: str
    pick: str
    place: str
    grasp: int
    release: int
    relation: str
    offset: np.ndarray


# --------------------------------------------------------------------------- step records
# What each step of a run hands its observers: the record its function returns, whose fields are the step's
# outputs (lfd.steps.STEPS names the record of each step; lfd.learning.arms and lfd.app.steps hold the functions).
class Acquired(NamedTuple):
    recordings: list[Recording]
    paths: list[str]


class Loaded(NamedTuple):
    recordings: list[Recording]


class Learned(NamedTuple):
    results: dict[str, ArmResult]


class Distances(NamedTuple):
    distances: np.ndarray  # (N, N, 7)


class Selected(NamedTuple):
    selection: Selection
    recording_ids: tuple[int, ...]


class Fitted(NamedTuple):
    model: MixtureModel
    log_likelihood: float
    scores: dict[int, float] = {}  # noqa: RUF012 (a NamedTuple default; never mutated)


class Reproduced(NamedTuple):
    trajectory: LearnedTrajectory
    rmse_position_m: float
    rmse_orientation_deg: float


class Quality(NamedTuple):
    report: dict[str, dict[str, dict[str, Any]]]


class Segmented(NamedTuple):
    segmentation: Segmentation


class Stored(NamedTuple):
    task: Task
    version: int
    path: str


class Figures(NamedTuple):
    files: list[str]


class Perceived(NamedTuple):
    scene: tuple[ObjectObservation, ...]
    obstacles: tuple[ObjectObservation, ...] = ()
    #: what the perception saw beyond the objects, where it says (a camera's): ``cloud`` (N, 3) downsampled,
    #: ``detections`` (``online.perceived``), ``errors`` against the simulator's truth (``online.perception``)
    perception: dict[str, Any] | None = None


class Matched(NamedTuple):
    task: Task
    version: int
    score: float
    assignment: dict[str, str]
    candidates: list[dict[str, Any]]
    why: str = ""  # what matching compared (``online.match_why``)


class Played(NamedTuple):
    report: ExecutionReport


class Corrected(NamedTuple):
    task: Task
    record: dict[str, Any]


class Decided(NamedTuple):
    decision: str
    decided_by: str = ""  # console | terminal | auto-no-terminal | preset-yes | preset-no
    seconds: float = 0.0  # spent asking
    decided_at: str = ""  # when, ISO 8601 in UTC (``2026-12-16T22:57:37+00:00``)
    refused: str = ""  # why lfd rejected without a person (a predicted failure under confirm=auto|yes); "" otherwise
