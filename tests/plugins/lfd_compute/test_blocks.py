"""The block layout and the blockwise reduction (paper eq. 1-2)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lfd.errors import DataError, ParameterError, PluginError
from lfd_compute.blocks import as_series, blockwise_similarity, iter_blocks, partial_similarity, place_block


@pytest.mark.parametrize("n, block_size", [(0, 3), (1, 1), (7, 3), (9, 3), (10, 64), (13, 4)])
def test_blocks_cover_each_upper_pair_exactly_once(n, block_size):
    seen = np.zeros((n, n), int)
    for r0, r1, c0, c1 in iter_blocks(n, block_size):
        assert 0 <= r0 < r1 <= n and 0 <= c0 < c1 <= n and c0 >= r0
        assert r1 - r0 <= block_size and c1 - c0 <= block_size
        seen[r0:r1, c0:c1] += 1
    upper = np.triu(np.ones((n, n), int))
    np.testing.assert_array_equal(np.triu(seen), upper)
    # off-diagonal blocks never reach below the diagonal
    assert np.tril(seen, -1).sum() == sum(
        (r1 - r0) * (r1 - r0 - 1) // 2 for r0, r1, c0, _ in iter_blocks(n, block_size) if r0 == c0
    )


@pytest.mark.parametrize(
    "n, block_size, match",
    [
        (-1, 4, r"number of series as an int >= 0\. Got n=-1"),
        (3.0, 4, r"number of series as an int >= 0\. Got n=3\.0"),
        (5, 0, r"block_size as an int >= 1 \(series per block side\)\. Got 0"),
        (5, True, r"block_size as an int >= 1 .* Got True"),
    ],
)
def test_iter_blocks_rejects_bad_arguments(n, block_size, match):
    with pytest.raises(ParameterError, match=match):
        iter_blocks(n, block_size)


def test_partial_similarity_sums_rows_or_columns_over_chosen_dims():
    block = np.random.default_rng(0).random((3, 5, 7))
    np.testing.assert_allclose(partial_similarity(block), block.sum(axis=(1, 2)))
    np.testing.assert_allclose(partial_similarity(block, rows=False), block.sum(axis=(0, 2)))
    np.testing.assert_allclose(partial_similarity(block, True, dims=[0, 1, 2]), block[:, :, :3].sum(axis=(1, 2)))
    with pytest.raises(DataError, match=r"block of shape \(3, 5\): expected \(R, C, D\)"):
        partial_similarity(block[:, :, 0])


@pytest.mark.parametrize("dims", [None, [0, 1, 2]])
def test_blockwise_similarity_equals_sum_of_full_matrix(toy_dtw, series, dims):
    full = toy_dtw.pairwise(series)
    expected = (full if dims is None else full[:, :, dims]).sum(axis=(1, 2))  # paper eq. 1-2
    reports = []
    got = blockwise_similarity(toy_dtw, series, block_size=4, dims=dims, progress=lambda d, t: reports.append((d, t)))
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert reports == [(k, 10) for k in range(1, 11)]  # 13 series, blocks of 4 -> 4 * 5 / 2 blocks


def test_as_series_explains_bad_input(series):
    with pytest.raises(DataError, match=r"received no series: expected at least one \(n_i, D\) array"):
        as_series([])
    with pytest.raises(DataError, match=r"series 1 of shape \(5,\): expected a 2-D \(n_i, D\) array"):
        as_series([series[0], np.zeros(5)])
    with pytest.raises(
        DataError,
        match=r"expected the same D for every series, received D=7 for series 0 "
        r"and D=3 for series 2",
    ):
        as_series([series[0], series[1], series[2][:, :3]])


def test_place_block_rejects_wrong_shape_naming_the_backend(toy_dtw):
    out = np.zeros((6, 6, 7))
    with pytest.raises(
        PluginError,
        match=r"ToyDTW returned a block of shape \(3, 2, 7\) for rows 0:2 and "
        r"columns 3:5: expected \(2, 2, 7\) \(rows, columns, dimensions\)\. "
        r"Fix its pairwise_block",
    ):
        place_block(out, (0, 2, 3, 5), np.zeros((3, 2, 7)), toy_dtw)


def test_place_block_mirrors_off_diagonal_blocks(toy_dtw):
    out = np.zeros((5, 5, 2))
    block = np.arange(2 * 3 * 2, dtype=float).reshape(2, 3, 2) + 1
    place_block(out, (0, 2, 2, 5), block, toy_dtw)
    for (i, j), d in itertools.product(itertools.product(range(2), range(2, 5)), range(2)):
        assert out[i, j, d] == out[j, i, d] == block[i, j - 2, d]
