"""The predicted checks in words, for the operator console: each check's value, a failure's sentence, the table.

A failed check says what went wrong in the terms of the scene: ``no_collision`` names which link
(or held box) of which arm touched which obstacle, and when on the preview's timeline, from the
executor's ``details["collisions"]`` (``lfd_pybullet.obstacles.ContactWatch``). The page also says
what Execute drives: one of lfd's simulations, or a robot.
"""

from __future__ import annotations

import html
import re
from typing import Any

from lfd.online.step_limits import CHECK as STEP_CHECK
from lfd.online.step_limits import step_words
from lfd.types import ExecutionReport

__all__ = ["SIMULATED_EXECUTORS", "check_value", "checks_table", "executor_words", "failure_words"]

# The built-in executors that move nothing real; any other executor is taken for a robot.
SIMULATED_EXECUTORS = {
    "pybullet": "the pybullet simulation",
    "dryrun": "a dry run (a kinematic prediction)",
}

FAILED_ROW_STYLE = "color:#b71c1c;background:#fdecea;font-weight:600"

_PLACED = re.compile(r"^(?P<box>.+?)_(on|next_to|in)_(?P<base>.+)$")


def _contact_words(arm: str, contacts: Any) -> str:
    """``left arm's wrist_3_link touched obstacle post_1 at t = 9.5 s``, from one arm's recorded contacts."""
    if not isinstance(contacts, list) or not contacts or not isinstance(contacts[0], dict):
        return f"{arm} touched an obstacle"  # a count or another executor's form: which arm is all it says
    first, last = contacts[0], contacts[-1]
    if first.get("with") == "tool":  # executor=dryrun: the tool, holding nothing
        what = f"{arm} arm's tool"
    elif first.get("with", "arm") != "arm":
        what = f"{arm} arm's held box {first['with']}"
    elif first.get("link_name"):
        what = f"{arm} arm's {first['link_name']}"
    else:
        what = f"{arm} arm (link {first.get('link', '?')})"
    said = f"{what} touched obstacle {first.get('obstacle', '?')} at t = {float(first.get('t', 0.0)):.1f} s"
    if len(contacts) > 1:
        said += f" ({len(contacts)} contacts recorded, the last at t = {float(last.get('t', 0.0)):.1f} s)"
    return said


def _collision_words(details: dict[str, Any]) -> str:
    if details.get("infeasible"):
        return str(details["infeasible"])
    collisions = details.get("collisions") or {}
    if collisions:
        return "; ".join(_contact_words(str(arm), contacts) for arm, contacts in collisions.items())
    gaps = {arm: gap for arm, gap in (details.get("obstacle_clearance_m") or {}).items() if gap <= 0.0}
    if gaps:  # dryrun: geometry only, the tool and the held box against the obstacles
        return "; ".join(
            f"{arm} arm's tool or held box reaches {-1000 * gap:.1f} mm into an obstacle" for arm, gap in gaps.items()
        )
    return "no contact"


def check_value(name: str, details: dict[str, Any]) -> str:
    """The measurement behind a success check, in words (``place error 4.1 mm``), or ``""``."""

    def mm(key: str) -> str:
        value = details.get(key)
        return f"{1000 * float(value):.1f} mm" if isinstance(value, (int, float)) else ""

    if name.endswith("_in_place"):
        return f"moved {mm(name[: -len('_in_place')] + '_shift_m')}"
    placed = _PLACED.match(name)
    if placed and f"{placed['box']}_place_error_m" in details:
        return f"place error {mm(placed['box'] + '_place_error_m')}"
    if name.endswith("_retreated"):
        return f"clearance {mm(name[: -len('_retreated')] + '_clearance_m')}"
    if name == "nothing_dropped":
        lost, fallen = details.get("lost") or [], details.get("fallen") or []
        return f"lost {', '.join(lost) or 'none'}, fallen {', '.join(fallen) or 'none'}"
    if name == "no_collision":
        return _collision_words(details)
    if name == STEP_CHECK:
        return step_words(details)
    return ""


def failure_words(report: ExecutionReport) -> str:
    """Every failed check with its value: ``no_collision: left arm's wrist_3_link touched ...``; ``""`` when none."""
    said = []
    for name in report.failed:
        value = check_value(name, report.details)
        said.append(f"{name}: {value}" if value else name)
    return "; ".join(said)


def checks_table(report: ExecutionReport) -> str:
    """The predicted checks as an HTML table (names and values escaped): each failed check a red row."""
    rows = []
    for name, ok in report.checks.items():
        cells = "".join(
            f"<td>{html.escape(cell)}</td>"
            for cell in ("pass" if ok else "FAIL", name, check_value(name, report.details))
        )
        style = "" if ok else f' style="{FAILED_ROW_STYLE}"'
        rows.append(f'<tr data-check="{html.escape(name)}" data-ok="{str(bool(ok)).lower()}"{style}>{cells}</tr>')
    return (
        "<h4>Predicted checks</h4>"
        '<table style="width:100%;border-collapse:collapse">'
        f"<tr><th></th><th>check</th><th>value</th></tr>{''.join(rows)}</table>"
    )


def executor_words(executor: str | None) -> str:
    """What Execute drives (markdown): one of lfd's simulations (``executor=pybullet``, ``dryrun``) or a robot."""
    if executor is None:
        return "Execute drives this run's executor; the page was not told which: **treat it as a real robot**."
    if executor in SIMULATED_EXECUTORS:
        return f"Execute drives **{SIMULATED_EXECUTORS[executor]}** (executor={executor}): no robot moves."
    return f"Execute drives **a robot** (executor={executor}): not one of lfd's simulations; it moves for real."
