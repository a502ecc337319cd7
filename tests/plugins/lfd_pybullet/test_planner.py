"""executor.planner: OMPL's joint-space plans beside the elastic band, its options, and its refusals."""

from __future__ import annotations

import itertools
import sys

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError, StageUnavailableError
from lfd_pybullet import ompl_bridge


@pytest.fixture
def no_ompl(monkeypatch):
    """As if the ``plan`` extra were not installed."""
    monkeypatch.setitem(sys.modules, "ompl", None)
    monkeypatch.setattr(ompl_bridge, "_MODULES", {})
    monkeypatch.setattr(ompl_bridge, "available", lambda: False)


def test_ompl_plans_around_a_disk_in_a_plain_python_checker():
    pytest.importorskip("ompl")

    def valid(q: np.ndarray) -> bool:
        return bool(np.linalg.norm(q - 0.5) > 0.2)

    path = ompl_bridge.plan(np.array([0.1, 0.1]), np.array([0.9, 0.9]), np.zeros(2), np.ones(2), valid, 1.0)
    assert path is not None and len(path) >= 3  # it cannot go straight through the disk
    np.testing.assert_allclose(path[[0, -1]], [[0.1, 0.1], [0.9, 0.9]])
    dense = np.concatenate([a + np.linspace(0, 1, 50)[:, None] * (b - a) for a, b in itertools.pairwise(path)])
    assert all(valid(q) for q in dense)


def test_ompl_says_none_when_the_goal_is_walled_off():
    pytest.importorskip("ompl")

    def valid(q: np.ndarray) -> bool:
        return bool(abs(q[0] - 0.5) > 0.05)  # a wall across the whole space

    assert ompl_bridge.plan(np.array([0.1, 0.5]), np.array([0.9, 0.5]), np.zeros(2), np.ones(2), valid, 0.2) is None


def test_without_ompl_the_planner_names_the_extra(no_ompl):
    with pytest.raises(StageUnavailableError, match=r"planner=ompl plans with OMPL.*'plan' extra.*lfd\[plan\]"):
        lfd.create("executor", "pybullet", planner="ompl")
    assert lfd.create("executor", "pybullet", planner="auto").planner == "auto"  # auto falls back to the band


@pytest.mark.parametrize(
    ("option", "value", "match"),
    [
        ("planner", "rrt", r"'planner' parameter of PybulletExecutor must be one of 'band', 'ompl', 'auto'"),
        ("max_tilt_deg", 200.0, r"'max_tilt_deg' parameter"),
        ("planning_time_s", 0.0, r"'planning_time_s' parameter"),
    ],
)
def test_the_planner_options_are_checked_when_built(option, value, match):
    with pytest.raises(ParameterError, match=match):
        lfd.create("executor", "pybullet", **{option: value})


@pytest.fixture(scope="module")
def scene(synth):
    return synth.scene(seed=3)


@pytest.mark.slow
def test_ompl_plans_the_carry_around_a_post_and_the_run_passes_it(assembly, scene):
    pytest.importorskip("ompl")
    from lfd_pybullet.faults import obstacle_on_path

    post = obstacle_on_path(assembly, scene, "left")
    ex = lfd.create("executor", "pybullet", render=False, planner="ompl")
    try:
        report = ex.preview(assembly, scene, obstacles=[post])
    finally:
        ex.close()
    left = report.details["avoidance"]["left"]
    assert report.success, (report.failed, left["why"])
    assert left["planner"] == "ompl" and left["planned_parts"], left
    assert left["max_tilt_deg"] <= 30.0 and left["min_clearance_m"] >= 0.048
    assert report.details["obstacle_clearance_m"]["left"] > 0.04  # measured while it played
    assert left["learned_path"] is not None and left["path"] is not None  # the run log shows both


@pytest.mark.slow
def test_a_post_by_the_grasp_is_refused_before_anything_moves_naming_arm_action_and_post(assembly, scene):
    pytest.importorskip("ompl")
    from lfd.online.obstacles import parse_obstacles

    a = {o.name: o for o in scene}["A"]
    post = parse_obstacles(
        [{"name": "post", "position": [a.pose[0] - 0.075, a.pose[1], 0.85], "size": [0.04, 0.04, 0.2]}]
    )[0]
    ex = lfd.create("executor", "pybullet", render=False)  # planner=auto: the band, then OMPL
    try:
        report = ex.preview(assembly, scene, obstacles=[post])
    finally:
        ex.close()
    assert not report.success and report.checks == {"no_collision": False}
    assert "sim_time_s" not in report.details  # nothing was simulated
    why = report.details["infeasible"]
    assert why.startswith("left arm: at the ") and "'post'" in why and "executor." in why, why
    assert report.details["avoidance"]["left"]["planner"] == "ompl"


@pytest.mark.slow
def test_auto_without_ompl_stays_with_the_band_and_says_so(assembly, scene, no_ompl):
    from lfd.online.obstacles import parse_obstacles

    a = {o.name: o for o in scene}["A"]
    post = parse_obstacles(
        [{"name": "post", "position": [a.pose[0] - 0.075, a.pose[1], 0.85], "size": [0.04, 0.04, 0.2]}]
    )[0]
    ex = lfd.create("executor", "pybullet", render=False)
    try:
        report = ex.preview(assembly, scene, obstacles=[post])
    finally:
        ex.close()
    left = report.details["avoidance"]["left"]
    assert left["planner"] == "band" and not left["feasible"]
    assert "the path stays" in left["why"] and "'ompl' package is not installed" in left["why"]
    assert "lfd[plan]" in report.details["infeasible"]
