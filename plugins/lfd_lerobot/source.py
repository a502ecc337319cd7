"""The ``lerobot`` source: the episodes of a LeRobot dataset (v3.0 layout) as recordings.

Each episode becomes one recording; ``observation.state`` must name each arm's pose and
gripper (``left.x`` ... ``left.qw``, ``left.gripper``: the layout lfd exports, see
:mod:`lfd.io.lerobot`). Datasets lfd exported keep their recordings' names, teachers and
perceived objects (``meta/lfd.json``), so that they learn into a stored task again.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, ClassVar

from lfd.errors import DataError
from lfd.stages import Source
from lfd.types import Recording


class LerobotSource(Source):
    """Recordings from a LeRobot dataset.

    Parameters
    ----------
    path : str
        The dataset's root folder (with ``meta/info.json``).
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"path": [str, os.PathLike]}

    def __init__(self, path: str = "???") -> None:
        self.path = path

    def load(self, *, seed: int = 0, start: int = 0) -> list[Recording]:
        """Read every episode (``seed`` and ``start`` are unused)."""
        from lfd.checks import check_recordings
        from lfd.io.lerobot import read_dataset

        self.validate_params()
        root = Path(self.path)
        if not root.is_dir():
            raise DataError(
                f"source=lerobot needs a dataset folder: expected a folder with meta/info.json, received "
                f"{str(root)!r}, which is not a folder. Set source.path=<dataset root>."
            )
        recordings = read_dataset(root)
        check_recordings(recordings)
        return recordings
