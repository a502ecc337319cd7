"""One abstract contract per slot of the pipeline.

Stage objects follow scikit-learn's habits: ``__init__`` stores
hyper-parameters only (exactly the YAML keys), learned state ends in ``_``,
``fit`` returns ``self``. Stages do no file I/O and no logging: the pipeline
hands them data and the run log observes them through hooks. The long methods take an optional
keyword argument ``progress`` (:data:`Progress`) in the contract (``Source.load``, ``GMM.fit``,
``Compute.pairwise``; an executor's ``preview`` and ``execute`` may declare it): the pipeline passes a
``progress(done, total)`` callback (``lfd_progress``), or None; an implementation may ignore it.

=========  ==============================================================
slot       contract
=========  ==============================================================
source     ``load(seed, start) -> list[Recording]``
dtw        ``pairwise(series) -> (N, N, D)``, ``path(a, b) -> (P, 2)``
compute    ``pairwise(dtw, series) -> (N, N, D)`` (blocks, local or cluster)
selector   ``select(series, times, distances, dtw) -> Selection``
gmm        ``fit(X) -> self``; ``model_``, ``log_likelihood_``; a :class:`FramedGMM` also
           ``fit_frames(X, lengths, frames, names) -> self`` (``gmm=tpgmm``)
segmenter  ``segment(recordings, arms) -> Segmentation``
perception ``perceive(points, truth=None) -> tuple[ObjectObservation, ...]``
scene      ``perceive(seed) -> tuple[ObjectObservation, ...]``
executor   ``preview(task, scene)``, ``execute(task, scene) -> ExecutionReport``
=========  ==============================================================
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from lfd._stage import Stage, check_is_fitted
from lfd.maths.dtw import COSTS
from lfd.online.obstacles import parse_obstacles
from lfd.params import Options
from lfd.types import ArmResult, ExecutionReport, ObjectObservation, Recording, Segmentation, Selection, Task

__all__ = [
    "SLOTS",
    "Progress",
    "JointPlanner",
    "CONTRACTS",
    "Stage",
    "check_is_fitted",
    "Source",
    "DTW",
    "Compute",
    "Selector",
    "GMM",
    "FramedGMM",
    "Segmenter",
    "Perception",
    "ScenePerception",
    "Executor",
]

#: the optional ``progress(done, total)`` callback of the long methods (``lfd_progress``)
Progress = Callable[[int, int], None] | None
Boxes = Sequence[ObjectObservation]  # the perceived objects of a scene, or its obstacles

SLOTS = ("source", "dtw", "compute", "selector", "gmm", "segmenter", "perception", "scene", "executor")


class Source(Stage):
    """Where demonstrations come from.

    ``live`` sources (a simulator, a robot) record new demonstrations: the
    ``acquire`` stage appends what they return to the recordings store.
    Stored sources (files, MCAP) read existing ones and are learned from directly.
    """

    slot = "source"
    live: ClassVar[bool] = False

    @abstractmethod
    def load(self, *, seed: int = 0, start: int = 0, progress: Progress = None) -> list[Recording]:
        """Return the recordings, checked with :func:`lfd.checks.check_recordings`.

        ``seed`` seeds every random part; ``start`` is how many recordings the
        store already holds, so that a live source numbers new teachers after them;
        ``progress(done, total)``, if given, hears of each one recorded (a live source).
        """


class DTW(Stage):
    """Dynamic time warping backend.

    Cost definition (the same for every backend): with the local cost
    ``c(u) = |u|`` (``cost="absolute"``) or ``c(u) = u**2`` (``cost="squared"``),
    steps (1, 0), (0, 1), (1, 1) and no window,

    - per-dimension distance ``D_d(a, b) = min_W sum_{(i, j) in W} c(a[i, d] - b[j, d])``,
      square-rooted for ``"squared"`` (the dtaidistance and tslearn convention);
    - the multi-dimensional path minimises ``sum_{(i, j) in W} sum_d c(a[i, d] - b[j, d])``.

    The ``cost`` option and its check are declared here, once, for every backend: a backend
    stores ``self.cost`` and inherits :attr:`_parameter_constraints` (one with more options
    extends it: ``{**DTW._parameter_constraints, "parallel": [bool]}``).
    """

    slot = "dtw"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"cost": [Options(COSTS)]}
    cost: str

    def pairwise(self, series: Sequence[np.ndarray]) -> np.ndarray:
        """Per-dimension distances between all pairs.

        Parameters
        ----------
        series : list of ndarray, shape (n_i, D)

        Returns
        -------
        ndarray, shape (N, N, D)
            Symmetric, zero on the diagonal.
        """
        return self.pairwise_block(series, series)

    @abstractmethod
    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        """Per-dimension distances between every row series and every column series, (R, C, D)."""

    @abstractmethod
    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Multi-dimensional warping path between ``a`` (n, D) and ``b`` (m, D), (P, 2) int."""


class Compute(Stage):
    """Where the (N, N, D) distance matrices are computed: in blocks, locally or on a cluster."""

    slot = "compute"

    @abstractmethod
    def pairwise(
        self, dtw: DTW, series: Sequence[np.ndarray], progress: Callable[[int, int], None] | None = None
    ) -> np.ndarray:
        """Same result as ``dtw.pairwise(series)``, (N, N, D)."""


class Selector(Stage):
    """Chooses and aligns the demonstrations to learn from."""

    slot = "selector"

    @abstractmethod
    def select(
        self, series: Sequence[np.ndarray], times: Sequence[np.ndarray], distances: np.ndarray, dtw: DTW
    ) -> Selection:
        """Select from ``series`` (list of (n_i, 7)) with timestamps ``times`` (list of (n_i,))."""


class GMM(Stage):
    """Gaussian mixture fitted with EM. After ``fit``: ``model_``, ``log_likelihood_`` and, where the
    backend tried several K or scored the one it fitted, ``n_components_scores_`` (K -> BIC)."""

    slot = "gmm"
    model_: Any = None
    log_likelihood_: float | None = None
    n_components_scores_: dict[int, float] | None = None

    @abstractmethod
    def fit(self, X: np.ndarray, progress: Progress = None) -> GMM:
        """Fit on ``X`` of shape (n_samples, D); return ``self``. ``progress(done, total)``: EM iterations."""


class FramedGMM(GMM):
    """A GMM that also sees each demonstration from its task frames (task-parameterised, ``gmm=tpgmm``).

    The learn step checks ``isinstance(gmm, FramedGMM)`` and then calls :meth:`fit_frames` with each
    aligned demonstration's frames (:func:`lfd.learning.frames.demonstration_frames`) instead of ``fit``;
    ``model_`` is then the mixture in the first demonstration's frames (D = 8), whose GMR is its
    learned trajectory.
    """

    @abstractmethod
    def fit_frames(self, X: np.ndarray, lengths: Sequence[int], frames: np.ndarray, names: Sequence[str]) -> FramedGMM:
        """Fit on ``X`` (n_samples, 8) ``[t, pose]``, the demonstrations' rows one after the other.

        ``lengths`` (N,) are the demonstrations' row counts (summing to n_samples), ``frames`` (N, F, 7)
        each demonstration's frame poses, ``names`` (F,) the frames' names (``start``, ``left_pick_1``, ...).
        """


class Segmenter(Stage):
    """High-level learning: labels objects and splits the task into actions."""

    slot = "segmenter"

    @abstractmethod
    def segment(self, recordings: Sequence[Recording], arms: dict[str, ArmResult]) -> Segmentation:
        """Label the objects and order the actions of both arms."""


class Perception(Stage):
    """Objects (pose, size) from what a camera sees: the paper's environmental perception module.

    ``needs_cloud`` says whether :meth:`perceive` reads the points (``rgbd``) or only the
    simulator's truth (``truth``): a scene or source renders its camera only for the former.
    After a call, ``detections_`` lists one dict per object ``{name, position, yaw_deg, size}``
    (``yaw_deg`` None for an object that is not a box: a bottle, a mug).
    """

    slot = "perception"
    needs_cloud: ClassVar[bool] = True
    detections_: list[dict[str, Any]] | None = None

    @abstractmethod
    def perceive(
        self, points: np.ndarray | None = None, *, truth: Sequence[ObjectObservation] | None = None
    ) -> tuple[ObjectObservation, ...]:
        """The objects standing on the table.

        Parameters
        ----------
        points : ndarray, shape (N, 3) or (H, W, 3), optional
            The cloud in the robot's frame (metres); NaN where a pixel has no depth.
        truth : sequence of ObjectObservation, optional
            The true objects, where known (the simulator).
        """


class ScenePerception(Stage):
    """Perceives the objects on the table for the online phase."""

    slot = "scene"

    @abstractmethod
    def perceive(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        """Return the perceived objects."""

    def perceive_obstacles(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        """Boxes the demonstrations never saw (default: the ``obstacles`` parameter, ``scene.obstacles``)."""
        return parse_obstacles(getattr(self, "obstacles", None))

    def truth(self, *, seed: int = 0) -> tuple[ObjectObservation, ...] | None:
        """The true objects of :meth:`perceive` with the same seed, where known (a simulator); else None."""
        return None

    def perception_details(self) -> dict[str, Any] | None:
        """What the last :meth:`perceive` saw beyond the objects (default None): ``detections``
        (``Perception.detections_``) and, for a camera, ``cloud`` (an (N, 3) downsampled array)."""
        return None


class Executor(Stage):
    """Previews a task in a virtual environment and executes it."""

    slot = "executor"

    @abstractmethod
    def preview(self, task: Task, scene: Boxes, progress: Progress = None, obstacles: Boxes = ()) -> ExecutionReport:
        """Simulate the task on ``scene``, clear of ``obstacles`` (boxes), and predict its outcome; renders frames.

        ``progress(done, total)``, if given, is called as it goes (an executor may ignore it).
        """

    @abstractmethod
    def execute(self, task: Task, scene: Boxes, progress: Progress = None, obstacles: Boxes = ()) -> ExecutionReport:
        """Perform the task (clear of ``obstacles``) and check its success."""

    def close(self) -> None:
        """Release what the executor holds (simulation clients, a robot's connection); default nothing."""

    def workspace(self) -> dict[str, dict[str, Any]] | None:
        """Where each arm reaches, for matching's refusals (:mod:`lfd.online.reach`); None: not known.

        Per arm: ``base`` (3,) in the world frame, ``reach_m`` (the tool flange's reach from it),
        ``tool_m`` (the tool's length beyond the flange), ``robot`` (its name as a person says it).
        """
        return None


@runtime_checkable
class JointPlanner(Protocol):
    """An executor with a robot model, as the robot exports need it (``executor=pybullet``): the joint plan of a
    preview, the joint limits, home configuration, forward kinematics and frames, and a joint-space replay."""

    def joint_plan(self, task: Task, scene: Sequence[ObjectObservation]) -> tuple[ExecutionReport, dict]: ...
    def joint_limits(self, arm: str) -> dict[str, Any]: ...
    def home_joints(self, arm: str) -> np.ndarray: ...
    def tip_poses(self, arm: str, q: np.ndarray) -> np.ndarray: ...
    def robot_frames(self, arm: str) -> dict[str, np.ndarray]: ...
    def replay(self, task: Task, scene: Sequence[ObjectObservation], plans: dict) -> ExecutionReport: ...
    def program_collisions(self, scene: Boxes, programs: dict, boxes_at_turn: dict, obstacles: Boxes = ()) -> list: ...


CONTRACTS: dict[str, type[Stage]] = {
    "source": Source,
    "dtw": DTW,
    "compute": Compute,
    "selector": Selector,
    "gmm": GMM,
    "segmenter": Segmenter,
    "perception": Perception,
    "scene": ScenePerception,
    "executor": Executor,
}
