"""``confirm=console``: the operator console's page as an observer of the online phase's steps.

:class:`ConsoleObserver` holds the page that the online phase opens when it starts
(:func:`lfd.app.console.page.open_console`) and fills it from the steps' records, as the run log
fills its file (:mod:`lfd.app.runlog`):

- ``perceive``: the obstacles, kept for the match;
- ``match``: the task, its version, the score, which stored object went to which perceived one, the
  perceived boxes and the obstacles;
- ``preview``: the robot on the preview's timeline, the paths and the predicted checks; only now are
  Execute and Reject enabled;
- ``confirm``: what was decided (a refusal, a rejection with the two ways on, or the execution starting);
- ``execute``: whether the task succeeded.

The decision itself is the page's click (:meth:`~lfd.app.console.page.OperatorConsole.wait`, asked by
:func:`lfd.app.console.confirm.decide`). As a context manager, the observer says on the page why the
phase stopped when it raised, and closes the page.
"""

from __future__ import annotations

from collections.abc import Callable
from types import TracebackType
from typing import Any

from lfd.hookspecs import hookimpl
from lfd.types import ExecutionReport, Task

__all__ = ["ConsoleObserver"]


class ConsoleObserver:
    """The page of one online phase, fed by its steps.

    Parameters
    ----------
    page : OperatorConsole
        The served page (:class:`lfd.app.console.page.OperatorConsole`; anything with its ``show_match``,
        ``show_obstacles``, ``show_preview``, ``say`` and ``close``).
    executor : str
        The executor's name, for what Execute drives (a simulation or a robot).
    """

    def __init__(self, page: Any, executor: str) -> None:
        self.page = page
        self.executor = executor
        self._obstacles: tuple[Any, ...] = ()
        self._previewed: tuple[Task, ExecutionReport] | None = None

    def __enter__(self) -> ConsoleObserver:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        try:
            if isinstance(error, Exception):  # the page says why nothing is asked (no collision-free path, ...)
                self.page.say(f"**The run stopped**: {error}")
        finally:
            self.page.close()

    @hookimpl
    def lfd_step_end(self, step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        shown = _SHOWN.get(step)
        if shown is not None:
            shown(self, inputs, outputs)

    def _perceived(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        self._obstacles = tuple(outputs.get("obstacles") or ())

    def _matched(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        self.page.show_match(outputs["task"], outputs["score"], outputs["assignment"], list(inputs["scene"]))
        self.page.show_obstacles(self._obstacles)

    def _preview(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        self._previewed = (inputs["task"], outputs["report"])
        self.page.show_preview(inputs["task"], outputs["report"], executor=self.executor)

    def _decided(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        if outputs["refused"]:
            self.page.say(f"**Not executed**: {outputs['refused']}.")
        elif outputs["decision"] == "rejected":
            from lfd.app.commands.correct import RELEARN_HINT, correction_hint

            hint = ""
            if self._previewed is not None:
                task, report = self._previewed
                hint = correction_hint(task, list(report.failed), report.details)
            self.page.say(f"**Rejected**: nothing was executed.\n\n```\n{RELEARN_HINT}\n{hint}\n```")
        else:
            self.page.say("**Executing...**")

    def _executed(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        report: ExecutionReport = outputs["report"]
        verdict = "succeeded" if report.success else f"failed: {', '.join(report.failed)}"
        self.page.say(f"**Executed**: the task {verdict}.")


#: step -> what the page shows when it has ended
_SHOWN: dict[str, Callable[[ConsoleObserver, dict[str, Any], dict[str, Any]], None]] = {
    "perceive": ConsoleObserver._perceived,
    "match": ConsoleObserver._matched,
    "preview": ConsoleObserver._preview,
    "confirm": ConsoleObserver._decided,
    "execute": ConsoleObserver._executed,
}
