"""What the built-in executors share: the reproduction's eight options and the prelude that builds it.

:class:`ReproducingExecutor` declares the constraints of ``adapt``, ``pin_action_points``,
``hold_fraction``, ``size_tolerance_m``, ``clearance_m``, ``fps``, ``avoid`` and
``max_deviation_m`` once (an executor adds its own to them), and :meth:`~ReproducingExecutor.reproduce_on`
is the prelude of every run: the scene's obstacles refused where they overlap a task object,
the objects matched to the task's labels, and the learned task reproduced on them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

from lfd.online.matching import assign
from lfd.online.obstacles import check_obstacles
from lfd.online.reproduction import reproduce
from lfd.params import Interval
from lfd.stages import Executor
from lfd.types import ObjectObservation, Reproduction, Task

__all__ = ["ReproducingExecutor"]


class ReproducingExecutor(Executor):
    """An executor that plays :func:`lfd.online.reproduction.reproduce`'s reproduction (see module docstring)."""

    adapt: bool
    pin_action_points: bool
    hold_fraction: float
    size_tolerance_m: float

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "adapt": [bool],
        "pin_action_points": [bool],
        "hold_fraction": [Interval(float, 0.0, 0.5)],
        "size_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "clearance_m": [Interval(float, 0.0, None)],
        "fps": [Interval(float, 0.0, None, closed="neither")],
        "avoid": [bool],
        "max_deviation_m": [Interval(float, 0.0, None, closed="neither")],
    }

    def reproduce_on(
        self, task: Task, objects: Sequence[ObjectObservation], obstacles: Sequence[ObjectObservation] = ()
    ) -> tuple[dict[str, ObjectObservation], Reproduction]:
        """The objects matched to the task's labels, and the task reproduced on them (after refusing ``obstacles``
        that overlap one of them, :func:`lfd.online.obstacles.check_obstacles`)."""
        assignment = assign(task, list(objects), self.size_tolerance_m)
        check_obstacles(obstacles, assignment)
        rep = reproduce(
            task, assignment, adapt=self.adapt, hold_fraction=self.hold_fraction, pin=self.pin_action_points
        )
        return assignment, rep
