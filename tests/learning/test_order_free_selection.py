"""The selection does not depend on the order of the recordings, nor on the sign of their quaternions."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.learning.arms import LearningStages
from lfd.learning.poses import chordal_mean, prepare_poses
from lfd.types import ArmStream, Recording
from tests.conftest import shared_data


@pytest.fixture(scope="module")
def stages():
    return LearningStages(
        lfd.create("dtw", "numba"), lfd.create("compute", "local"), lfd.create("selector", "paper"), None
    )


def spread(n: int = 60) -> list[Recording]:
    """Four demonstrations turning 100 degrees about z from starts 70 degrees apart: the first and the last
    face away from each other (their mean quaternions have a negative dot product), so that a hemisphere
    anchored on one recording's first sample puts the others on different sides depending on which is first."""
    rng = np.random.default_rng(4)
    out = []
    for k, start in enumerate((0.0, 70.0, 140.0, 210.0)):
        u = np.linspace(0.0, 1.0, n)
        angle = np.radians(start + 100.0 * u + rng.normal(0, 2.0))
        q = quat.from_axis_angle([0.0, 0.0, 1.0], angle)
        xyz = np.column_stack([u, np.sin(3 * u + k * 0.2), 0.1 * k * u]) + rng.normal(0, 0.002, (n, 3))
        stream = ArmStream(t=np.arange(n) * 0.05, pose=np.hstack([xyz, q]), gripper=np.zeros(n, bool))
        out.append(Recording(arms={"left": stream}, name=f"demo{k}"))
    return out


def selected(recs: list[Recording], stages) -> tuple[str, tuple[str, ...]]:
    poses = prepare_poses([r.arms["left"].pose for r in recs])
    times = [r.arms["left"].t for r in recs]
    distances = stages.compute.pairwise(stages.dtw, poses, None)
    sel = stages.selector.select(poses, times, distances, stages.dtw)
    return recs[sel.reference].name, tuple(sorted(recs[i].name for i in sel.selected))


def flipped(rec: Recording, lo: int = 0, hi: int | None = None) -> Recording:
    """``rec`` with ``q -> -q`` on samples lo..hi (the whole recording by default)."""
    stream = rec.arms["left"]
    pose = stream.pose.copy()
    pose[lo:hi, 3:] *= -1.0
    return dataclasses.replace(rec, arms={"left": dataclasses.replace(stream, pose=pose)})


def test_the_chordal_mean_is_order_and_sign_free():
    recs = spread()
    qs = [r.arms["left"].pose[:, 3:] for r in recs]
    anchor = chordal_mean(qs)
    for perm in itertools.permutations(range(4)):
        np.testing.assert_allclose(chordal_mean([qs[i] for i in perm]), anchor, atol=1e-12)
    np.testing.assert_allclose(chordal_mean([-q for q in qs]), anchor, atol=1e-12)


def test_every_file_order_selects_the_same_pair(stages):
    recs = spread()
    first = selected(recs, stages)
    for perm in itertools.permutations(range(4)):  # all 24 orders
        assert selected([recs[i] for i in perm], stages) == first, perm


def test_q_to_minus_q_of_a_recording_or_a_stretch_selects_the_same_pair(stages):
    recs = spread()
    first = selected(recs, stages)
    assert selected([flipped(recs[0]), *recs[1:]], stages) == first
    assert selected([recs[0], flipped(recs[1], 20, 45), *recs[2:]], stages) == first
    assert selected([flipped(r) for r in recs], stages) == first


@pytest.mark.parametrize(
    "parts", [("robottasks9", "pouring.npy"), ("robottasks9", "openbox.npy"), ("baxter_valve", "BaxterValveDemos2.mat")]
)
def test_real_7d_sets_select_the_same_pair_in_any_order(stages, parts):
    recs = lfd.create("source", "files", path=str(shared_data(*parts))).load()
    first = selected(recs, stages)
    rng = np.random.default_rng(0)
    for _ in range(6):
        order = rng.permutation(len(recs))
        signs = [flipped(recs[i]) if rng.random() < 0.5 else recs[i] for i in order]
        assert selected(signs, stages) == first
