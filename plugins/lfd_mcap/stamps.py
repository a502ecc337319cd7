"""The time checks of a ROS 2 bag: what is never silently learned as something else.

Each check names the bag, the topic (or the files) and the time, and says how to fix it:
splits that overlap or come out of order, a split with a gap, stamps that go back,
messages recorded twice, and clock jumps (a stamp step far beyond the topic's rate, or
``header.stamp`` leaping against the log time).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lfd.errors import DataError

__all__ = ["GAP_S", "check_splits", "check_series"]

#: A step between two messages longer than this, and than 50 of the topic's median steps, is a jump (or a gap).
GAP_S = 1.0


def _limit(dt: np.ndarray) -> float:
    positive = dt[dt > 0]
    return max(GAP_S, 50.0 * float(np.median(positive))) if len(positive) else GAP_S


def check_splits(where: str, files: Sequence[Path], spans: Sequence[tuple[float, float]], steps: np.ndarray) -> None:
    """Consecutive files of one bag must follow each other in time, without overlap and without a gap.

    ``spans`` are the files' (first, last) log times in seconds; ``steps`` the pose topic's time steps.
    """
    limit = _limit(steps) if len(steps) else GAP_S
    for (a, (a0, a1)), (b, (b0, b1)) in zip(zip(files, spans), zip(files[1:], spans[1:])):
        if b0 < a1:
            order = "out of order" if b1 <= a0 else "overlap"
            raise DataError(
                f"ROS 2 bag {where!r}: its split files {order}: {a.name} runs {a0:.3f}-{a1:.3f} s and the next, "
                f"{b.name}, starts at {b0:.3f} s (log time). Expected each split to start after the previous one "
                "ends. Keep only the files of one recording in the bag (ros2 bag record writes <name>_0.mcap, "
                "<name>_1.mcap, ... in order), or fix metadata.yaml's relative_file_paths."
            )
        if b0 - a1 > limit:
            raise DataError(
                f"ROS 2 bag {where!r}: a gap of {b0 - a1:.3f} s between the split files {a.name} (ends at "
                f"{a1:.3f} s) and {b.name} (starts at {b0:.3f} s): expected the splits of one recording to follow "
                f"each other (at most {limit:.2f} s apart). A file of the split is missing: add it, or learn from "
                "the parts as separate recordings."
            )


def check_series(where: str, topic: str, t: np.ndarray, values: np.ndarray, log_s: np.ndarray | None = None) -> None:
    """A pose topic's times ``t`` (n,) must increase, without duplicates or jumps (``values`` (n, d)).

    ``log_s``, when the times are ``header.stamp``, are the log times: a stamp that leaps against them is a jump.
    """
    if len(t) < 2:
        return
    dt = np.diff(t)
    same = np.flatnonzero(dt == 0)
    if len(same):
        i = int(same[0])
        twice = bool(np.array_equal(values[i], values[i + 1]))
        raise DataError(
            f"ROS 2 bag {where!r}: topic {topic!r} has "
            + ("the same message twice" if twice else "two messages with one stamp")
            + f" at t = {t[i]:.6f} s (messages {i} and {i + 1}): expected one message per stamp. "
            + (
                "The bag was recorded twice over, or its splits overlap: re-record it, or drop the duplicates."
                if twice
                else "Check the publisher's clock, or use the log time (source.time=log)."
            )
        )
    back = np.flatnonzero(dt < 0)
    if len(back):
        i = int(back[0])
        raise DataError(
            f"ROS 2 bag {where!r}: the stamps of topic {topic!r} go back from {t[i]:.6f} s to {t[i + 1]:.6f} s "
            f"(messages {i} and {i + 1}): expected increasing header.stamp. Fix the publisher's clock, or use the "
            "log time (source.time=log)."
        )
    limit = _limit(dt)
    jump = np.flatnonzero(dt > limit)
    if len(jump):
        i = int(jump[0])
        raise DataError(
            f"ROS 2 bag {where!r}: topic {topic!r} jumps by {dt[i]:.3f} s at t = {t[i]:.6f} s (messages {i} and "
            f"{i + 1}; the median step is {np.median(dt):.4f} s): expected a steady rate. A clock jump, or a pause "
            "in the recording: cut the bag there (ros2 bag convert), or record it again."
        )
    if log_s is not None and len(log_s) == len(t):
        drift = (t - t[0]) - (log_s - log_s[0])
        step = np.abs(np.diff(drift))
        if step.max() > max(GAP_S, limit):
            i = int(np.argmax(step))
            raise DataError(
                f"ROS 2 bag {where!r}: on topic {topic!r} header.stamp leaps by {step[i]:.3f} s against the log time "
                f"at t = {t[i]:.6f} s: expected the stamps to follow the recorder's clock. The publisher's clock "
                "jumped (NTP, a sim clock reset): use the log time (source.time=log), or record it again."
            )
