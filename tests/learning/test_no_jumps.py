"""``selector.k=all`` learns no jump: the aligned demonstrations and the learned trajectory move as the teachers did."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.app.summary import arm_summary
from lfd.learning.arms import LearningStages, learn_arm
from lfd.learning.poses import max_steps
from lfd.types import ArmStream, Recording
from tests.conftest import shared_data


def stages(k: int | str = "all") -> LearningStages:
    return LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", k=k),
        lfd.create("gmm", "numpy", random_state=0),
    )


def sessions(n_demos: int = 12, seed: int = 0) -> list[Recording]:
    """A wiping motion shown in three sessions 25 cm apart whose tool is tilted 40 degrees apart, as people record it:
    DTW across sessions matches long stretches of one demonstration to a single sample of the reference."""
    rng = np.random.default_rng(seed)
    recs = []
    for k in range(n_demos):
        n = int(rng.integers(250, 350))
        u = np.linspace(0.0, 1.0, n)
        session = k % 3
        xyz = np.column_stack([0.3 * u, 0.1 * np.sin(8 * np.pi * u + rng.normal(0, 0.2)), 0.05 * u])
        xyz += np.array([0.25 * session, 0.1 * (session == 1), 0.0]) + rng.normal(0, 0.002, (n, 3))
        tilt = np.radians(40.0 * (session - 1) + 20.0 * np.sin(4 * np.pi * u + rng.normal()))
        q = quat.multiply(quat.from_axis_angle([1.0, 0.0, 0.0], np.pi), quat.from_axis_angle([0.0, 1.0, 0.0], tilt))
        q = np.where(q[:, 3:4] < 0, -q, q)  # the recorder's w >= 0
        pose = np.hstack([xyz, q])
        recs.append(Recording(arms={"left": ArmStream(np.arange(n) / 100.0, pose, np.zeros(n, bool))}, name=f"d{k}"))
    return recs


def own_steps(recs: list[Recording], n_points: int) -> tuple[float, float]:
    """The demonstrations' largest steps when each is resampled on ``n_points`` samples, as the output is."""
    poses = [r.arms["left"].pose for r in recs]
    steps = [max_steps(p[np.linspace(0, len(p) - 1, n_points).astype(int)]) for p in poses]
    return max(s for s, _ in steps), max(a for _, a in steps)


@pytest.mark.slow  # about 3 s of EM on a quiet core, 8 s on a busy one
def test_k_all_learns_no_jump_from_sessions_apart():
    """Before the fix: 143 mm and 17 degrees between two of 400 samples (the demonstrations: 7 mm, 1 degree)."""
    recs = sessions()
    result = learn_arm("left", recs, stages(), 400)
    step_m, turn_deg = max_steps(result.trajectory.pose)
    own_m, own_deg = own_steps(recs, 400)
    assert turn_deg <= 3 * own_deg and step_m <= 3 * own_m, (step_m, turn_deg, own_m, own_deg)
    summary = arm_summary(result)
    assert summary["max_step_m"] == pytest.approx(step_m) and summary["max_angular_step_deg"] == pytest.approx(turn_deg)


def test_k_all_aligns_real_demonstrations_without_jumps():
    """robottasks9's bottle2shelf (9 Franka demonstrations): each aligned demonstration steps at most as far as it did.
    Before the fix a further partner's aligned series jumped 8.2 mm (its samples matched to one reference sample were
    averaged into one point), against 1.2 mm for the pair."""
    path = shared_data("robottasks9", "bottle2shelf.npy")
    recs = lfd.create("source", "files", path=str(path)).load()
    result = learn_arm("left", recs, stages(), 400)
    sel = result.selection
    own = max(np.linalg.norm(np.diff(r.arms["left"].pose[:, :3], axis=0), axis=1).max() for r in recs)
    aligned = np.linalg.norm(np.diff(sel.aligned[:, :, :3], axis=1), axis=2).max()
    assert aligned <= own + 1e-12
    step_m, turn_deg = max_steps(result.trajectory.pose)
    own_m, own_deg = own_steps(recs, 400)
    assert step_m <= own_m and turn_deg <= own_deg


def test_max_steps():
    pose = np.zeros((3, 7))
    pose[:, 6] = 1.0
    pose[1, 0] = 0.02
    pose[2, 3:] = quat.from_axis_angle([0.0, 0.0, 1.0], np.radians(30.0))
    step_m, turn_deg = max_steps(pose)
    assert step_m == pytest.approx(0.02) and turn_deg == pytest.approx(30.0)
    assert max_steps(pose[:1]) == (0.0, 0.0)


def test_the_papers_pair_is_regressed_as_fitted():
    """k=2 is the paper's method: GMR of the mixture as EM fitted it (the time floor is for more demonstrations;
    on the simulated teachers' pair it raised the right arm's position RMSE from 5.8 to 8.8 mm)."""
    from lfd.learning.ends import pin_ends
    from lfd.maths.gmr import learned_trajectory

    recs = sessions(n_demos=4)
    result = learn_arm("left", recs, stages(k=2), 120)
    sel = result.selection
    assert len(sel.aligned) == 2
    t = np.linspace(sel.t[0], sel.t[-1], 120)
    as_fitted = pin_ends(learned_trajectory(result.model, t, time_floor=0.0), sel)
    floored = pin_ends(learned_trajectory(result.model, t), sel)
    np.testing.assert_allclose(result.trajectory.pose, as_fitted.pose, atol=1e-12)
    assert not np.allclose(result.trajectory.pose, floored.pose, atol=1e-6)  # the floor would have changed it
