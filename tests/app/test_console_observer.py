"""The operator console as an observer of the online phase's steps (lfd.app.console.observer), without a browser."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pluggy
import pytest
from omegaconf import OmegaConf

from lfd import hookspecs
from lfd.app.commands.correct import RELEARN_HINT
from lfd.app.console.observer import ConsoleObserver
from lfd.app.run import Run
from lfd.app.summary import RunSummary
from lfd.steps import step
from lfd.types import Decided, ExecutionReport, Matched, ObjectObservation, Perceived, Played, Task


class Page:
    """What the observer asks of the served page, recorded."""

    def __init__(self) -> None:
        self.calls: list[tuple[Any, ...]] = []

    def show_match(self, task: Task, score: float, assignment: dict[str, str], scene: list) -> None:
        self.calls.append(("match", task.name, score, assignment, len(scene)))

    def show_obstacles(self, obstacles: tuple[ObjectObservation, ...]) -> None:
        self.calls.append(("obstacles", [o.name for o in obstacles]))

    def show_preview(self, task: Task, report: ExecutionReport, executor: str | None = None) -> None:
        self.calls.append(("preview", task.name, report.success, executor))

    def say(self, text: str) -> None:
        self.calls.append(("say", text))

    def close(self) -> None:
        self.calls.append(("close",))


def _run(tmp_path: Path) -> Run:
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    summary = RunSummary(stage="online", paths={})
    return Run(OmegaConf.create({}), tmp_path, pm.hook, summary, tmp_path / "rec", tmp_path / "lib", pm)


def _phase(run: Run, task: Task, scene: tuple, decided: Decided, executed: bool | None = True) -> None:
    """The online phase's steps, as the phase calls them (records made up, nothing simulated)."""
    box = ObjectObservation("shelf", scene[0].pose, scene[0].size)
    step(run.hook, "perceive", lambda seed: Perceived(scene, (box,)), seed=0)
    step(run.hook, "match", lambda scene: Matched(task, task.version, 0.25, {"A": "A"}, []), scene=scene)
    preview = ExecutionReport(success=False, checks={"no_collision": False, "gripper": True})
    step(run.hook, "preview", lambda task: Played(preview), task=task)
    step(run.hook, "confirm", lambda choice: decided, choice="console")
    if executed is not None:
        done = ExecutionReport(success=executed, checks={"no_collision": executed})
        step(run.hook, "execute", lambda task: Played(done), task=task)


def test_the_console_shows_each_step_while_it_observes_and_nothing_after(tmp_path, assembly, synth):
    run, page, scene = _run(tmp_path), Page(), tuple(synth.scene(seed=0))
    with ConsoleObserver(page, "pybullet") as console, run.observed_by(console):
        _phase(run, assembly, scene, Decided("accepted", "console", 1.5, "2026-12-22T00:00:00+00:00"))
    assert page.calls == [
        ("match", assembly.name, 0.25, {"A": "A"}, len(scene)),
        ("obstacles", ["shelf"]),
        ("preview", assembly.name, False, "pybullet"),
        ("say", "**Executing...**"),
        ("say", "**Executed**: the task succeeded."),
        ("close",),
    ]
    _phase(run, assembly, scene, Decided("accepted", "console"))  # unregistered: the page hears nothing more
    assert len(page.calls) == 6


def test_a_rejection_offers_the_two_ways_on_and_a_refusal_says_why(tmp_path, assembly, synth):
    run, scene = _run(tmp_path), tuple(synth.scene(seed=0))
    rejected, refused = Page(), Page()
    with ConsoleObserver(rejected, "dryrun") as console, run.observed_by(console):
        _phase(run, assembly, scene, Decided("rejected", "console"), executed=None)
    said = rejected.calls[-2][1]
    assert said.startswith("**Rejected**: nothing was executed.") and RELEARN_HINT in said
    assert "stage=correct task=assembly" in said  # the corrective demonstration of the failed part
    with ConsoleObserver(refused, "dryrun") as console, run.observed_by(console):
        _phase(run, assembly, scene, Decided("rejected", "auto-no-terminal", refused="no person"), executed=None)
    assert refused.calls[-2] == ("say", "**Not executed**: no person.")


def test_the_page_says_why_the_phase_stopped_and_is_closed_after_ctrl_c_too(tmp_path):
    page = Page()
    with pytest.raises(RuntimeError, match="no collision-free path"), ConsoleObserver(page, "pybullet"):
        raise RuntimeError("no collision-free path")
    assert page.calls == [("say", "**The run stopped**: no collision-free path"), ("close",)]
    quiet = Page()
    with pytest.raises(KeyboardInterrupt), ConsoleObserver(quiet, "pybullet"):
        raise KeyboardInterrupt
    assert quiet.calls == [("close",)]
