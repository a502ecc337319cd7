"""``summary.json``: one :class:`RunSummary` per run, filled by the flow and the timing observer.

Public keys (scripts and checks rely on them; keep them stable):
``arms.<arm>.{similarity, reference, partner, n_components, log_likelihood,
rmse_position_m, rmse_orientation_deg, final_point_error_m, n_components_scores}`` and ``online.{task, score, decision,
success, ...}`` (typed: :class:`lfd.app.online_summary.OnlineSummary`, whose docstring says how to add a key).
Parts of the flow that did not run leave their key out. The file is strict JSON: a NaN or an infinity is written
as ``null`` (:mod:`lfd.io.jsonable`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfd._version import __version__
from lfd.app.online_summary import OnlineSummary, Part, Unmatched
from lfd.hookspecs import hookimpl
from lfd.io.jsonable import dumps, jsonable
from lfd.learning.ends import final_point_error
from lfd.learning.poses import max_steps
from lfd.types import ArmResult, Recording, Task

__all__ = ["RunSummary", "StepTimer", "arm_summary", "recordings_summary", "task_summary"]


@dataclass
class RunSummary:
    """What a run did, as ``summary.json`` says it.

    Attributes
    ----------
    stage : str
    paths : dict
        ``recordings``, ``library``, ``run_dir`` (absolute).
    seconds : dict of str to float
        Wall time of each step of the flow (per-arm steps under ``arms.<arm>.seconds``).
    acquire, arms, recordings, task, figures, online, library, correct, export : optional parts
        Filled by the steps that ran.
    repairs : dict of str to int
        What lfd repaired in the data, by kind (``quaternion_sign_flips``, ``quaternions_renormalised``, ...,
        see :func:`lfd.checks.repaired`); empty when nothing was.
    warnings : list of str
        Every warning lfd logged during the run (a skipped observer, a run log that could not be finished).
    error : str, optional
        The user-facing error that ended the run.
    exit_status : int
    """

    stage: str
    paths: dict[str, str]
    seconds: dict[str, float] = field(default_factory=dict)
    acquire: dict[str, Any] | None = None
    arms: dict[str, dict[str, Any]] | None = None
    recordings: list[dict[str, Any]] | None = None
    task: dict[str, Any] | None = None
    figures: list[str] | None = None
    online: OnlineSummary | Unmatched | None = None
    library: dict[str, Any] | None = None
    correct: dict[str, Any] | None = None
    export: dict[str, Any] | None = None
    quality: dict[str, Any] | None = None
    repairs: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    error: str | None = None
    exit_status: int = 0
    lfd_version: str = __version__
    arm_seconds: dict[str, dict[str, float]] = field(default_factory=dict)  # -> arms.<arm>.seconds

    def to_json(self) -> dict[str, Any]:
        """The ``summary.json`` object: every part that was filled, in a stable order."""
        order = (
            "lfd_version",
            "stage",
            "seconds",
            "paths",
            "acquire",
            "arms",
            "recordings",
            "quality",
            "task",
            "figures",
            "online",
            "library",
            "correct",
            "export",
            "repairs",
            "warnings",
            "error",
            "exit_status",
        )
        parts = {key: getattr(self, key) for key in order if getattr(self, key) is not None}
        out = {key: jsonable(part.to_json() if isinstance(part, Part) else part) for key, part in parts.items()}
        if not out.get("warnings"):
            out.pop("warnings", None)
        for arm, entry in out.get("arms", {}).items():
            entry["seconds"] = dict(self.arm_seconds.get(arm, {}))
        return out

    def write(self, path: Path) -> None:
        """Write ``summary.json``: strict JSON (:mod:`lfd.io.jsonable`: NaN and infinities as null, other values
        that are not JSON data as their ``repr``)."""
        path.write_text(dumps(self.to_json(), indent=2))

    def report(self) -> str:
        """The short report printed at the end of a run."""
        lines = [f"lfd {self.lfd_version}: stage={self.stage} finished (exit status {self.exit_status})"]
        if self.acquire:
            lines.append(
                f"  acquired {self.acquire['new_recordings']} recordings "
                f"({self.acquire['total_recordings']} in the store)"
            )
        for arm, a in (self.arms or {}).items():
            lines.append(
                f"  {arm}: reference #{a['reference']}, partner #{a['partner']}, K={a['n_components']}, "
                f"RMSE {a['rmse_position_m'] * 1000:.1f} mm / {a['rmse_orientation_deg']:.2f} deg"
            )
        for name, arms in (self.quality or {}).items():
            for q in arms.values():
                if str(q.get("suggestion", "")).startswith("show"):
                    lines.append(f"  quality: {name}: {q['suggestion']}")
                lines.extend(f"  quality: {line}" for line in q.get("show_again", []))  # one per flag
        if self.task and self.task.get("version"):
            lines.append(
                f"  task {self.task['name']!r} stored as version {self.task['version']}: "
                + "; ".join(self.task["actions"])
            )
        elif self.task:
            lines.append(f"  task not stored: {self.task['why']}")
        if isinstance(self.online, OnlineSummary):
            o = self.online
            checks = o.checks if o.checks is not None else (o.predicted_checks or {})
            failed = [k for k, v in checks.items() if not v]
            lines.append(
                f"  online: matched {o.matched.task!r} (score {o.matched.score:.3f}), decision {o.decision}, "
                f"success {o.success}" + (f" (failed: {', '.join(failed)})" if failed else "")
            )
        if self.correct:
            c = self.correct
            lines.append(
                f"  corrected the {c['action']['kind']} of the {c['arm']} arm of {c['task']!r} v{c['of_version']}: "
                f"stored as version {c['version']}"
            )
        if self.repairs:
            lines.append("  repaired: " + ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in self.repairs.items()))
        p = self.paths
        lines += [
            f"  recordings store: {p.get('recordings', '?')}",
            f"  task library:     {p.get('library', '?')}",
            f"  run directory:    {p.get('run_dir', '?')}",
        ]
        return "\n".join(lines)


def arm_summary(result: ArmResult) -> dict[str, Any]:
    """The ``summary.json`` entry of one arm (its ``seconds`` are added by :class:`StepTimer`)."""
    sel = result.selection
    step_m, turn_deg = max_steps(result.trajectory.pose)  # the learned trajectory's largest step between samples
    return {
        "similarity": sel.similarity.tolist(),
        "reference": int(result.recording_of(sel.reference)),
        "partner": int(result.recording_of(sel.partners[0])),
        "selected": [int(result.recording_of(i)) for i in sel.selected],
        "n_components": int(result.model.n_components),
        "log_likelihood": float(result.log_likelihood),
        "rmse_position_m": float(result.rmse_position_m),
        "rmse_orientation_deg": float(result.rmse_orientation_deg),
        "final_point_error_m": final_point_error(result.trajectory, sel),
        "max_step_m": step_m,
        "max_angular_step_deg": turn_deg,
        "n_components_scores": {str(k): float(v) for k, v in result.n_components_scores.items()},
        "n_recordings": len(result.recording_ids),
    }


def recordings_summary(recordings: list[Recording]) -> list[dict[str, Any]]:
    return [{"name": r.name, "teacher": r.teacher, "mistake": r.meta.get("mistake")} for r in recordings]


def task_summary(task: Task) -> dict[str, Any]:
    return {
        "name": task.name,
        "version": task.version,
        "actions": [f"{a.kind} {a.arm} {a.object_id}" for a in task.actions],
    }


class StepTimer:
    """An observer that writes each step's wall time into the summary.

    Steps of one arm go to ``arms.<arm>.seconds.<step>``, the others to ``seconds.<step>``.
    """

    def __init__(self, summary: RunSummary) -> None:
        self._clock = time.perf_counter
        self._summary = summary
        self._started: dict[tuple[str, str | None], float] = {}

    @hookimpl
    def lfd_step_start(self, step: str, inputs: dict[str, Any]) -> None:
        self._started[(step, inputs.get("arm"))] = self._clock()

    @hookimpl
    def lfd_step_end(self, step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        self._record(step, inputs.get("arm"))

    @hookimpl
    def lfd_step_error(self, step: str, inputs: dict[str, Any], error: BaseException) -> None:
        self._record(step, inputs.get("arm"))

    def _record(self, step: str, arm: str | None) -> None:
        seconds = round(self._clock() - self._started.pop((step, arm), self._clock()), 4)
        if arm is None:
            self._summary.seconds[step] = seconds
        else:
            self._summary.arm_seconds.setdefault(arm, {})[step] = seconds
