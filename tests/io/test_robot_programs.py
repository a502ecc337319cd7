"""The robot programs (ros2 bag, URScript) of a previewed plan: an approach, each arm in turn, within the limits.

Fast: a plan shaped like the executor's (tests/io/robot_programs.py) and the UR10's limits as the
robot model states them; the real writers, the bag read back with rosbags and held against
joint_trajectory_controller's rules. tests/io/test_robot_programs_sim.py does the same on the
simulated cell's own plan and robot model (forward kinematics, collisions).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from lfd.errors import ParameterError
from lfd.io.export_ros2 import trajectory_points, write_bag
from lfd.io.export_urscript import CONTROLLER_HZ, program, read_servoj, servoj_stream
from lfd.io.joint_program import (
    MIN_APPROACH_S,
    JointLimitError,
    approach,
    build_program,
    check_limits,
    retime,
)
from tests.io.robot_programs import UR10, jtc_problems, preview_like_plan, read_trajectories, starts

BASE = np.array([0.0, 0.3, 0.9, 0.0, 0.0, 1.0, 0.0])
TCP = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def plans():
    return preview_like_plan()


@pytest.fixture(scope="module")
def programs(plans):
    return build_program(plans, starts(), {"left": UR10, "right": UR10}, scale=0.5, check_dt=(0.002, 0.008))


def test_the_ur10_limits_are_the_datasheet_s_where_the_urdf_says_more():
    np.testing.assert_allclose(np.degrees(UR10.velocity), [120, 120, 180, 180, 180, 180])  # datasheet < URDF
    np.testing.assert_allclose(UR10.acceleration, 5.0)  # ur_moveit_config's joint_limits.yaml
    np.testing.assert_allclose(UR10.upper, np.pi)  # the joint-limited URDF
    assert "datasheet" in UR10.source and "ur_moveit_config" in UR10.source


def test_the_approach_takes_what_the_largest_joint_move_needs_at_the_limits():
    q0, q1 = np.zeros(6), np.array([1.2, 0.1, 0.0, 0.0, 0.0, 0.0])
    move = approach(q0, q1, UR10, 0.5, 0.008)
    duration = 0.008 * (len(move) - 1)
    v = np.diff(move, axis=0) / 0.008
    a = np.diff(v, axis=0) / 0.008
    assert np.abs(v).max(axis=0)[0] <= 0.5 * UR10.velocity[0] + 1e-9
    assert np.abs(a).max() <= 0.5 * UR10.acceleration[0] * 1.01
    assert np.abs(v).max(axis=0)[0] > 0.98 * 0.5 * UR10.velocity[0]  # at the limit: no slower than it needs
    np.testing.assert_allclose(move[[0, -1]], [q0, q1])
    assert (
        2.14 < duration < 2.16
    )  # by acceleration sqrt(5.77 * 1.2 / 2.5) = 1.66 s; by speed 1.875 * 1.2 / 1.047 = 2.149
    assert 0.008 * (len(approach(q0, q0, UR10, 0.5, 0.008)) - 1) == pytest.approx(MIN_APPROACH_S)


def test_retiming_keeps_every_point_and_is_never_faster(plans):
    p = plans["left"]
    new = retime(p["t"], p["q"], UR10, 0.5)
    assert np.all(np.diff(new) >= np.diff(p["t"]) - 1e-12)
    peaks = check_limits("x", "left", p["names"], new, p["q"], UR10)
    assert peaks["velocity_ratio"] <= 0.5 + 1e-9 and peaks["acceleration_ratio"] <= 0.5 + 1e-9
    with pytest.raises(JointLimitError):  # as previewed: 1.5 rad/s from a standstill in one tick
        check_limits("x", "left", p["names"], p["t"], p["q"], UR10)


def test_each_arm_holds_its_start_until_its_turn_then_approaches_then_plays_the_plan(plans, programs):
    left, right = programs["left"], programs["right"]
    assert left.t[0] == 0.0 and left.turn == 0.0 and left.reached >= MIN_APPROACH_S
    assert right.turn == pytest.approx(left.t[-1])  # the right arm's turn: when the left has finished
    before = right.t <= right.turn
    np.testing.assert_array_equal(right.q[before], np.repeat(starts()["right"][None], before.sum(), 0))
    for arm, prog in programs.items():
        on = prog.plan >= 0
        np.testing.assert_array_equal(prog.q[on], plans[arm]["q"][prog.plan[on]])  # the plan's own samples
        np.testing.assert_array_equal(prog.gripper[on], plans[arm]["gripper"][prog.plan[on]])
        assert prog.t[on][0] == pytest.approx(prog.reached)
        check_limits("the program", arm, prog.names, prog.t, prog.q, UR10)


def test_the_bag_is_what_joint_trajectory_controller_accepts(tmp_path, assembly, programs):
    pytest.importorskip("rosbags", reason="rosbags (the test extra) reads the bag back")
    bag = write_bag(assembly, tmp_path, programs, rate_hz=25.0, limits={"left": UR10, "right": UR10})
    back = read_trajectories(bag)
    assert sorted(back) == ["left", "right"]
    for arm, entry in back.items():
        msg = entry["trajectory"]
        assert jtc_problems(msg, programs[arm].names, starts()[arm], UR10) == []
        t = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points])
        assert t[0] == pytest.approx(0.04, abs=1e-6)  # one step in, on the start (or the approach's first step)
        gaps = np.diff(t)  # a point every 40 ms, or each point of the program where it has fewer
        own = np.diff(programs[arm].t)
        assert len(t) <= 25 * t[-1] + 10 and gaps.max() <= 0.04 + own.max() + 1e-9
        assert all(len(p.velocities) == 6 and len(p.accelerations) == 0 for p in msg.points)
        assert [g for _, g in entry["gripper"]] == [False, True, False]
        switch = programs[arm].t[np.flatnonzero(np.diff(programs[arm].gripper.astype(int)) == 1)[0] + 1]
        assert entry["gripper"][1][0] == pytest.approx(switch, abs=1e-6)
    t_right = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in back["right"]["trajectory"].points]
    held = [p for p, tt in zip(back["right"]["trajectory"].points, t_right) if tt <= programs["right"].turn]
    assert len(held) > 10 and all(np.allclose(p.positions, starts()["right"]) for p in held)  # it waits


def test_a_bag_the_controller_would_refuse_is_found_out(tmp_path, assembly, programs):
    """The rules themselves: the old export's stamp and first point are caught."""
    pytest.importorskip("rosbags", reason="rosbags (the test extra) reads the bag back")
    back = read_trajectories(write_bag(assembly, tmp_path, programs))
    msg = back["left"]["trajectory"]
    msg.header.stamp.sec = 1_766_000_000
    msg.points[0].time_from_start.sec, msg.points[0].time_from_start.nanosec = 0, 0
    problems = jtc_problems(msg, programs["left"].names, starts()["left"] + 0.3, UR10)
    assert any("stamp" in p for p in problems) and any("jump" in p for p in problems)
    assert any("from the start configuration" in p for p in problems)


def test_a_plan_played_at_the_preview_s_pace_is_refused_naming_joint_time_and_limit(plans):
    programs = build_program(plans, starts(), {"left": UR10, "right": UR10}, retimed=False)
    prog = programs["left"]
    with pytest.raises(
        JointLimitError,
        match=r"the exported program would move left_shoulder_pan_joint \(left arm\) with \d+\.\d+ rad/s\^2 at "
        r"t = \d+\.\d+ s, beyond the UR10's acceleration limit of 5\.000 rad/s\^2 \(URDF positions; Universal "
        r"Robots UR10 datasheet speeds.*Nothing was written\. Set export\.retime=true",
    ):
        check_limits("the exported program", "left", prog.names, prog.t, prog.q, UR10, "Set export.retime=true.")
    fast = dict(plans["left"], q=plans["left"]["q"] * np.r_[3.0, np.ones(5)])  # a pan three times as far
    with pytest.raises(JointLimitError, match=r"left_shoulder_pan_joint \(left arm\) at 4\.500 rad/s at t = "):
        check_limits("the exported program", "left", fast["names"], fast["t"], fast["q"] - fast["q"][0], UR10)
    with pytest.raises(
        JointLimitError,
        match=r"export\.start would move left_elbow_joint \(left arm\) to 3\.500 rad at t = 0\.000 s, beyond the "
        r"UR10's upper position limit of 3\.142 rad \(180 deg\)",
    ):
        check_limits("export.start", "left", prog.names, np.zeros(1), np.array([[0, 0, 3.5, 0, 0, 0]]), UR10)


def test_the_ros2_points_start_one_step_in_and_keep_every_switch(programs):
    prog = programs["left"]
    t, _, v = trajectory_points(prog, 25.0)
    assert t[0] > 0 and np.all(np.diff(t) > 0)
    switches = prog.t[np.flatnonzero(np.diff(prog.gripper.astype(int))) + 1]
    assert all(np.isclose(t, s).any() for s in switches)
    assert np.isclose(t, prog.reached).any()
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-6)


_LINE_FORMS = [
    r"# .*",
    r"def lfd_assembly_v0_left\(\):",
    r"  set_tcp\(p\[(-?\d+\.\d{6}, ){5}-?\d+\.\d{6}\]\)",
    r"  lfd_start = \[(-?\d+\.\d{6}, ){5}-?\d+\.\d{6}\]",
    r"  lfd_now = get_actual_joint_positions\(\)",
    r"  lfd_i = 0",
    r"  while lfd_i < 6:",
    r"    if norm\(lfd_now\[lfd_i\] - lfd_start\[lfd_i\]\) > 0\.01:",
    r'      popup\("lfd: the robot is not at the start configuration \(export\.start\)\. Move it there first\.", '
    r'"lfd", error=True\)',
    r"      halt",
    r"    end",
    r"    lfd_i = lfd_i \+ 1",
    r"  end",
    r"  set_standard_digital_out\(0, (True|False)\)",
    r"  sleep\(\d+\.\d+\)",
    r"  servoj\(\[(-?\d+\.\d{6}, ){5}-?\d+\.\d{6}\], 0, 0, 0\.00[28], 0\.1, 300\)",
    r"  movej\(\[(-?\d+\.\d{6}, ){5}-?\d+\.\d{6}\], a=\d+\.\d{4}, v=\d+\.\d{4}\)",
    r"  movel\(p\[(-?\d+\.\d{6}, ){5}-?\d+\.\d{6}\], a=0\.5, v=0\.25, r=0\.\d{6}\)",
    r"  stopj\(2\.0\)",
    r"end",
    r"lfd_assembly_v0_left\(\)",
]


def line_problems(text: str) -> list[str]:
    """The lines of a program that have none of the forms lfd writes (every line is one of them)."""
    forms = [re.compile(f) for f in _LINE_FORMS]
    return [line for line in text.splitlines() if not any(f.fullmatch(line) for f in forms)]


@pytest.mark.parametrize("controller", ["cb3", "e-series"])
def test_servoj_streams_every_controller_tick_without_sleeping_and_stops(assembly, programs, controller):
    prog = programs["left"]
    text = program(assembly, "left", BASE, TCP, prog, motion="servoj", controller=controller)
    assert line_problems(text) == []
    lines = text.splitlines()
    body = lines[lines.index("  set_standard_digital_out(0, False)") + 1 : lines.index("  stopj(2.0)")]
    assert not any("sleep" in line for line in body)  # never mid-stream (the first arm has no wait before it)
    assert lines[-3] == "  stopj(2.0)"
    dt = 1.0 / CONTROLLER_HZ[controller]
    assert all(f", 0, 0, {dt:g}, " in line for line in body if "servoj" in line)
    q = read_servoj(text)
    t, want, _ = servoj_stream(prog, controller)
    assert len(q) == len(t) == int(np.floor(prog.t[-1] / dt + 1e-9)) + (0 if (prog.t[-1] / dt) % 1 < 1e-6 else 1)
    np.testing.assert_allclose(q, want, atol=5e-7)  # printed with 6 decimals
    check_limits("servoj", "left", prog.names, np.r_[0.0, t], np.vstack([prog.q[:1], q]), UR10)
    assert [line for line in body if "digital_out" in line] == [
        "  set_standard_digital_out(0, True)",
        "  set_standard_digital_out(0, False)",
    ]


def test_a_later_arm_waits_before_it_streams(assembly, programs):
    text = program(assembly, "right", BASE, TCP, programs["right"], motion="servoj")
    assert line_problems(text.replace("lfd_assembly_v0_right", "lfd_assembly_v0_left")) == []
    lines = text.splitlines()
    first = next(k for k, line in enumerate(lines) if "servoj(" in line)
    assert lines[first - 1] == f"  sleep({programs['right'].turn:.3f})"
    assert sum("sleep" in line for line in lines) == 1


def test_urscript_is_refused_for_an_arm_that_is_not_a_ur():
    from lfd.io.export_urscript import check_robot
    from lfd.io.joint_program import JointLimits
    from lfd_pybullet.limits import joint_limits

    check_robot(UR10)
    iiwa = JointLimits.of(joint_limits("kuka_iiwa", np.full(7, -2.9), np.full(7, 2.9), np.full(7, 10.0)))
    np.testing.assert_allclose(np.degrees(iiwa.velocity), [85, 85, 100, 75, 130, 135, 135])  # the datasheet's
    with pytest.raises(
        ParameterError,
        match=r"export\.format=urscript writes programs for a Universal Robots controller: expected .* received the "
        r"KUKA LBR iiwa 14 R820 \(executor\.robot=kuka_iiwa\)\. Use export\.format=ros2",
    ):
        check_robot(iiwa, "kuka_iiwa")


def test_export_start_is_checked(plans):
    from lfd.app.commands.export import export_starts

    class Executor:
        def home_joints(self, arm):
            return starts()[arm]

    limits = {"left": UR10, "right": UR10}
    got = export_starts({"left": [0.1] * 6}, plans, Executor(), limits)
    np.testing.assert_array_equal(got["left"], [0.1] * 6)
    np.testing.assert_array_equal(got["right"], starts()["right"])  # not given: the cell's home
    with pytest.raises(ParameterError, match=r"export\.start\.left must be 6 finite joint angles in rad \(the UR10's"):
        export_starts({"left": [0.1] * 5}, plans, Executor(), limits)
    with pytest.raises(ParameterError, match=r"export\.start\.right must be the arm's joint angles in rad, a list of"):
        export_starts({"right": [0, 0, 0, 0, 0, float("nan")]}, plans, Executor(), limits)
    with pytest.raises(ParameterError, match=r"export\.start\.right must be the arm's joint angles in rad, a list of"):
        export_starts({"right": "home"}, plans, Executor(), limits)
    with pytest.raises(ParameterError, match=r"export\.start names the arms \['middle'\]: expected only"):
        export_starts({"middle": [0.0] * 6}, plans, Executor(), limits)
    with pytest.raises(ParameterError, match=r"export\.start must give each arm's start configuration"):
        export_starts([0.0] * 6, plans, Executor(), limits)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("controller", "cb2", r"export\.controller.*cb3.*e-series"),
        ("speed_scale", 0.0, r"export\.speed_scale.*Set export\.speed_scale=<share of the joint limits"),
        ("speed_scale", 1.5, r"export\.speed_scale"),
        ("start", [0.0] * 6, r"export\.start must give each arm's start configuration: expected a mapping"),
        ("start", {"left": [0.0, "x"]}, r"export\.start\.left must be the arm's joint angles in rad"),
        ("start", {"left": [0.0, float("inf")]}, r"export\.start\.left must be the arm's joint angles in rad"),
    ],
)
def test_the_new_export_options_have_ranges(key, value, message):
    from omegaconf import OmegaConf

    from lfd.app.config_checks import check_options

    with pytest.raises(ParameterError, match=message):
        check_options(OmegaConf.create({"export": {key: value}}))


@pytest.mark.parametrize(("key", "value"), [("lookahead_s", 0.01), ("gain", 50)])
def test_the_servoj_options_have_ranges(key, value):
    from omegaconf import OmegaConf

    from lfd.app.config_checks import check_options

    with pytest.raises(ParameterError, match=rf"export\.urscript\.{key}"):
        check_options(OmegaConf.create({"export": {"urscript": {key: value}}}))
