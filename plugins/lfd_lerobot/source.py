"""The ``lerobot`` source: the episodes of a LeRobot dataset (v3.0 layout) as recordings.

Each episode becomes one recording; ``observation.state`` must name each arm's pose and
gripper (``left.x`` ... ``left.qw``, ``left.gripper``: the layout lfd exports, see
:mod:`lfd.io.lerobot`), or ``state_names`` maps its names to those (a dataset written with
LeRobot's own ``LeRobotDataset.create`` / ``add_frame`` / ``save_episode``;
:mod:`lfd.io.lerobot_read`). Datasets lfd exported keep their recordings' names, teachers
and perceived objects (``meta/lfd.json``), so that they learn into a stored task again;
other datasets take their objects from a sidecar file (``objects``, or
``<dataset>.objects.yaml|yml|json`` beside the dataset folder, or ``objects.yaml|yml|json``
inside it; :mod:`lfd.io.sidecar`), as ``source=files`` and ``source=mcap`` do.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

from lfd.errors import DataError
from lfd.params import Interval, Options
from lfd.stages import Source
from lfd.types import Recording


class LerobotSource(Source):
    """Recordings from a LeRobot dataset.

    Parameters
    ----------
    path : str
        The dataset's root folder (with ``meta/info.json``).
    objects : str, optional
        A sidecar file (JSON or YAML) of the objects every episode saw; None: the one found beside or inside
        the dataset, if any. Episodes with objects of their own (``meta/lfd.json``) keep them.
    state_names : dict or list of str, optional
        ``{name in the dataset: lfd name}`` (lfd names: ``left.x`` ... ``left.qw``, ``left.gripper``, and
        ``right.*``), or one lfd name per ``observation.state`` dimension, in order. None: the names must be lfd's.
    gripper_threshold : float, default 0.5
        The gripper is gripping while its value is beyond it (lfd's exports write 1.0 and 0.0).
    gripper_closed : {"above", "below"}, default "above"
        Which side of the threshold is gripping ("below" for a dataset whose gripper reads 1 when open).
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str, os.PathLike],
        "objects": [str, os.PathLike, None],
        "state_names": [dict, list, None],
        "gripper_threshold": [Interval(float, -1e9, 1e9)],  # finite (NaN and inf compare false)
        "gripper_closed": [Options(("above", "below"))],
    }

    def __init__(
        self,
        path: str = "???",
        objects: str | None = None,
        state_names: Any = None,
        gripper_threshold: float = 0.5,
        gripper_closed: str = "above",
    ) -> None:
        self.path = path
        self.objects = objects
        self.state_names = state_names
        self.gripper_threshold = gripper_threshold
        self.gripper_closed = gripper_closed

    def load(
        self, *, seed: int = 0, start: int = 0, progress: Callable[[int, int], None] | None = None
    ) -> list[Recording]:
        """Read every episode (``seed``, ``start`` and ``progress`` are unused)."""
        from lfd.checks import check_recordings
        from lfd.io.lerobot import read_dataset
        from lfd.io.sidecar import read_objects, sidecar_for

        self.validate_params()
        root = Path(self.path)
        if not root.is_dir():
            raise DataError(
                f"source=lerobot needs a dataset folder: expected a folder with meta/info.json, received "
                f"{str(root)!r}, which is not a folder. Set source.path=<dataset root>."
            )
        recordings = read_dataset(root, self.state_names, float(self.gripper_threshold), self.gripper_closed)
        sidecar = Path(self.objects) if self.objects else sidecar_for(root)
        if sidecar is not None and any(not r.objects for r in recordings):
            seen = read_objects(sidecar)
            recordings = [
                r if r.objects else dataclasses.replace(r, objects=seen, meta={**r.meta, "objects_file": str(sidecar)})
                for r in recordings
            ]
        check_recordings(recordings)
        return recordings
