"""Content checks on recordings, with errors that name the recording and the sample.

:func:`check_recordings` is what every source calls on what it loaded and what
the pipeline calls before learning. Nothing here repairs data silently: the
only repair (sign-continuity of quaternions) is not a repair of wrong data but
a choice between two equal representations.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd.errors import DataError
from lfd.types import ArmStream, Recording

MIN_SAMPLES = 5
QUATERNION_NORM_TOLERANCE = 0.05


def check_stream(stream: ArmStream, where: str) -> None:
    """Raise :class:`DataError` when an arm stream cannot be learned from.

    Parameters
    ----------
    stream : ArmStream
    where : str
        ``"recording 'x.csv', arm 'left'"``: goes into the message.
    """
    n = len(stream)
    if n < MIN_SAMPLES:
        raise DataError(
            f"{where} is too short: expected at least {MIN_SAMPLES} samples, received {n}. "
            "Remove it or record a longer demonstration."
        )
    for field_name, values in (("t", stream.t), ("pose", stream.pose)):
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise DataError(
                f"{where} has a non-finite value (NaN or inf) in {field_name!r} at sample {row}: "
                f"expected finite numbers, received {values[row].tolist()}. "
                "Drop or interpolate the broken samples before loading."
            )
    steps = np.diff(stream.t)
    if (steps <= 0).any():
        row = int(np.argmax(steps <= 0)) + 1
        raise DataError(
            f"{where} has non-monotonic time at sample {row}: expected strictly increasing t, "
            f"received t[{row - 1}]={stream.t[row - 1]:.6g} then t[{row}]={stream.t[row]:.6g}. "
            "Sort the samples by time and remove duplicates."
        )
    norms = np.linalg.norm(stream.pose[:, 3:], axis=1)
    off = np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE
    if off.any():
        row = int(np.argmax(off))
        raise DataError(
            f"{where} has a broken quaternion at sample {row}: expected a unit quaternion "
            f"(norm within {QUATERNION_NORM_TOLERANCE} of 1), received norm {norms[row]:.4g} "
            f"({stream.pose[row, 3:].tolist()}). Check the quaternion columns and their order "
            "(lfd expects qx, qy, qz, qw; set the source's quaternion option for w-first data)."
        )


def check_recordings(recordings: Sequence[Recording]) -> None:
    """Check every arm stream of every recording (see :func:`check_stream`)."""
    for rec in recordings:
        for arm, stream in rec.arms.items():
            check_stream(stream, f"Recording {rec.name!r}, arm {arm!r},")


def streams_for_arm(recordings: Sequence[Recording], arm: str, minimum: int = 2) -> list[ArmStream]:
    """The arm's stream from every recording that has it; at least ``minimum`` of them."""
    streams = [r.arms[arm] for r in recordings if arm in r.arms]
    if len(streams) < minimum:
        names = [r.name for r in recordings if arm in r.arms]
        raise DataError(
            f"Too few demonstrations for arm {arm!r}: expected at least {minimum}, received "
            f"{len(streams)} ({names}). Record more demonstrations (python -m lfd stage=acquire) "
            "or point source.path at a folder with more recordings."
        )
    return streams
