"""The green light is audited: how it was given, after how long, and a timeout that executes nothing."""

from __future__ import annotations

import os
import sys
import time

import pytest

from lfd.app.console.confirm import confirm_decision, decide
from lfd.types import ExecutionReport

REPORT = ExecutionReport(success=True, checks={"A_on_C": True})


def test_a_terminal_prompt_names_the_preview_files():
    asked = []
    decision = confirm_decision(
        "ask", REPORT, "assembly", ask=lambda p: asked.append(p) or "y", tty=True, files=("/run/preview.gif",)
    )
    assert decision == ("accepted", "terminal")
    assert "(preview: /run/preview.gif)? [y/N]" in asked[0] and "'assembly' will succeed" in asked[0]
    assert confirm_decision("auto", REPORT, "assembly", ask=lambda p: "n", tty=True) == ("rejected", "terminal")


@pytest.mark.parametrize(
    ("choice", "tty", "expected"),
    [
        ("yes", False, ("accepted", "preset-yes")),
        ("no", True, ("rejected", "preset-no")),
        ("auto", False, ("accepted", "auto-no-terminal")),
    ],
)
def test_each_way_of_deciding_is_named(choice, tty, expected, capsys):
    assert confirm_decision(choice, REPORT, "assembly", tty=tty) == expected
    if expected[1] == "auto-no-terminal":
        assert "accepted without a person (auto-no-terminal)" in capsys.readouterr().out


def test_no_answer_within_the_timeout_executes_nothing(monkeypatch, capsys):
    read, write = os.pipe()  # a terminal nobody types into
    with os.fdopen(read) as silent:
        monkeypatch.setattr(sys, "stdin", silent)
        start = time.perf_counter()
        out = confirm_decision("ask", REPORT, "assembly", tty=True, timeout_s=0.2)
        waited = time.perf_counter() - start
    os.close(write)
    assert out == ("rejected", "terminal") and waited >= 0.19
    assert "no answer within confirm.timeout_s=0.2: the task is not executed" in capsys.readouterr().out


def test_decide_records_how_and_how_long():
    out = decide("yes", REPORT, "assembly")
    assert out.decision == "accepted" and out.decided_by == "preset-yes" and out.seconds >= 0.0


def test_a_decision_says_when_it_was_made():
    from datetime import UTC, datetime, timedelta

    out = decide("yes", REPORT, "assembly")
    when = datetime.fromisoformat(out.decided_at)
    assert when.tzinfo is not None and abs(datetime.now(UTC) - when) < timedelta(seconds=5)
