"""The green light means something: no automatic decision executes a preview that is predicted to fail.

Through the real CLI (subprocesses) on a real library file, with a post in the left arm's carry
that the dry-run executor is told not to avoid (``executor.avoid=false``), so the preview fails
``no_collision``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from lfd.app.console.confirm import check_confirm_can_ask, refusal
from lfd.errors import StageUnavailableError
from lfd.types import ExecutionReport
from tests.app.test_cli import lfd_cli, summary_of

POST = "scene.obstacles=[{name:post,position:[0.696,0.161,0.854],size:[0.05,0.05,0.207]}]"
INTO_THE_POST = ["stage=online", "executor=dryrun", "executor.avoid=false", POST, "figures=false"]

FAILED = ExecutionReport(
    success=False,
    checks={"A_on_C": True, "no_collision": False},
    details={"collisions": {"left": [{"t": 9.52, "obstacle": "post", "with": "arm", "link_name": "wrist_3_link"}]}},
)
PASSED = ExecutionReport(success=True, checks={"A_on_C": True})


@pytest.fixture
def home(assembly_home: Path) -> Path:
    return assembly_home


@pytest.mark.parametrize(
    ("choice", "allow", "tty", "refused"),
    [
        ("auto", False, False, r"predicts a failure \(no_collision: left arm's wrist_3_link touched obstacle post "),
        ("auto", False, True, ""),  # a person on the terminal sees the failure and decides
        (
            "yes",
            False,
            True,
            r"confirm=yes executes a predicted failure only with confirm.allow_predicted_failure=true",
        ),
        ("yes", True, False, ""),
        ("no", False, False, ""),
        ("ask", False, True, ""),
    ],
)
def test_which_choices_refuse_a_predicted_failure(choice, allow, tty, refused):
    import re

    said = refusal(choice, FAILED, allow_predicted_failure=allow, tty=tty)
    assert bool(said) == bool(refused) and (not refused or re.search(refused, said)), said
    assert refusal(choice, PASSED, allow_predicted_failure=allow, tty=tty) == ""


def test_confirm_ask_without_a_terminal_is_refused_before_anything_runs():
    with pytest.raises(StageUnavailableError, match=r"^confirm=ask needs a terminal .* Nothing was run\. Run it in a"):
        check_confirm_can_ask("ask", tty=False)
    check_confirm_can_ask("ask", tty=True)
    check_confirm_can_ask("auto", tty=False)


@pytest.mark.slow
def test_confirm_auto_without_a_terminal_does_not_execute_a_predicted_failure(tmp_path, home):
    run = tmp_path / "run"
    proc = lfd_cli([*INTO_THE_POST, f"hydra.run.dir={run}"], tmp_path, home, check=False)
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert "is predicted to fail: no_collision: left arm's " in proc.stdout
    assert "confirm=auto: task 'assembly' is not executed: the preview predicts a failure (no_collision:" in proc.stdout
    assert "stage=finished" not in proc.stdout and "(exit status 4)" in proc.stdout
    online = summary_of(run)["online"]
    assert online["decision"] == "rejected" and online["decision_by"] == "auto-no-terminal"
    assert online["refused"].startswith("the preview predicts a failure") and online["success"] is False
    assert "checks" not in online  # nothing was executed
    assert summary_of(run)["exit_status"] == 4


@pytest.mark.slow
def test_confirm_yes_executes_a_predicted_failure_only_when_allowed(tmp_path, home):
    run = tmp_path / "run"
    proc = lfd_cli([*INTO_THE_POST, "confirm=yes", f"hydra.run.dir={run}"], tmp_path, home, check=False)
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert "only with confirm.allow_predicted_failure=true" in proc.stdout
    assert "checks" not in summary_of(run)["online"]
    # allowed: executed, and the failed execution is exit status 4 too
    run2 = tmp_path / "run2"
    args = [*INTO_THE_POST, "confirm=yes", "confirm.allow_predicted_failure=true", f"hydra.run.dir={run2}"]
    proc = lfd_cli(args, tmp_path, home, check=False)
    assert proc.returncode == 4, proc.stdout + proc.stderr
    online = summary_of(run2)["online"]
    assert online["decision"] == "accepted" and online["checks"]["no_collision"] is False
    assert "execution failed: no_collision" in proc.stdout and summary_of(run2)["exit_status"] == 4


@pytest.mark.slow
def test_confirm_ask_without_a_terminal_is_refused_at_start_up(tmp_path, home):
    run = tmp_path / "run"
    proc = lfd_cli(
        ["stage=online", "executor=dryrun", "confirm=ask", f"hydra.run.dir={run}"], tmp_path, home, check=False
    )
    assert proc.returncode == 2
    assert "lfd: error: confirm=ask needs a terminal to ask for the green light" in proc.stderr
    assert "online" not in summary_of(run) or not summary_of(run)["online"]  # nothing was perceived or previewed


@pytest.mark.slow
def test_the_simulation_predicts_the_contact_and_auto_does_not_execute_it(tmp_path, home):
    """The issue's case on the pybullet cell: 20 contacts with the post, and (before) exit status 0."""
    run = tmp_path / "run"
    args = [a.replace("executor=dryrun", "executor=pybullet") for a in INTO_THE_POST]
    proc = lfd_cli([*args, "executor.render=false", f"hydra.run.dir={run}"], tmp_path, home, check=False)
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert "confirm=auto: task 'assembly' is not executed" in proc.stdout
    online = summary_of(run)["online"]
    assert online["predicted_checks"]["no_collision"] is False and "checks" not in online
    assert "touched obstacle post at t = " in online["refused"]
