"""Recordings as a LeRobot dataset (the v3.0 layout) and back, so that lfd and LeRobot share demonstrations.

Written (``stage=export export.format=lerobot``, from the recordings store)::

    <root>/meta/info.json                        codebase_version "v3.0", fps, features, totals, paths
    <root>/meta/tasks.parquet                    task_index, task
    <root>/meta/episodes/chunk-000/file-000.parquet   one row per episode: index ranges, length, tasks,
                                                 and its statistics (stats/<feature>/<stat>)
    <root>/meta/stats.json                       every feature's min, max, mean, std, count, q01 ... q99
    <root>/meta/lfd.json                         lfd's own: per episode its name, teacher and objects
    <root>/data/chunk-000/file-000.parquet       one row per frame

Frames are at one rate (``fps``, default the recordings' median rate; each recording is
resampled onto it: positions and joints linearly, quaternions by normalised lerp, the
gripper held). ``observation.state`` is, per arm in order, ``x, y, z, qx, qy, qz, qw,
gripper`` (float32); ``action`` is the next frame's state (the last frame repeats
itself), as LeRobot's teleoperation datasets store commanded poses;
``observation.joints.<arm>`` holds the joint angles where the recordings have them.
:func:`read_dataset` reads such a dataset back into recordings: lfd's, or one LeRobot wrote
(``LeRobotDataset.create`` / ``add_frame`` / ``save_episode``) whose state names are lfd's or
are mapped to them (``state_names``; :mod:`lfd.io.lerobot_read`).
Parquet is read and written with pyarrow (the ``lerobot`` extra).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError, LfdError, StageUnavailableError
from lfd.io.jsonable import dumps
from lfd.io.lerobot_stats import dataset_stats, flat_episode_stats
from lfd.types import ArmStream, Recording

StateNames = dict[str, str] | Sequence[str] | None

__all__ = ["CODEBASE_VERSION", "DATA_PATH", "state_names", "write_dataset", "read_dataset"]

CODEBASE_VERSION = "v3.0"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
_STATE = ["x", "y", "z", "qx", "qy", "qz", "qw", "gripper"]


def _pyarrow() -> Any:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise StageUnavailableError(
            f"LeRobot datasets are parquet files, read and written with pyarrow: expected it to be importable, "
            f"received ImportError ({exc}). Install the LeRobot extra: pip install 'lfd[lerobot]'."
        ) from exc
    return pa, pq


def state_names(arms: Sequence[str]) -> list[str]:
    """``left.x, left.y, ..., left.gripper, right.x, ...``: the order of ``observation.state``."""
    return [f"{arm}.{n}" for arm in arms for n in _STATE]


def _resample(stream: ArmStream, t: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """The stream's state (k, 8) and joints (k, j) at the times ``t``."""
    pose = np.stack([np.interp(t, stream.t, stream.pose[:, d]) for d in range(7)], axis=1)
    pose[:, 3:] = quat.normalize(pose[:, 3:])
    idx = np.clip(np.searchsorted(stream.t, t, side="right") - 1, 0, len(stream.t) - 1)
    state = np.column_stack([pose, stream.gripper[idx].astype(float)])
    joints = None
    if stream.joints is not None:
        joints = np.stack([np.interp(t, stream.t, stream.joints[:, j]) for j in range(stream.joints.shape[1])], 1)
    return state, joints


def _tasks_table(pa: Any, task: str) -> Any:
    """``meta/tasks.parquet``: ``task_index`` by task, the task string being the (pandas) index, as LeRobot reads it."""
    columns = [
        {
            "name": "task_index",
            "field_name": "task_index",
            "pandas_type": "int64",
            "numpy_type": "int64",
            "metadata": None,
        },
        {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None},
    ]
    pandas = {"index_columns": ["task"], "column_indexes": [], "columns": columns, "pandas_version": "2.2.0"}
    table = pa.table({"task_index": pa.array([0], pa.int64()), "task": pa.array([task], pa.string())})
    return table.replace_schema_metadata({"pandas": json.dumps(pandas)})


def write_dataset(
    recordings: Sequence[Recording], root: Path, fps: float | None = None, task: str = "", robot_type: str = "lfd"
) -> Path:
    """Write ``recordings`` as a LeRobot v3.0 dataset at ``root`` (see the module docstring); return ``root``."""
    pa, pq = _pyarrow()
    if not recordings:
        raise DataError("No recordings to export as a LeRobot dataset: expected at least one, received 0.")
    arms = [a for a in ("left", "right") if any(a in r.arms for r in recordings)]
    missing = [r.name for r in recordings if set(arms) - set(r.arms)]
    if missing:
        raise DataError(
            f"A LeRobot dataset has one state layout for every episode: expected every recording to have the arms "
            f"{arms}, received recordings without some: {missing}. Export them separately."
        )
    if fps is None:
        fps = float(np.median([1.0 / np.median(np.diff(r.arms[arms[0]].t)) for r in recordings]))
    fps = float(round(fps))
    columns: dict[str, list] = {
        k: []
        for k in ("observation.state", "action", "timestamp", "frame_index", "episode_index", "index", "task_index")
    }
    joints_by_arm: dict[str, list] = {}
    episodes: list[dict[str, Any]] = []
    lfd_meta: list[dict[str, Any]] = []
    index = 0
    for e, rec in enumerate(recordings):
        end = min(float(rec.arms[a].t[-1]) for a in arms)
        t = np.arange(0.0, end + 0.5 / fps, 1.0 / fps)
        parts = [_resample(rec.arms[a], t) for a in arms]
        state = np.concatenate([p[0] for p in parts], axis=1).astype(np.float32)
        action = np.vstack([state[1:], state[-1:]])
        n = len(t)
        columns["observation.state"] += list(state)
        columns["action"] += list(action)
        columns["timestamp"] += (t.astype(np.float32)).tolist()
        columns["frame_index"] += list(range(n))
        columns["episode_index"] += [e] * n
        columns["index"] += list(range(index, index + n))
        columns["task_index"] += [0] * n
        for a, (_, joints) in zip(arms, parts):
            if joints is not None:
                joints_by_arm.setdefault(a, []).extend(joints.astype(np.float32))
        episodes.append(
            {
                "episode_index": e,
                "tasks": [task or "demonstration"],
                "length": n,
                "data/chunk_index": 0,
                "data/file_index": 0,
                "dataset_from_index": index,
                "dataset_to_index": index + n,
                "meta/episodes/chunk_index": 0,
                "meta/episodes/file_index": 0,
            }
        )
        objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in rec.objects]
        lfd_meta.append({"name": rec.name, "teacher": rec.teacher, "meta": rec.meta, "objects": objects})
        index += n
    dim = len(state_names(arms))
    features: dict[str, Any] = {
        "observation.state": {"dtype": "float32", "shape": [dim], "names": state_names(arms)},
        "action": {"dtype": "float32", "shape": [dim], "names": state_names(arms)},
        "timestamp": {"dtype": "float32", "shape": [1], "names": None},
        "frame_index": {"dtype": "int64", "shape": [1], "names": None},
        "episode_index": {"dtype": "int64", "shape": [1], "names": None},
        "index": {"dtype": "int64", "shape": [1], "names": None},
        "task_index": {"dtype": "int64", "shape": [1], "names": None},
    }
    table: dict[str, Any] = {k: v for k, v in columns.items()}
    if len(joints_by_arm) == len(arms) and all(len(v) == index for v in joints_by_arm.values()):
        for a, rows in joints_by_arm.items():
            table[f"observation.joints.{a}"] = rows
            features[f"observation.joints.{a}"] = {"dtype": "float32", "shape": [len(rows[0])], "names": None}
    stored = {  # each column as its parquet type holds it: the statistics are of what is stored, as LeRobot's
        key: np.asarray(values, np.float32 if features[key]["dtype"] == "float32" else np.int64)
        for key, values in table.items()
    }
    for row in episodes:  # each episode's statistics in its meta/episodes row, as LeRobot's save_episode writes them
        span = slice(int(row["dataset_from_index"]), int(row["dataset_to_index"]))
        row.update(flat_episode_stats(dataset_stats(stored, span)))
    arrays = {}
    for key, values in table.items():
        if features[key]["shape"] != [1]:
            arrays[key] = pa.array([np.asarray(v, np.float32).tolist() for v in values], pa.list_(pa.float32()))
        else:
            arrays[key] = pa.array(values, pa.float32() if features[key]["dtype"] == "float32" else pa.int64())
    data = root / DATA_PATH.format(chunk_index=0, file_index=0)
    data.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(arrays), data)
    eps = root / EPISODES_PATH.format(chunk_index=0, file_index=0)
    eps.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(episodes), eps)
    pq.write_table(_tasks_table(pa, task or "demonstration"), root / "meta" / "tasks.parquet")
    stats = dataset_stats(stored)
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": len(recordings),
        "total_frames": index,
        "total_tasks": 1,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": int(fps),
        "splits": {"train": f"0:{len(recordings)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features,
    }
    (root / "meta" / "info.json").write_text(dumps(info, indent=2))
    (root / "meta" / "stats.json").write_text(dumps(stats))
    (root / "meta" / "lfd.json").write_text(dumps({"episodes": lfd_meta}))
    return root


def read_dataset(
    root: Path, state_names: StateNames = None, gripper_threshold: float = 0.5, gripper_closed: str = "above"
) -> list[Recording]:
    """The episodes of a LeRobot v3.0 dataset at ``root`` as recordings (see :mod:`lfd.io.lerobot_read`).

    Parameters
    ----------
    root : Path
        The dataset's folder (``meta/info.json``).
    state_names : dict or list of str, optional
        ``{dataset name: lfd name}`` for the state's names that are not lfd's (``left.x``, ...,
        ``left.gripper``), or one lfd name per state dimension, in order.
    gripper_threshold, gripper_closed : float, {"above", "below"}
        Gripping while the gripper value is above (or below) the threshold.

    Raises
    ------
    DataError
        No ``meta/info.json``, another codebase version, a state without the arms' pose names,
        a damaged table, or episodes that their data files do not hold.
    """
    from lfd.io.bounded import read_json
    from lfd.io.lerobot_read import read_episodes

    info_path = root / "meta" / "info.json"
    if not info_path.is_file():
        raise DataError(
            f"{str(root)!r} is not a LeRobot dataset: expected meta/info.json (a file), received a folder without "
            "it. Point source.path at the dataset's root folder."
        )
    info = read_json(info_path, "LeRobot dataset info")  # bounded: size, nesting, integers
    if not isinstance(info, dict) or not isinstance(info.get("features"), dict):
        raise DataError(
            f"LeRobot dataset info {str(info_path)!r} is damaged: expected a JSON object with a 'features' object, "
            f"received {type(info).__name__}{' without features' if isinstance(info, dict) else ''}. "
            "Export the dataset again, or restore meta/info.json."
        )
    try:
        return read_episodes(root, info, state_names, (float(gripper_threshold), gripper_closed))
    except LfdError:  # said already, with its own message
        raise
    except Exception as exc:
        if type(exc).__module__.startswith("pyarrow"):  # a parquet file that is not one
            raise DataError(
                f"LeRobot dataset {str(root)!r} has a data file pyarrow cannot read: {type(exc).__name__}: "
                f"{str(exc)[:200]}. Export the dataset again."
            ) from exc
        if isinstance(exc, (KeyError, TypeError, ValueError, IndexError, AttributeError, OSError)):
            raise DataError(  # a table without a column, an lfd.json of another shape
                f"LeRobot dataset {str(root)!r} is damaged: expected the tables and meta/lfd.json that its "
                f"meta/info.json describes, received {type(exc).__name__}: {str(exc)[:200]}. Export the dataset again."
            ) from exc
        raise
