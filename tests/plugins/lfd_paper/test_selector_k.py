"""``selector.k``: the k most similar demonstrations, aligned to the reference (the paper's 2 stays the default)."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError
from lfd.learning.poses import prepare_poses


@pytest.fixture(scope="module")
def prepared(synth):
    recs = [synth.recording(seed=s) for s in range(5)]
    poses = prepare_poses([r.arms["left"].pose for r in recs])
    times = [r.arms["left"].t for r in recs]
    dtw = lfd.create("dtw", "numba")
    return poses, times, dtw.pairwise(poses), dtw


def test_k_keeps_the_nearest_demonstrations_to_the_reference(prepared):
    poses, times, distances, dtw = prepared
    pair = lfd.create("selector", "paper").select(poses, times, distances, dtw)
    three = lfd.create("selector", "paper", k=3).select(poses, times, distances, dtw)
    every = lfd.create("selector", "paper", k="all").select(poses, times, distances, dtw)
    assert three.reference == pair.reference == every.reference
    to_reference = distances[pair.reference].sum(axis=1)
    to_reference[pair.reference] = np.inf
    assert three.partners == tuple(int(j) for j in np.argsort(to_reference)[:2])
    assert three.partners[0] == pair.partners[0] and len(every.partners) == 4
    # the pair is aligned as the paper does: on the common path its steps are the paper's, some repeated
    # where the third demonstration takes more steps at one reference sample
    kept = np.concatenate([[True], np.any(np.diff(three.path, axis=0) != 0, axis=1)])
    np.testing.assert_array_equal(three.path[kept], pair.path)
    np.testing.assert_array_equal(three.aligned[:2, kept], pair.aligned)
    assert three.aligned.shape == (3, len(three.path), 7) and len(three.path) >= len(pair.path)
    assert every.aligned.shape[0] == 5
    np.testing.assert_allclose(np.linalg.norm(three.aligned[2, :, 3:], axis=1), 1.0)
    # the third follows the reference: closer to it, sample by sample, than an unaligned resampling would be
    ref = three.aligned[0, :, :3]
    third = poses[three.partners[1]][:, :3]
    naive = third[np.linspace(0, len(third) - 1, len(ref)).astype(int)]
    assert np.linalg.norm(three.aligned[2, :, :3] - ref, axis=1).mean() <= np.linalg.norm(naive - ref, axis=1).mean()


def test_a_k_below_two_is_refused():
    with pytest.raises(ParameterError, match=r"The 'k' parameter of PaperSelector must be an int in \[2, inf\)"):
        lfd.create("selector", "paper", k=1)
