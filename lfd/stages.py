"""One abstract contract per slot of the pipeline.

Stage objects follow scikit-learn's habits: ``__init__`` stores
hyper-parameters only (exactly the YAML keys), learned state ends in ``_``,
``fit`` returns ``self``. Stages do no file I/O and no logging: the pipeline
hands them data and the run log observes them through hooks.

=========  ==============================================================
slot       contract
=========  ==============================================================
source     ``load(seed, start) -> list[Recording]``
dtw        ``pairwise(series) -> (N, N, D)``, ``path(a, b) -> (P, 2)``
compute    ``pairwise(dtw, series) -> (N, N, D)`` (blocks, local or cluster)
selector   ``select(series, times, distances, dtw) -> Selection``
gmm        ``fit(X) -> self``; ``model_``, ``log_likelihood_``
segmenter  ``segment(recordings, arms) -> Segmentation``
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

from lfd.errors import NotFittedError
from lfd.params import validate_params
from lfd.types import ArmResult, ExecutionReport, ObjectObservation, Recording, Segmentation, Selection, Task

SLOTS = ("source", "dtw", "compute", "selector", "gmm", "segmenter", "scene", "executor")


class Stage(ABC):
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
        return {p.name: p.default for p in sig.parameters.values()
                if p.name != "self" and p.default is not inspect.Parameter.empty}

    def get_params(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.param_names()}

    def validate_params(self) -> None:
        validate_params(self)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"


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
    def pairwise(self, dtw: DTW, series: Sequence[np.ndarray],
                 progress: Callable[[int, int], None] | None = None) -> np.ndarray:
        """Same result as ``dtw.pairwise(series)``, (N, N, D)."""


class Selector(Stage):
    """Chooses and aligns the demonstrations to learn from."""

    slot = "selector"

    @abstractmethod
    def select(self, series: Sequence[np.ndarray], times: Sequence[np.ndarray],
               distances: np.ndarray, dtw: DTW) -> Selection:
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


class ScenePerception(Stage):
    """Perceives the objects on the table for the online phase."""

    slot = "scene"

    @abstractmethod
    def perceive(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        """Return the perceived objects."""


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
    "source": Source, "dtw": DTW, "compute": Compute, "selector": Selector, "gmm": GMM,
    "segmenter": Segmenter, "scene": ScenePerception, "executor": Executor,
}
