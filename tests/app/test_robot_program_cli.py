"""stage=export export.format=ros2|urscript through the real CLI: the programs' numbers in the summary, the refusals.

Each refusal is a user error (exit status 2) that names what would happen, where and when, and
leaves nothing in export.path.
"""

from __future__ import annotations

import pytest

from tests.app.test_cli import lfd_cli, summary_of

pytestmark = pytest.mark.slow


@pytest.fixture
def library_home(tmp_path, assembly):
    from lfd.io.library import TaskLibrary

    home = tmp_path / "home"
    home.mkdir()
    with TaskLibrary(home / "library.sqlite") as lib:
        lib.add(assembly)
    return home


def test_a_ros2_export_reports_its_programs(tmp_path, library_home):
    pytest.importorskip("rosbags", reason="rosbags (the test extra) reads the bag back")
    import numpy as np

    from tests.io.robot_programs import jtc_problems, read_trajectories

    out, run = tmp_path / "out", tmp_path / "run"
    lfd_cli(
        ["stage=export", "export.format=ros2", f"export.path={out}", f"hydra.run.dir={run}"], tmp_path, library_home
    )
    program = summary_of(run)["export"]["program"]
    assert program["robot"] == "UR10" and program["retimed"] is True and program["speed_scale"] == 0.5
    left, right = program["arms"]["left"], program["arms"]["right"]
    assert left["turn_s"] == 0.0 and left["on_plan_s"] >= 1.0 and right["turn_s"] == left["end_s"]
    assert left["velocity_ratio"] <= 0.5 and left["acceleration_ratio"] <= 0.5
    back = read_trajectories(out / "assembly_v1")
    msg = back["left"]["trajectory"]
    assert msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0
    assert msg.points[0].time_from_start.sec == 0 and msg.points[0].time_from_start.nanosec == 40_000_000
    assert len(back["right"]["trajectory"].points[0].positions) == 6 and not np.isnan(right["end_s"])
    assert jtc_problems(msg, list(msg.joint_names), np.array(msg.points[0].positions), _ur10()) == []


def _ur10():
    from tests.io.robot_programs import UR10

    return UR10


def test_a_program_beyond_the_limits_or_into_the_table_is_refused(tmp_path, library_home):
    out = tmp_path / "out"
    base = ["stage=export", "export.format=urscript", f"export.path={out}"]
    proc = lfd_cli([*base, "export.retime=false", "export.urscript.motion=servoj"], tmp_path, library_home, check=False)
    assert proc.returncode == 2, proc.stderr
    assert "would move left_" in proc.stderr and "beyond the UR10's" in proc.stderr and "at t = " in proc.stderr
    assert "Set export.retime=true" in proc.stderr and "Traceback" not in proc.stderr
    down = "[0.2036,0.5,0.0,-2.187,-1.5708,-1.3672]"  # the upper arm lowered into the table
    proc = lfd_cli([*base, f"export.start={{left:{down}}}"], tmp_path, library_home, check=False)
    assert proc.returncode == 2, proc.stderr
    assert "would collide: the left arm's upper_arm_link touches the table at t = 0.00 s" in proc.stderr
    proc = lfd_cli([*base, "export.start={right:[0,0,0]}"], tmp_path, library_home, check=False)
    assert proc.returncode == 2 and "export.start.right must be 6 finite joint angles in rad" in proc.stderr
    assert not out.exists() or not any(out.iterdir())  # nothing written
