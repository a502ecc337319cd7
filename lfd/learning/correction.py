"""Corrective demonstrations, part 1: which stretch of a stored task a correction replaces (beyond the paper).

After a rejected preview the teacher shows again only the part that was wrong:
one action of one arm (``stage=correct correct.arm=left correct.action=carry``).
This module names that action, the stretch of the arm's learned trajectory it
covers (its *window*), and cuts the matching part out of the correction
recording. :mod:`lfd.learning.correction_fit` aligns, refits and blends it.

The window of an action, as samples ``[lo, hi]`` (both included) of the arm's
learned trajectory:

- a motion (``approach``, ``carry``, ``retreat``) spans its own samples and the
  action points that bound it: a carry runs from the grasp point to the release
  point, so both stay where they are;
- an instant (``grasp``, ``release``) spans from the middle of the motion before
  it to the middle of the motion after it, with its gripper event inside.

A correction recording is either the part itself (a carry alone, say), or a
whole demonstration of the arm; the latter is recognised by its gripper events
(as many closes as the arm's grasps in the task) and cut at them in the same
way. A grasp or a release correction must hold its gripper event.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfd.errors import DataError
from lfd.types import Action, ArmStream, Task

__all__ = ["MOTIONS", "INSTANTS", "KINDS", "Part", "action_list", "find_action", "window", "cut_part"]

MOTIONS = ("approach", "carry", "retreat")
INSTANTS = ("grasp", "release")
KINDS = ("approach", "grasp", "carry", "release", "retreat")


@dataclass(frozen=True)
class Part:
    """The stretch of an arm's learned trajectory that a correction replaces.

    Attributes
    ----------
    index : int
        The action's index in ``task.actions``.
    action : Action
    lo, hi : int
        First and last sample of the window (both included).
    event : int or None
        The sample of the window's gripper event (grasp / release corrections), else None.
    """

    index: int
    action: Action
    lo: int
    hi: int
    event: int | None = None

    @property
    def label(self) -> str:
        """``"carry of the left arm (action 2)"``."""
        return f"{self.action.kind} of the {self.action.arm} arm (action {self.index})"


def action_list(task: Task) -> str:
    """The task's actions, one per line with their index, for error messages."""
    return "\n".join(
        f"  {i}: {a.kind} {a.arm} {a.object_id} (samples {a.start}-{a.stop - 1})" for i, a in enumerate(task.actions)
    )


def find_action(task: Task, arm: str, action: str | int) -> tuple[int, Action]:
    """The action that ``correct.action`` names: a kind (the arm's first of that kind) or an index of ``task.actions``.

    Raises
    ------
    DataError
        The arm is not in the task, or the action does not exist, or is another arm's; the message lists the actions.
    """
    where = f"task {task.name!r} v{task.version}"
    if arm not in task.arms:
        raise DataError(
            f"Cannot correct arm {arm!r}: {where} has the arms {sorted(task.arms)}. "
            f"Set correct.arm to one of them. Its actions:\n{action_list(task)}"
        )
    text = str(action).strip()
    if text.lstrip("-").isdigit():
        index = int(text)
        if not 0 <= index < len(task.actions):
            raise DataError(
                f"Cannot correct action {index}: {where} has actions 0-{len(task.actions) - 1}. "
                f"Set correct.action to an index or a kind from this list:\n{action_list(task)}"
            )
        if task.actions[index].arm != arm:
            raise DataError(
                f"Cannot correct action {index} of the {arm} arm: it is the {task.actions[index].kind} of the "
                f"{task.actions[index].arm} arm in {where}. Set correct.arm={task.actions[index].arm}, or pick "
                f"one of the {arm} arm's actions:\n{action_list(task)}"
            )
        return index, task.actions[index]
    matches = [i for i, a in enumerate(task.actions) if a.arm == arm and a.kind == text]
    if not matches:
        raise DataError(
            f"Cannot correct {text!r} of the {arm} arm: {where} has no such action (expected one of the kinds "
            f"{list(KINDS)} that the arm performs, or an action index). Its actions:\n{action_list(task)}"
        )
    return matches[0], task.actions[matches[0]]


def window(task: Task, arm: str, action: str | int) -> Part:
    """The window of the named action on the arm's learned trajectory (see the module docstring)."""
    index, act = find_action(task, arm, action)
    own = [(i, a) for i, a in enumerate(task.actions) if a.arm == arm]
    at = [i for i, _ in own].index(index)
    last = len(task.arms[arm].trajectory.t) - 1
    if act.kind in INSTANTS:
        before = own[at - 1][1] if at > 0 else None
        after = own[at + 1][1] if at + 1 < len(own) else None
        lo = (before.start + act.start) // 2 if before is not None else 0
        hi = (act.start + after.stop) // 2 if after is not None else last
        return Part(index, act, lo, min(max(hi, act.start + 1), last), act.start)
    # a motion: from its first sample (the point before it, if any, is its start) to the point after it
    lo = max(act.start - 1, 0) if at > 0 and own[at - 1][1].kind in INSTANTS else act.start
    hi = min(act.stop, last)
    return Part(index, act, lo, hi, None)


def _events(gripper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices where the gripper closes and where it opens, (k,) each."""
    g = np.asarray(gripper, bool)
    change = np.flatnonzero(g[1:] != g[:-1]) + 1
    return change[g[change]], change[~g[change]]


def cut_part(stream: ArmStream, task: Task, part: Part, name: str = "the correction") -> tuple[ArmStream, int | None]:
    """The stretch of a correction recording that replaces ``part``, and the index of its gripper event in it.

    A whole demonstration of the arm (as many closes as the arm's grasps) is cut at its gripper
    events; any other recording is taken whole, as the part itself.

    Raises
    ------
    DataError
        A grasp or release correction without the gripper event it needs, or a part of fewer than 4 samples.
    """
    arm, kind = part.action.arm, part.action.kind
    closes, opens = _events(stream.gripper)
    own = [a for a in task.actions if a.arm == arm]
    grasps = [a for a in own if a.kind == "grasp"]
    n = len(stream.t)
    lo, hi, event = 0, n - 1, None
    if len(grasps) and len(closes) == len(grasps) and len(opens) >= len(grasps):
        k = sum(1 for a in own[: own.index(part.action)] if a.kind == "grasp")  # grasps before this action
        prev_open = int(opens[k - 1]) if k > 0 else 0
        if kind == "approach":
            lo, hi = prev_open, int(closes[k])
        elif kind == "grasp":
            c = int(closes[k])
            lo, hi, event = (prev_open + c) // 2, (c + int(opens[k])) // 2, c
        elif kind == "carry":
            c, o = int(closes[k - 1]), int(opens[k - 1])
            lo, hi = c, o
        elif kind == "release":
            c, o = int(closes[k - 1]), int(opens[k - 1])
            nxt = int(closes[k]) if k < len(closes) else n - 1
            lo, hi, event = (c + o) // 2, (o + nxt) // 2, o
        else:  # retreat
            lo, hi = int(opens[-1]), n - 1
    elif kind in INSTANTS:
        wanted = closes if kind == "grasp" else opens
        if len(wanted) == 0:
            raise DataError(
                f"The {kind} correction {name} holds no gripper event: expected the gripper to "
                f"{'close' if kind == 'grasp' else 'open'} once in it (a {kind} is where that happens), received "
                f"a gripper that is {_gripper_state(stream.gripper)}. "
                f"Record the {kind} with the gripper switching, or correct the neighbouring motion instead "
                f"(correct.action={'approach' if kind == 'grasp' else 'carry'})."
            )
        event = int(wanted[0])
    if event is not None and not 0 < event - lo < hi - lo:
        raise DataError(
            f"The {kind} correction {name} switches its gripper at its first or last sample: expected the "
            f"{kind} inside the recording, with motion before and after it. "
            f"Record a little before and after the {kind}."
        )
    if hi - lo + 1 < 4:
        raise DataError(
            f"The correction {name} leaves {hi - lo + 1} samples for the {kind} of the {arm} arm: expected at least 4. "
            "Record the part again, longer, or at a higher rate."
        )
    cut = ArmStream(
        t=stream.t[lo : hi + 1] - stream.t[lo],
        pose=stream.pose[lo : hi + 1],
        gripper=stream.gripper[lo : hi + 1],
        joints=None if stream.joints is None else stream.joints[lo : hi + 1],
    )
    return cut, None if event is None else event - lo


def _gripper_state(gripper: np.ndarray) -> str:
    g = np.asarray(gripper, bool)
    return "always closed" if g.all() else "never closed" if not g.any() else "switching the other way only"
