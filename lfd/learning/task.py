"""High-level learning's last step: the :class:`~lfd.types.Task` from the segmentation and the arms' models."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from lfd._version import __version__, deprecated
from lfd.types import ArmModel, ArmResult, Recording, Segmentation, Task

__all__ = ["why_no_task", "assemble_task"]


def why_no_task(recordings: Sequence[Recording]) -> str | None:
    """Why no task can be segmented from ``recordings`` (None when one can): objects and gripper events are needed."""
    if not all(r.objects for r in recordings):
        return "the recordings carry no perceived objects, so no task can be segmented or stored"
    if not any(s.has_gripper_events for r in recordings for s in r.arms.values()):
        return "the recordings carry no gripper events, so no actions can be segmented"
    return None


def assemble_task(
    name: str,
    segmentation: Segmentation,
    arms: Mapping[str, ArmResult | ArmModel],
    provenance: Mapping[str, Any] | None = None,
) -> Task:
    """A :class:`Task` from the segmenter's output and the per-arm learning results.

    Parameters
    ----------
    name : str
    segmentation : Segmentation
        Its labelled objects, actions, labels and action points become the task's.
    arms : mapping of arm to ArmResult or ArmModel
    provenance : mapping, optional
        JSON data (recordings, selection, config); lfd's version is added.
    """
    prov = dict(provenance or {})
    prov.setdefault("lfd_version", __version__)
    prov.setdefault("arm_order", list(segmentation.arm_order))
    models = {arm: r if isinstance(r, ArmModel) else ArmModel(r.model, r.trajectory) for arm, r in arms.items()}
    return Task(
        name=name,
        objects=segmentation.objects,
        arms=models,
        actions=segmentation.actions,
        provenance=prov,
        labels=dict(segmentation.labels),
        action_points=dict(segmentation.action_points),
    )


def __getattr__(name: str) -> Any:
    if name == "task_from_segmentation":  # lfd 0.1's name (lfd.library.task_from_segmentation)
        deprecated("lfd.learning.task.task_from_segmentation", "lfd.learning.task.assemble_task")
        return assemble_task
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
