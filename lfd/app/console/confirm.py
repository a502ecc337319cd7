"""The human's green light (paper section 4): ``confirm=auto | ask | console | yes | no``, audited.

Every decision says how it was made (``decided_by``: ``console``, ``terminal``, ``auto-no-terminal``,
``preset-yes``, ``preset-no``), and after how many seconds of asking. Nothing decides for a person
to execute a preview that is predicted to fail: ``confirm=auto`` without a terminal rejects it, and
``confirm=yes`` does too unless ``confirm.allow_predicted_failure=true`` (``Decided.refused`` says
why; the run then exits with status 4). ``console`` waits for a click
on the operator console's Execute or Reject (:mod:`lfd.app.console.page`). A terminal prompt names
the preview's files; with ``confirm.timeout_s``, no answer in time is a rejection (nothing runs).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from enum import Enum
from typing import TYPE_CHECKING, Any

from lfd._version import deprecated
from lfd.errors import StageUnavailableError
from lfd.types import Decided, ExecutionReport

if TYPE_CHECKING:  # the page imports viser: only for the type
    from lfd.app.console.page import OperatorConsole

__all__ = [
    "CONFIRM_CHOICES",
    "ConfirmConfig",
    "ConfirmMode",
    "confirm_choice",
    "check_confirm_can_ask",
    "refusal",
    "decide",
    "confirm",
    "confirm_decision",
]


class ConfirmMode(str, Enum):
    """How the green light is given: ``auto`` asks on a terminal and accepts without one; ``ask`` insists;
    ``console`` waits for Execute or Reject on the operator console; ``yes`` and ``no`` decide in advance."""

    auto = "auto"
    ask = "ask"
    console = "console"
    yes = "yes"
    no = "no"


@dataclass
class ConfirmConfig:
    """``confirm=auto|ask|console|yes|no`` (a config group: ``conf/confirm/``); host to open_browser: the console's."""

    mode: ConfirmMode = ConfirmMode.auto
    timeout_s: float | None = None  # no answer within it: rejected (None: wait)
    host: str = "127.0.0.1"
    port: int = 0  # 0: a free port
    open_browser: Any = "auto"  # auto (when a display exists), true or false
    allow_predicted_failure: bool = False  # confirm=yes only: execute even when the preview predicts a failure


CONFIRM_CHOICES = tuple(mode.value for mode in ConfirmMode)


def confirm_choice(cfg: Any) -> str:
    """The configured choice: ``confirm.mode``, or lfd 0.1's ``executor.confirm`` when that is set (deprecated)."""
    old = cfg.executor.get("confirm") if hasattr(cfg.executor, "get") else None
    if old is not None:
        deprecated(f"executor.confirm={old}", f"the top-level confirm={old}")
        choice, key = str(old), "executor.confirm"
    else:
        mode = cfg.confirm.mode
        choice, key = str(mode.value if hasattr(mode, "value") else mode), "confirm"
    if choice not in CONFIRM_CHOICES:
        raise StageUnavailableError(
            f"Unknown {key}={choice!r}: expected one of {list(CONFIRM_CHOICES)}. "
            "Use confirm=ask to be asked, confirm=yes or confirm=no to decide in advance."
        )
    return choice


def check_confirm_can_ask(choice: str, tty: bool | None = None) -> None:
    """Refuse ``confirm=ask`` without a terminal at start-up, before anything runs (not after the preview)."""
    interactive = sys.stdin.isatty() if tty is None else tty
    if choice == "ask" and not interactive:
        raise StageUnavailableError(
            "confirm=ask needs a terminal to ask for the green light, but standard input is not a terminal "
            "(received a pipe, a file or nothing: cron, CI, a service, ssh host cmd). Nothing was run. Run it in a "
            "terminal, use the operator console (confirm=console), or decide in advance with confirm=yes or confirm=no."
        )


def refusal(
    choice: str, report: ExecutionReport, allow_predicted_failure: bool = False, tty: bool | None = None
) -> str:
    """Why lfd rejects ``report`` without a person, or ``""``: no automatic decision executes a predicted failure.

    ``auto`` without a terminal and ``yes`` (unless ``allow_predicted_failure``) would decide for
    nobody; a person on a terminal or on the console sees the failure and decides themselves.
    """
    if report.success:
        return ""
    from lfd.app.console.checks import failure_words

    why = failure_words(report)
    if choice == "yes" and not allow_predicted_failure:
        return (
            f"the preview predicts a failure ({why}), and confirm=yes executes a predicted failure only with "
            "confirm.allow_predicted_failure=true"
        )
    interactive = sys.stdin.isatty() if tty is None else tty
    if choice == "auto" and not interactive:
        return f"the preview predicts a failure ({why}), and confirm=auto has no terminal to ask a person"
    return ""


def decide(
    choice: str,
    report: ExecutionReport,
    task: str,
    files: tuple[str, ...] = (),
    timeout_s: float | None = None,
    console: OperatorConsole | None = None,
    allow_predicted_failure: bool = False,
    tty: bool | None = None,
) -> Decided:
    """The green light for ``report`` (the preview), timed and dated; a predicted failure is never auto-executed."""
    start = time.perf_counter()
    refused = refusal(choice, report, allow_predicted_failure, tty)
    if refused:
        decided_by = "preset-yes" if choice == "yes" else "auto-no-terminal"
        print(
            f"confirm={choice}: task {task!r} is not executed: {refused}. Look at the preview"
            + (f" ({', '.join(files)})" if files else "")
            + ", then decide on a terminal (confirm=ask) or in the operator console (confirm=console), "
            "or remove the cause and preview again."
        )
        return Decided("rejected", decided_by, 0.0, datetime.now(UTC).isoformat(timespec="seconds"), refused)
    decision, decided_by = confirm_decision(
        choice, report, task, files=files, timeout_s=timeout_s, console=console, tty=tty
    )
    decided_at = datetime.now(UTC).isoformat(timespec="seconds")
    return Decided(decision, decided_by, round(time.perf_counter() - start, 3), decided_at)


def _ask_with_timeout(prompt: str, timeout_s: float | None, ask: Callable[[str], str]) -> str:
    """The answer typed on the terminal, or "" when ``timeout_s`` passes first."""
    if timeout_s is None:
        return ask(prompt)
    import select

    print(prompt, end="", flush=True)
    ready, _, _ = select.select([sys.stdin], [], [], float(timeout_s))
    if not ready:
        print(f"\nno answer within confirm.timeout_s={timeout_s}: the task is not executed")
        return ""
    return sys.stdin.readline()


def confirm_decision(
    choice: str,
    report: ExecutionReport,
    task: str,
    ask: Callable[[str], str] = input,
    tty: bool | None = None,
    files: tuple[str, ...] = (),
    timeout_s: float | None = None,
    console: OperatorConsole | None = None,
) -> tuple[str, str]:
    """The decision (``"accepted"`` or ``"rejected"``) and how it was made (``decided_by``)."""
    if choice == "console":
        return _console_decision(console, task, files, timeout_s), "console"
    if choice in ("yes", "no"):
        return confirm(choice, report, task, ask, tty), f"preset-{choice}"
    interactive = sys.stdin.isatty() if tty is None else tty
    if not interactive and choice == "auto":
        print(f"confirm=auto: no terminal to ask, so task {task!r} is accepted without a person (auto-no-terminal)")
        return "accepted", "auto-no-terminal"
    where = f" (preview: {', '.join(files)})" if files else ""

    def asked(prompt: str) -> str:
        return _ask_with_timeout(prompt.replace("? [y/N]", f"{where}? [y/N]"), timeout_s, ask)

    return confirm(choice, report, task, asked, tty), "terminal"


def _console_decision(
    console: OperatorConsole | None, task: str, files: tuple[str, ...], timeout_s: float | None
) -> str:
    """The click on the console's Execute or Reject; no click within ``timeout_s``: rejected."""
    if console is None:
        raise StageUnavailableError(
            "confirm=console has no console to ask: expected the online phase to have opened one. "
            "Run python -m lfd stage=online confirm=console, or decide on the terminal with confirm=ask."
        )
    where = f" (preview: {', '.join(files)})" if files else ""
    print(f"waiting for the decision on task {task!r} in the console{where}: {console.url}", flush=True)
    answer = console.wait(timeout_s)
    if answer is None:
        said = f"no decision in the console within confirm.timeout_s={timeout_s}: the task is not executed"
        print(said)
        console.say(f"**No decision in time**: {said}.")
        return "rejected"
    return answer


def confirm(
    choice: str, report: ExecutionReport, task: str, ask: Callable[[str], str] = input, tty: bool | None = None
) -> str:
    """The human's green light: ``"accepted"`` or ``"rejected"``.

    ``auto`` (the default) asks on a terminal and accepts in a non-interactive run,
    so that ``python -m lfd`` completes in CI; ``ask`` insists on a terminal.
    """
    if choice not in CONFIRM_CHOICES:
        raise StageUnavailableError(
            f"Unknown confirm={choice!r}: expected one of {list(CONFIRM_CHOICES)}. "
            "Use confirm=ask to be asked, confirm=yes or confirm=no to decide in advance."
        )
    if choice in ("yes", "no"):
        return "accepted" if choice == "yes" else "rejected"
    if choice == "console":
        raise StageUnavailableError(
            "confirm=console decides on the operator console, not here: expected confirm_decision(..., console=...). "
            "Use lfd.app.console.confirm.decide with the online phase's console, or confirm=ask for the terminal."
        )
    interactive = sys.stdin.isatty() if tty is None else tty
    if not interactive:
        if choice == "ask":
            raise StageUnavailableError(
                "confirm=ask needs a terminal to ask for the green light, but standard input is "
                "not a terminal. Run it in a terminal, or decide in advance with confirm=yes or confirm=no."
            )
        return "accepted"
    outcome = "succeed" if report.success else f"FAIL ({', '.join(report.failed)})"
    answer = ask(f"The preview predicts that task {task!r} will {outcome}. Execute it? [y/N] ")
    return "accepted" if answer.strip().lower() in ("y", "yes") else "rejected"
