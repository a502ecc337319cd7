"""One abstract contract per slot of the pipeline.

Stage objects follow scikit-learn's habits: ``__init__`` stores
hyper-parameters only (exactly the YAML keys), learned state ends in ``_``,
``fit`` returns ``self``. Stages do no file I/O and no logging: the pipeline
hands them data and the run log observes them through hooks. A long method
(``load``, ``fit``, ``preview``, ``execute``) may declare an optional keyword argument
``progress``: the pipeline then passes a ``progress(done, total)`` callback (``lfd_progress``).

=========  ==============================================================
slot       contract
=========  ==============================================================
source     ``load(seed, start) -> list[Recording]``
dtw        ``pairwise(series) -> (N, N, D)``, ``path(a, b) -> (P, 2)``
compute    ``pairwise(dtw, series) -> (N, N, D)`` (blocks, local or cluster)
selector   ``select(series, times, distances, dtw) -> Selection``
gmm        ``fit(X) -> self``; ``model_``, ``log_likelihood_``
segmenter  ``segment(recordings, arms) -> Segmentation``
perception ``perceive(points, truth=None) -> tuple[ObjectObservation, ...]``
scene      ``perceive(seed) -> tuple[ObjectObservation, ...]``
executor   ``preview(task, scene)``, ``execute(task, scene) -> ExecutionReport``
=========  ==============================================================
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.errors import NotFittedError, ParameterError
from lfd.online.obstacles import parse_obstacles
from lfd.params import validate_params
from lfd.types import ArmResult, ExecutionReport, ObjectObservation, Recording, Segmentation, Selection, Task

__all__ = [
    "SLOTS",
    "CONTRACTS",
    "Stage",
    "check_is_fitted",
    "Source",
    "DTW",
    "Compute",
    "Selector",
    "GMM",
    "Segmenter",
    "Perception",
    "ScenePerception",
    "Executor",
]

SLOTS = ("source", "dtw", "compute", "selector", "gmm", "segmenter", "perception", "scene", "executor")


class Stage(ABC):  # noqa: B024 (no abstract method of its own: the slot bases below declare them)
    """Base of every stage: parameters, ``get_params``, a readable ``repr``."""

    slot: ClassVar[str] = ""
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {}

    @classmethod
    def param_names(cls) -> list[str]:
        """The constructor's keyword names: exactly the YAML keys of this stage."""
        sig = inspect.signature(cls.__init__)
        kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
        return [p.name for p in sig.parameters.values() if p.name != "self" and p.kind in kinds]

    @classmethod
    def default_params(cls) -> dict[str, Any]:
        """Constructor defaults (used to generate a config option for plugins without a YAML)."""
        sig = inspect.signature(cls.__init__)
        return {
            p.name: p.default
            for p in sig.parameters.values()
            if p.name != "self" and p.default is not inspect.Parameter.empty
        }

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyper-parameters by name, as scikit-learn's ``get_params``.

        Parameters
        ----------
        deep : bool, default True
            Also list the parameters of nested objects that have ``get_params``
            (a stage given as a parameter) as ``<name>__<key>``.
        """
        out: dict[str, Any] = {}
        for name in self.param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{name}__{key}", v) for key, v in value.get_params().items())
            out[name] = value
        return out

    def set_params(self, **params: Any) -> Stage:
        """Set hyper-parameters by name (``<name>__<key>`` for nested objects) and return ``self``.

        The new values are checked like :func:`lfd.create` checks them; on a
        :class:`~lfd.errors.ParameterError` the stage keeps its earlier values.
        """
        if not params:
            return self
        names = self.param_names()
        direct: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        unknown = []
        for key, value in params.items():
            name, delim, sub = key.partition("__")
            inner = getattr(self, name, None) if name in names else None
            if name not in names or (delim and sub not in _deep_names(inner)):
                unknown.append(key)
            elif delim:
                nested.setdefault(name, {})[sub] = value
            else:
                direct[name] = value
        if unknown:
            raise ParameterError(
                f"Unknown parameter(s) {sorted(unknown)} for {type(self).__name__}: expected some of "
                f"{list(self.get_params(deep=True))}, received {sorted(params)}. Use one of the expected names "
                "(a nested object's as <name>__<key>); get_params() lists them with their current values."
            )
        before = {name: getattr(self, name) for name in direct}
        for name, value in direct.items():
            setattr(self, name, value)
        try:
            self.validate_params()
            for name, sub_params in nested.items():
                getattr(self, name).set_params(**sub_params)
        except ParameterError:
            for name, value in before.items():
                setattr(self, name, value)
            raise
        return self

    def validate_params(self) -> None:
        validate_params(self)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params(deep=False).items())
        return f"{type(self).__name__}({args})"


def _deep_names(obj: Any) -> set[str]:
    """The (deep) parameter names of a nested object; none for a plain value."""
    if not hasattr(obj, "get_params") or not hasattr(obj, "set_params") or isinstance(obj, type):
        return set()
    return set(obj.get_params())


def check_is_fitted(stage: Stage, attribute: str) -> None:
    """Raise :class:`NotFittedError` if ``stage`` has no ``attribute`` yet."""
    if getattr(stage, attribute, None) is None:
        raise NotFittedError(
            f"This {type(stage).__name__} is not fitted yet: expected {attribute!r} to be set by fit(), "
            "received an unfitted object. Call fit(X) before using it."
        )


class Source(Stage):
    """Where demonstrations come from.

    ``live`` sources (a simulator, a robot) record new demonstrations: the
    ``acquire`` stage appends what they return to the recordings store.
    Stored sources (files, MCAP) read existing ones and are learned from directly.
    """

    slot = "source"
    live: ClassVar[bool] = False

    @abstractmethod
    def load(self, *, seed: int = 0, start: int = 0) -> list[Recording]:
        """Return the recordings, checked with :func:`lfd.checks.check_recordings`.

        ``seed`` seeds every random part; ``start`` is how many recordings the
        store already holds, so that a live source numbers new teachers after them.
        """


class DTW(Stage):
    """Dynamic time warping backend.

    Cost definition (the same for every backend): with the local cost
    ``c(u) = |u|`` (``cost="absolute"``) or ``c(u) = u**2`` (``cost="squared"``),
    steps (1, 0), (0, 1), (1, 1) and no window,

    - per-dimension distance ``D_d(a, b) = min_W sum_{(i, j) in W} c(a[i, d] - b[j, d])``,
      square-rooted for ``"squared"`` (the dtaidistance and tslearn convention);
    - the multi-dimensional path minimises ``sum_{(i, j) in W} sum_d c(a[i, d] - b[j, d])``.
    """

    slot = "dtw"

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
    """Gaussian mixture fitted with EM. After ``fit``: ``model_`` and ``log_likelihood_``."""

    slot = "gmm"
    model_: Any = None
    log_likelihood_: float | None = None

    @abstractmethod
    def fit(self, X: np.ndarray) -> GMM:
        """Fit on ``X`` of shape (n_samples, D); return ``self``."""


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
    def preview(self, task: Task, scene: Sequence[ObjectObservation]) -> ExecutionReport:
        """Simulate the task on ``scene`` and predict its outcome; renders frames."""

    @abstractmethod
    def execute(self, task: Task, scene: Sequence[ObjectObservation]) -> ExecutionReport:
        """Perform the task and check its success."""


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
