"""The Python way in, for notebooks: from a folder of demonstrations to a learned task in a few lines.

::

    import lfd

    result = lfd.learn("demos/", dtw="numba", selector={"k": "all"})
    result.trajectory.pose           # (n, 7) the learned trajectory (one arm; else result["left"].trajectory)
    result.reproduce(start=pose)     # (n, 7) from a given start pose (x, y, z, qx, qy, qz, qw)
    result.figures("figures/")       # the paper's figures, as files
    lfd.reproduce(task, scene)       # a stored task on the objects of a scene, per arm

:func:`learn` composes the same config as ``python -m lfd stage=learn`` (Hydra's compose API on lfd's
config, the options as its overrides: :mod:`lfd._options`), checks it as the command line does, reads
the demonstrations with the configured source and learns every arm with the same stages
(:func:`lfd.learning.arms.learn_arms`). Nothing is written: no run directory, recordings store or library.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from lfd.errors import DataError, LfdError, ParameterError
from lfd.types import ArmResult, LearnedTrajectory, MixtureModel, ObjectObservation, Recording, Reproduction, Selection
from lfd.types import Task as TaskType

if TYPE_CHECKING:
    from lfd.stages import Segmenter

__all__ = ["learn", "reproduce", "LearnResult"]


def learn(path: str | os.PathLike[str] | None = None, **options: Any) -> LearnResult:
    """Learn every arm of the demonstrations in ``path`` with the stages and options of the CLI.

    Parameters
    ----------
    path : str or path-like, optional
        A file or folder of demonstrations: MCAP files (lfd recordings, ROS 2 bags) are read by
        ``source=mcap``, anything else (npy, csv, mat) by ``source=files``, as ``source.path``.
        None: the configured source reads (``source={"name": "synthetic"}``, or a live one records).
    **options
        The command line's options as keywords: ``dtw="numba"`` (a group's option),
        ``selector={"k": "all"}`` (its keys), ``gmm={"name": "sklearn", "n_components": 6}``,
        ``seed=3``, ``n_points=200``, ``source={"format": "csv"}``.

    Returns
    -------
    LearnResult
        ``.arms``, ``.selection``, ``.model``, ``.trajectory``, ``.reproduce()``, ``.figures()``,
        ``.task``; ``result[arm]`` is one arm's :class:`~lfd.types.ArmResult`.
    """
    from lfd import _options
    from lfd.app.config import stage_params
    from lfd.app.config_checks import check_options as check_config
    from lfd.checks import require_recordings
    from lfd.learning.arms import LearningStages, learn_arms
    from lfd.plugins import create

    owner = "lfd.learn(" + ", ".join(
        [repr(str(path))] * (path is not None) + [f"{k}={v!r}" for k, v in options.items()]
    )
    if "stage" in options:
        raise ParameterError(
            f"{owner}): lfd.learn runs stage=learn: expected no stage option, received stage={options['stage']!r}. "
            "Drop it (python -m lfd stage=... runs the other stages)."
        )
    overrides = ["stage=learn", *_source_overrides(path, options), *_options.overrides_of(options)]
    cfg = _options.compose(overrides, owner + ")")
    check_config(cfg, tty=False)

    def build(slot: str) -> Any:
        name, params = stage_params(cfg.get(slot), slot)
        return create(slot, name, **params)

    source = build("source")
    recordings = source.load(seed=int(cfg.seed))
    require_recordings(recordings, f"{owner}) with source={cfg.source.name}")
    stages = LearningStages(build("dtw"), build("compute"), build("selector"), build("gmm"))
    results = learn_arms(recordings, stages, int(cfg.n_points))
    return LearnResult(results, list(recordings), cfg, stages)


def _source_overrides(path: str | os.PathLike[str] | None, options: dict[str, Any]) -> list[str]:
    """``source=files|mcap source.path=<path>`` for a path, as the CLI is told; none without one."""
    if path is None:
        return []
    from lfd import _checked_path, _has_mcap
    from lfd._options import render

    where = _checked_path(Path(path))
    chosen = options.get("source")
    if isinstance(chosen, dict):
        chosen = chosen.get("name")
    out = [] if chosen else ["source=" + ("mcap" if _has_mcap(where) else "files")]
    return [*out, f"source.path={render(str(where.absolute()))}"]


class LearnResult:
    """What :func:`learn` learned: per arm its selection, model and trajectory, and the way to reproduce it.

    With one arm, ``.selection``, ``.model`` and ``.trajectory`` are that arm's; with several,
    index by arm: ``result["left"].trajectory`` (:class:`~lfd.types.ArmResult`).
    """

    def __init__(self, results: dict[str, ArmResult], recordings: list[Recording], config: Any, stages: Any):
        self.results = results
        self.recordings = recordings
        self.config = config  # the composed config (an OmegaConf DictConfig), as the CLI would run it
        self._stages = stages

    @property
    def arms(self) -> tuple[str, ...]:
        """The learned arms (``("left",)``, ``("left", "right")``)."""
        return tuple(self.results)

    def __getitem__(self, arm: str) -> ArmResult:
        return self.results[self._arm(arm)]

    def __repr__(self) -> str:
        parts = [
            f"{arm}: {len(r.selection.selected)} of {len(r.recording_ids)} selected" for arm, r in self.results.items()
        ]
        return f"LearnResult({len(self.recordings)} recordings; {'; '.join(parts)})"

    @property
    def selection(self) -> Selection:
        """The one arm's selection (reference, partners, aligned demonstrations)."""
        return self[self._arm(None, "selection")].selection

    @property
    def model(self) -> MixtureModel:
        """The one arm's fitted GMM (priors, means, covariances)."""
        return self[self._arm(None, "model")].model

    @property
    def trajectory(self) -> LearnedTrajectory:
        """The one arm's learned trajectory: ``t`` (n,), ``pose`` (n, 7), ``covariance`` (n, 7, 7)."""
        return self[self._arm(None, "trajectory")].trajectory

    def reproduce(self, start: Sequence[float] | np.ndarray | None = None, arm: str | None = None) -> np.ndarray:
        """The arm's trajectory as an (n, 7) array of x, y, z, qx, qy, qz, qw, from ``start`` if given.

        Parameters
        ----------
        start : array-like, shape (7,), optional
            The pose to start from (the robot's current pose). The path then bends as the
            demonstrations' spread says (:func:`lfd.learning.conditioning.condition_on_start`);
            where too few demonstrations allow it, the learned trajectory is returned with a
            warning that says why. None: the learned trajectory.
        arm : str, optional
            The arm; may be left out when the demonstrations have one.
        """
        result = self[self._arm(arm, "reproduce")]
        if start is None:
            return np.array(result.trajectory.pose, dtype=np.float64)
        try:
            from lfd.learning.conditioning import condition_on_start
        except ImportError:
            raise LfdError(
                "reproduce(start=...) conditions the trajectory on a start, which is not available in this lfd yet "
                "(lfd.learning.conditioning is missing): expected it importable, received an ImportError. Call "
                "reproduce() without start for the learned trajectory."
            ) from None
        conditioned = condition_on_start(result, None, np.asarray(start, dtype=np.float64))
        if conditioned.note:
            warnings.warn(f"lfd: {result.arm}: {conditioned.note}", UserWarning, stacklevel=2)
        return np.asarray(conditioned.pose, dtype=np.float64)

    @cached_property
    def task(self) -> TaskType:
        """The task assembled from the demonstrations (labelled objects, actions), not stored in a library."""
        from lfd.app.config import stage_params
        from lfd.app.flow import provenance
        from lfd.app.run import default_task_name
        from lfd.learning.task import assemble_task, why_no_task
        from lfd.plugins import create

        why = why_no_task(self.recordings)
        if why is not None:
            raise DataError(f"No task can be assembled from these demonstrations: {why}")
        name, params = stage_params(self.config.get("segmenter"), "segmenter")
        segmenter = cast("Segmenter", create("segmenter", name, **params))
        segmentation = segmenter.segment(self.recordings, self.results)
        cfg = self.config
        return assemble_task(
            default_task_name(cfg), segmentation, self.results, provenance(cfg, self.recordings, self.results)
        )

    def figures(self, directory: str | os.PathLike[str] | None = None, file_format: str = "png") -> list[Path]:
        """Write the paper's figures (demonstrations, alignment, GMM/GMR, quality) into ``directory``.

        ``directory`` None: a new temporary folder. Returns the files written.
        """
        from lfd.app.figures.learning import save_learning_figures
        from lfd.learning.quality import assess

        folder = Path(tempfile.mkdtemp(prefix="lfd-figures-") if directory is None else directory)
        folder.mkdir(parents=True, exist_ok=True)
        quality = assess(self.recordings, self.results, self._stages.dtw).report
        try:
            task: TaskType | None = self.task
        except DataError:  # no objects or gripper events: the learning figures without the gripper mapping
            task = None
        names = save_learning_figures(folder, self.recordings, self.results, task, quality, file_format)
        return [folder / name for name in names]

    def _arm(self, arm: str | None, what: str = "result[arm]") -> str:
        if arm is None and len(self.results) == 1:
            return next(iter(self.results))
        if arm in self.results:
            return arm
        received = "no arm" if arm is None else f"arm={arm!r}"
        fix = f"result[{self.arms[0]!r}].{what}" if what in ("selection", "model", "trajectory") else f"{what}(arm=...)"
        raise DataError(
            f"{what}: the demonstrations have the arms {list(self.arms)}: expected one of them, received {received}. "
            f"Say which, e.g. {fix}."
        )


def reproduce(
    task: TaskType | LearnResult,
    scene: Sequence[ObjectObservation],
    adapt: bool = True,
    start: Mapping[str, Sequence[float] | np.ndarray] | None = None,
) -> Reproduction:
    """The reproduction of ``task`` on the objects of ``scene``, as the executors build it (every arm).

    Parameters
    ----------
    task : Task or LearnResult
        A stored task (``lfd.TaskLibrary(path).get(name)``), or what :func:`learn` returned (its ``task``).
    scene : sequence of ObjectObservation
        The perceived objects (name, pose (7,), size (3,)); each task label finds its object by size.
    adapt : bool
        Follow the objects where they stand now (False: replay the learned trajectories).
    start : dict of str to array-like, shape (7,), optional
        Per arm the robot's current pose, where that arm's reproduction begins (as the online phase does).

    Returns
    -------
    Reproduction
        Per arm ``t`` (m,), ``pose`` (m, 7), ``gripper`` (m,) bool, the arms' order and the assignment.
    """
    from lfd.online.matching import assign
    from lfd.online.reproduction import reproduce as build

    if isinstance(task, LearnResult):
        task = task.task
    if not isinstance(task, TaskType):
        raise ParameterError(
            f"lfd.reproduce: expected a Task (lfd.TaskLibrary(path).get(name)) or what lfd.learn returned, received "
            f"{type(task).__name__}. Load the task from its library first."
        )
    objects = tuple(scene)
    if not objects or not all(isinstance(o, ObjectObservation) for o in objects):
        raise DataError(
            "lfd.reproduce: expected a scene of ObjectObservation (name, pose (7,), size (3,)), received "
            f"{[type(o).__name__ for o in objects] or 'no objects'}. Perceive the scene first, e.g. "
            "lfd.create('scene', 'files', path=...).perceive()."
        )
    begin = {arm: np.asarray(pose, dtype=np.float64) for arm, pose in (start or {}).items()}
    unknown = sorted(set(begin) - set(task.arms))
    if unknown:
        raise DataError(
            f"lfd.reproduce: start names the arms {unknown}, which task {task.name!r} does not have: expected some "
            f"of {sorted(task.arms)}. Give the start of the task's arms."
        )
    return build(task, assign(task, objects), adapt=adapt, start=begin or None)
