"""``summary.json``'s ``online``, typed: :class:`OnlineSummary`, its task part and its arms' parts.

The online phase fills it as it goes (:mod:`lfd.app.online`), the report printed at the end of a run
reads it as attributes (:meth:`lfd.app.summary.RunSummary.report`), and :meth:`Part.to_json` writes it.
Every field is a key of ``online`` (the fields of a part marked ``flat``, such as :class:`MatchedTask`,
are keys of ``online`` itself); a field left ``None`` is left out of the file, as the parts of the phase
that did not run are.

Adding a key
------------
Declare a field, with its type and a ``None`` default, in the part where the key belongs; then set it
where the phase knows it. An arm's avoidance keys are read by name from the executor's
``details["avoidance"][<arm>]`` (:meth:`ArmAvoidance.from_details`), so there the field is the whole
change: ``planner: str | None = None`` writes ``online.avoidance.<arm>.planner``. A key of the match
(``online.match_why``) is a field of :class:`MatchedTask` and a keyword in :meth:`MatchedTask.of`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from lfd.types import Matched

__all__ = ["Part", "MatchedTask", "Unmatched", "ArmAvoidance", "OnlineSummary"]


class Part:
    """A typed part of ``summary.json``: its fields are its keys, ``None`` ones left out."""

    def to_json(self) -> dict[str, Any]:
        """The part as JSON data: its fields in declaration order, a flat part's keys merged in."""
        out: dict[str, Any] = {}
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is None:
                continue
            if f.metadata.get("flat"):
                out.update(value.to_json())
            else:
                out[f.name] = _json(value)
        return out


def _json(value: Any) -> Any:
    if isinstance(value, Part):
        return value.to_json()
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items()}
    return value


@dataclass
class MatchedTask(Part):
    """``online.{task, version, score, assignment, match_why}``: the stored task that matched the scene."""

    task: str
    version: int
    score: float
    assignment: dict[str, str]
    match_why: str | None = None  # what matching compared (sizes, relations, the rigid move, the reach)

    @classmethod
    def of(cls, matched: Matched) -> MatchedTask:
        why = matched.why or None
        return cls(matched.task.name, matched.task.version, float(matched.score), dict(matched.assignment), why)


@dataclass
class Unmatched(Part):
    """``online.match_why`` of a scene that no task matched, or that matching refused (exit status 3)."""

    match_why: str


@dataclass
class ArmAvoidance(Part):
    """``online.avoidance.<arm>``: how the executor bent one arm's path around the obstacles."""

    feasible: bool | None = None
    why: str | None = None
    min_clearance_m: float | None = None
    max_deviation_m: float | None = None
    iterations: int | None = None
    planner: str | None = None  # what kept it clear: band, or ompl (executor.planner; issue 23)
    planning_s: float | None = None  # the time OMPL took for this arm
    max_tilt_deg: float | None = None  # the held box's largest tilt from how it was grasped

    @classmethod
    def from_details(cls, details: Mapping[str, Any]) -> ArmAvoidance:
        """The declared keys of one arm's ``details["avoidance"][arm]`` (the paths stay in the run log)."""
        return cls(**{f.name: details[f.name] for f in fields(cls) if f.name in details})


@dataclass
class OnlineSummary(Part):
    """``online``: what the online phase perceived, matched, previewed, decided and executed.

    Attributes
    ----------
    matched : MatchedTask
        ``task``, ``version``, ``score``, ``assignment`` (keys of ``online`` itself).
    obstacles : list of str, optional
        The names of ``scene.obstacles``, when there are any.
    perceived, perception : optional
        What perception saw, and its errors when the scene knows the truth (:mod:`lfd.app.perceived`).
    predicted_success, predicted_checks : optional
        The preview's verdict and checks.
    avoidance : dict of str to ArmAvoidance, optional
        Per arm, when the executor bent a path around obstacles.
    animation : str, optional
        The preview's video (``preview.gif``), once it is there.
    seconds_to_question, decision, decision_by, seconds_to_decision, seconds_asking, decided_at, refused : optional
        The green light: when it was asked, what was decided, by whom, after how long, and why lfd refused.
    success, checks, details : optional
        The execution's verdict, checks and the executor's details (``success`` is false without an execution).
    """

    matched: MatchedTask = field(metadata={"flat": True})
    obstacles: list[str] | None = None
    perceived: list[dict[str, Any]] | None = None
    perception: dict[str, dict[str, Any]] | None = None
    predicted_success: bool | None = None
    predicted_checks: dict[str, bool] | None = None
    avoidance: dict[str, ArmAvoidance] | None = None
    animation: str | None = None
    seconds_to_question: float | None = None
    decision: str | None = None
    decision_by: str | None = None
    seconds_to_decision: float | None = None
    seconds_asking: float | None = None
    decided_at: str | None = None
    refused: str | None = None
    success: bool | None = None
    checks: dict[str, bool] | None = None
    details: dict[str, Any] | None = None
