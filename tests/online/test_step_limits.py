"""The preview's step check (lfd.online.step_limits): a jump between two samples fails it, named by arm, time, size."""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.app.console.checks import failure_words
from lfd.online.step_limits import CHECK, FLOOR_DEG_S, MARGIN, demonstrated_limits, within_step_limits
from lfd.types import ArmModel, ArmStream, LearnedTrajectory, Reproduction, Task
from tests.online import synthetic_task as st


@functools.cache
def _limited_task(seed: int = 0) -> Task:
    """The synthetic task with the step limits of its selected recordings, as the learn flow stores them."""
    recs = [st.recording(seed * 10 + i) for i in range(3)]
    task = st.task(seed)
    limits = {arm: demonstrated_limits([recs[0].arms[arm], recs[1].arms[arm]]) for arm in ("left", "right")}
    return dataclasses.replace(task, provenance={**task.provenance, "step_limits": limits})


def _turned(task: Task, arm: str, at: int, degrees: float) -> Task:
    """``task`` with its ``arm``'s learned orientation turned by ``degrees`` about z from sample ``at`` on."""
    traj = task.arms[arm].trajectory
    pose = traj.pose.copy()
    half = np.radians(degrees) / 2
    turn = np.array([0.0, 0.0, np.sin(half), np.cos(half)])
    pose[at:, 3:] = quat.multiply(np.broadcast_to(turn, pose[at:, 3:].shape), pose[at:, 3:])
    arms = dict(task.arms)
    arms[arm] = ArmModel(task.arms[arm].model, LearnedTrajectory(traj.t, pose, traj.covariance))
    return dataclasses.replace(task, arms=arms)


def _played(task: Task) -> Reproduction:
    """The learned trajectories played as they are, every sample active."""
    arms = tuple(task.arms)
    return Reproduction(
        t={a: task.arms[a].trajectory.t for a in arms},
        pose={a: task.arms[a].trajectory.pose for a in arms},
        gripper={a: np.zeros(len(task.arms[a].trajectory.t), bool) for a in arms},
        arm_order=arms,
        assignment={},
        adapted=False,
        window={a: (0, len(task.arms[a].trajectory.t)) for a in arms},
    )


def test_demonstrated_limits_are_the_largest_speeds_of_the_recordings() -> None:
    t = np.arange(5) * 0.1
    pose = np.zeros((5, 7))
    pose[:, 6] = 1.0
    pose[:, 0] = [0.0, 0.01, 0.03, 0.04, 0.05]  # 0.2 m/s between 0.1 s and 0.2 s
    half = np.radians([0.0, 0.0, 0.0, 3.0, 3.0]) / 2  # 30 deg/s between 0.2 s and 0.3 s
    pose[:, 5], pose[:, 6] = np.sin(half), np.cos(half)
    slow = ArmStream(t=t, pose=pose * [0.5, 1, 1, 1, 1, 1, 1], gripper=np.zeros(5, bool))
    got = demonstrated_limits([ArmStream(t=t, pose=pose, gripper=np.zeros(5, bool)), slow])
    assert got["speed_m_s"] == pytest.approx(0.2)
    assert got["angular_speed_deg_s"] == pytest.approx(30.0)
    assert got["margin"] == MARGIN and got["n_demonstrations"] == 2


def test_the_learned_task_is_within_its_limits() -> None:
    task = _limited_task()
    ok, details = within_step_limits(task, _played(task))
    assert ok, details
    for arm, d in details.items():
        assert d["step_m"] <= d["bound_m"] and d["turn_deg"] <= d["bound_deg"]
        assert d["why"].startswith(f"{arm} arm: its largest step")


def test_a_jump_in_orientation_fails_naming_the_arm_the_time_and_the_sizes() -> None:
    task = _turned(_limited_task(), "right", 120, 50.0)
    ok, details = within_step_limits(task, _played(task))
    assert not ok and details["left"]["ok"] and not details["right"]["ok"]
    t = task.arms["right"].trajectory.t
    assert details["right"]["t_s"] == [round(float(t[119]), 3), round(float(t[120]), 3)]
    assert details["right"]["turn_deg"] == pytest.approx(50.0, abs=1.0)
    assert re.match(
        r"right arm moves [\d.]+ mm and 5\d\.\d degrees between the samples at [\d.]+ s", details["right"]["why"]
    )
    assert "beyond the bound for that interval" in details["right"]["why"]


def test_a_task_without_stored_limits_passes_and_says_so() -> None:
    task = st.task(0)
    ok, details = within_step_limits(task, _played(task))
    assert ok
    assert "no step limits stored" in details["left"]["why"]


def test_the_dryrun_preview_reports_the_check_and_its_words() -> None:
    executor = lfd.create("executor", "dryrun")
    good = executor.preview(_limited_task(), st.scene())
    assert good.checks[CHECK] is True
    jumped = executor.preview(_turned(_limited_task(), "left", 60, 40.0), st.scene())
    assert jumped.checks[CHECK] is False and not jumped.success
    assert re.search(r"within_step_limits: left arm moves .* degrees between the samples at", failure_words(jumped))


def test_the_learn_flow_stores_each_arms_limits_from_its_selected_recordings() -> None:
    from omegaconf import OmegaConf

    from lfd.app.flow import provenance

    recs = [st.recording(i) for i in range(3)]
    results = st.arm_results(recs, (0, 2))
    stored = provenance(OmegaConf.create({"seed": 0}), recs, results)["step_limits"]
    for arm in ("left", "right"):
        assert stored[arm] == demonstrated_limits([recs[0].arms[arm], recs[2].arms[arm]])


def test_demonstrations_that_never_turn_still_allow_a_slow_turn() -> None:
    task = _limited_task()
    assert task.provenance["step_limits"]["left"]["angular_speed_deg_s"] == 0.0  # the synthetic tool never turns
    t = task.arms["left"].trajectory.t
    slow = np.radians(FLOOR_DEG_S) * (t - t[0])  # FLOOR_DEG_S deg/s about z, within the margin
    arms = dict(task.arms)
    traj = task.arms["left"].trajectory
    pose = traj.pose.copy()
    pose[:, 3:] = quat.multiply(np.stack([np.zeros_like(t)] * 2 + [np.sin(slow / 2), np.cos(slow / 2)], 1), pose[:, 3:])
    arms["left"] = ArmModel(task.arms["left"].model, LearnedTrajectory(t, pose, traj.covariance))
    turning = dataclasses.replace(task, arms=arms)
    ok, details = within_step_limits(turning, _played(turning))
    assert ok and details["left"]["turn_deg"] > 0.49 * details["left"]["bound_deg"], details["left"]["why"]
    assert "taken at least 0.05 m/s and 30 deg/s" in details["left"]["why"]
