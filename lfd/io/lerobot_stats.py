"""The statistics a LeRobot v3.0 dataset carries: ``meta/stats.json`` and the per-episode ``stats/...`` columns.

LeRobot's writer computes, for every feature that is not a string (``observation.state``,
``action``, ``timestamp``, ``frame_index``, ``episode_index``, ``index``, ``task_index``, ...),
per dimension: ``min``, ``max``, ``mean``, ``std`` (population), ``count`` (frames, shape
``(1,)``) and the quantiles ``q01``, ``q10``, ``q50``, ``q90``, ``q99`` (which its QUANTILES
and QUANTILE10 normalisations read). A scalar feature's statistics are lists of one value.
Per episode they sit in ``meta/episodes/...parquet`` as flattened columns
``stats/<feature>/<stat>``; the dataset's, aggregated over the episodes, in ``meta/stats.json``.

Here the quantiles are exact (numpy's linear interpolation) where LeRobot estimates them
from 5,000-bin histograms (within a bin width of these), and the dataset's statistics are
computed over all its frames, where LeRobot aggregates its episodes' (the same min, max,
mean, std and count; quantiles it can only bound).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["QUANTILES", "STATS", "feature_stats", "dataset_stats", "flat_episode_stats"]

#: LeRobot's default quantiles, named ``q01`` ... ``q99``
QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
#: the statistics of every feature, in LeRobot's order
STATS = ("min", "max", "mean", "std", "count", *QUANTILES)


def feature_stats(values: np.ndarray) -> dict[str, list[float]]:
    """The statistics (:data:`STATS`) of one feature's frames ``values``, shape (n,) or (n, d), per dimension.

    With fewer than two frames the quantiles are the mean, as LeRobot writes them.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x.reshape(len(x), -1)
    out: dict[str, Any] = {
        "min": x.min(0),
        "max": x.max(0),
        "mean": x.mean(0),
        "std": x.std(0),
        "count": np.array([len(x)]),
    }
    for key, q in QUANTILES.items():
        out[key] = np.quantile(x, q, axis=0) if len(x) >= 2 else out["mean"].copy()
    return {k: np.asarray(v).tolist() for k, v in out.items()}


def dataset_stats(columns: Mapping[str, np.ndarray], rows: np.ndarray | slice | None = None) -> dict[str, dict]:
    """``{feature: statistics}`` of every column (the frames ``rows`` of each, or all of them)."""
    pick = slice(None) if rows is None else rows
    return {key: feature_stats(np.asarray(values)[pick]) for key, values in columns.items()}


def flat_episode_stats(stats: Mapping[str, Mapping[str, list]]) -> dict[str, list]:
    """One episode's statistics as the columns of its ``meta/episodes`` row: ``stats/<feature>/<stat>``."""
    return {f"stats/{key}/{name}": value for key, per in stats.items() for name, value in per.items()}
