"""``stage=online`` on boxes moved 20 cm and turned 45 degrees (issue 25): found, followed, done."""

from __future__ import annotations

import pytest

from tests.app.test_cli import lfd_cli, summary_of


@pytest.mark.slow  # a subprocess: 11 s on 2 loaded cores
def test_boxes_moved_20_cm_and_turned_45_degrees_are_matched_and_the_task_is_done(tmp_path, assembly_home):
    run = tmp_path / "run"
    args = ["stage=online", "executor=dryrun", "seed=1", "scene.displacement_m=0.2", "scene.rotation_deg=45"]
    proc = lfd_cli([*args, "figures.enabled=false", f"hydra.run.dir={run}"], tmp_path, assembly_home)
    online = summary_of(run)["online"]
    assert proc.returncode == 0 and online["success"] is True, proc.stdout + proc.stderr
    assert online["task"] == "assembly" and 0.0 < online["score"] < 0.9  # the pose distance lowers the score
    assert "found by size" in online["match_why"] and "up to a rigid move of the scene" in online["match_why"]


WIDER_B = (
    "scene.objects={A:{size:[0.06,0.06,0.06],position:[0.65,0.3],yaw_deg:0,mass:0.2},"
    "B:{size:[0.14,0.08,0.06],position:[0.65,-0.3],yaw_deg:0,mass:0.3},"
    "C:{size:[0.12,0.12,0.06],position:[0.75,0.0],yaw_deg:0,mass:1.0}}"
)


@pytest.mark.slow  # a subprocess
def test_no_match_ends_with_exit_status_3_and_says_what_was_compared(tmp_path, assembly_home):
    run = tmp_path / "run"
    args = ["stage=online", "executor=dryrun", WIDER_B, "figures.enabled=false", f"hydra.run.dir={run}"]
    proc = lfd_cli(args, tmp_path, assembly_home, check=False)
    summary = summary_of(run)
    assert proc.returncode == 3 and summary["exit_status"] == 3
    assert summary["online"]["match_why"].startswith("no match: compared the objects' sizes (size_tolerance_m=0.01)")
    assert (
        "right_pick_1 (B, size 0.080x0.080x0.060 m) vs scene object 'B' differs in size"
        in summary["online"]["match_why"]
    )
