"""Reading a LeRobot v3.0 dataset's episodes as recordings: the files ``meta/episodes`` names, the state by name.

- The episodes are the rows of ``meta/episodes/chunk-*/file-*.parquet`` (as LeRobot reads
  them). Each row names its data file (``data/chunk_index``, ``data/file_index``, through
  ``info["data_path"]``) and its frames (``dataset_from_index`` to ``dataset_to_index``, the
  ``index`` column); only those files are read, so a stale or foreign parquet file under
  ``data/`` changes nothing. An episode its file does not hold whole is refused.
- The state is ``observation.state``, whose ``names`` (a list, or LeRobot's older
  ``{"motors": [...]}``) must hold, per arm, ``<arm>.x, <arm>.y, <arm>.z, <arm>.qx, <arm>.qy,
  <arm>.qz, <arm>.qw, <arm>.gripper`` (any order). ``state_names`` maps other names to those:
  ``{"ee_x": "left.x", ...}``, or a list of one lfd name per dimension, in order (for a
  dataset without names); a dimension not mapped is not read. The gripper is gripping while
  its value is above 0.5 (lfd writes 1.0 and 0.0), or as ``source.gripper_threshold`` and
  ``source.gripper_closed`` (``above`` | ``below``) say (a dataset whose gripper is 1 when open).
- Names, teachers and objects come from ``meta/lfd.json`` where lfd wrote one; a dataset
  LeRobot wrote takes its objects from a sidecar (``source.objects``, :mod:`lfd.io.sidecar`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.types import ArmStream, ObjectObservation, Recording

__all__ = ["read_episodes", "lfd_state_names"]

_STATE = ("x", "y", "z", "qx", "qy", "qz", "qw", "gripper")
_ARMS = ("left", "right")
_EPISODE_KEYS = ("episode_index", "data/chunk_index", "data/file_index", "dataset_from_index", "dataset_to_index")


def lfd_state_names() -> list[str]:
    """Every name lfd reads in a state: ``left.x`` ... ``right.gripper``."""
    return [f"{a}.{n}" for a in _ARMS for n in _STATE]


def _names(root: Path, info: dict[str, Any]) -> list[str]:
    feature = info["features"].get("observation.state")
    if not isinstance(feature, dict):
        raise DataError(
            f"LeRobot dataset {str(root)!r} has no observation.state feature: expected the robot's state (the "
            f"end-effector pose and gripper per arm), received the features {sorted(info['features'])[:20]}. "
            "Export a dataset whose observation.state is the end-effector pose."
        )
    names = feature.get("names")
    if isinstance(names, dict) and len(names) == 1:  # LeRobot's older {"motors": [...]}
        names = next(iter(names.values()))
    shape = feature.get("shape") or [0]
    if names is None:
        return [""] * int(shape[0])
    return [str(n) for n in names]


def _mapped(root: Path, names: list[str], state_names: Any) -> list[str]:
    """The state's names in lfd's terms, after ``state_names``."""
    where = f"LeRobot dataset {str(root)!r}"
    known = set(lfd_state_names())
    if state_names is None:
        return names
    if isinstance(state_names, Mapping):
        unknown = [k for k in state_names if k not in names]
        if unknown:
            raise DataError(
                f"{where}: source.state_names maps {unknown}, which observation.state does not name: expected keys "
                f"among its names {names[:24]}. Fix the keys of source.state_names."
            )
        targets = list(state_names.values())
        out = [str(state_names.get(n, n)) for n in names]
    elif isinstance(state_names, Sequence) and not isinstance(state_names, str):
        targets = [str(n) for n in state_names]
        if len(targets) != len(names):
            raise DataError(
                f"{where}: source.state_names lists {len(targets)} names, observation.state has {len(names)} "
                f"dimensions: expected one lfd name per dimension, in order. List {len(names)} names, or map them "
                "by name ({dataset name: lfd name})."
            )
        out = targets
    else:
        raise DataError(
            f"{where}: source.state_names is {type(state_names).__name__}: expected a mapping "
            "{dataset name: lfd name} or a list of lfd names. Fix source.state_names."
        )
    wrong = [t for t in targets if t not in known and t not in ("", None)]
    if wrong:
        raise DataError(
            f"{where}: source.state_names maps to {wrong}, which are not lfd's names: expected names among "
            f"{lfd_state_names()}. Fix the values of source.state_names."
        )
    repeated = sorted({t for t in out if t and out.count(t) > 1})
    if repeated:
        raise DataError(
            f"{where}: after source.state_names the state names {repeated} twice: expected each lfd name once. "
            "Map each dimension to its own name."
        )
    return out


def _arms(root: Path, names: list[str], original: list[str]) -> list[str]:
    arms = [a for a in _ARMS if all(f"{a}.{n}" in names for n in _STATE)]
    if arms:
        return arms
    partial = {
        a: [n for n in _STATE if f"{a}.{n}" not in names] for a in _ARMS if any(f"{a}.{n}" in names for n in _STATE)
    }
    missing = "; ".join(f"{a} lacks {m}" for a, m in partial.items()) or "no arm's pose is named"
    raise DataError(
        f"LeRobot dataset {str(root)!r}: observation.state names {original[:10]}{'...' if len(original) > 10 else ''} "
        f"({missing}): expected the pose and gripper of an arm, e.g. {[f'left.{n}' for n in _STATE]}. Map the "
        "state's names with source.state_names={name in the dataset: lfd name}, e.g. "
        "source.state_names='{ee_x: left.x, ...}'."
    )


def _inside(root: Path, relative: str) -> Path:
    path = root / relative
    try:
        ok = not Path(relative).is_absolute() and path.resolve().is_relative_to(root.resolve())
    except (OSError, RuntimeError):
        ok = False
    if not ok:
        raise DataError(
            f"LeRobot dataset {str(root)!r}: meta/info.json's data_path leads to {relative[:120]!r}, outside the "
            "dataset: expected data files inside its folder (data/chunk-000/file-000.parquet). Fix data_path."
        )
    return path


def _episodes(root: Path, pq: Any) -> list[dict[str, Any]]:
    """The rows of ``meta/episodes`` (the columns lfd needs), ordered by episode index."""
    files = sorted((root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
    if not files:
        raise DataError(
            f"LeRobot dataset {str(root)!r} has no meta/episodes/chunk-*/file-*.parquet: expected the table of its "
            "episodes (LeRobot v3.0 writes it with every save_episode). Export or save the dataset again."
        )
    rows: list[dict[str, Any]] = []
    for f in files:
        table = pq.read_table(f)
        missing = [k for k in _EPISODE_KEYS if k not in table.column_names]
        if missing:
            raise DataError(
                f"LeRobot dataset {str(root)!r}: the episodes table {f.name!r} ({f.parent.name}) has no column(s) "
                f"{missing}: expected {list(_EPISODE_KEYS)}, as LeRobot v3.0 writes them. Export the dataset again."
            )
        rows += table.select(list(_EPISODE_KEYS)).to_pylist()
    return sorted(rows, key=lambda r: int(r["episode_index"]))


def read_episodes(
    root: Path, info: dict[str, Any], state_names: Any = None, gripper: tuple[float, str] = (0.5, "above")
) -> list[Recording]:
    """The episodes of the dataset at ``root`` whose ``meta/info.json`` is ``info`` (see the module docstring).

    ``gripper``: ``(threshold, "above" | "below")``: gripping while the gripper value is above (or below) it.
    """
    from lfd.io.bounded import read_json
    from lfd.io.lerobot import CODEBASE_VERSION, DATA_PATH, _pyarrow

    _, pq = _pyarrow()
    if info.get("codebase_version") != CODEBASE_VERSION:
        raise DataError(
            f"LeRobot dataset {str(root)!r} has codebase_version {info.get('codebase_version')!r}: expected "
            f"{CODEBASE_VERSION!r}. Convert it with LeRobot's convert_dataset_v21_to_v30."
        )
    original = _names(root, info)
    names = _mapped(root, original, state_names)
    arms = _arms(root, names, original)
    template = str(info.get("data_path") or DATA_PATH)
    extra = root / "meta" / "lfd.json"
    episodes_meta = read_json(extra, "LeRobot dataset's lfd metadata")["episodes"] if extra.is_file() else []
    tables: dict[Path, dict[str, Any]] = {}
    out = []
    for ep in _episodes(root, pq):
        e = int(ep["episode_index"])
        path = _inside(
            root, template.format(chunk_index=int(ep["data/chunk_index"]), file_index=int(ep["data/file_index"]))
        )
        if path not in tables:
            if not path.is_file():
                raise DataError(
                    f"LeRobot dataset {str(root)!r}: episode {e} is in {str(path.relative_to(root))!r} "
                    "(meta/episodes), which is not there: expected every data file the episodes name. Copy the "
                    "whole dataset."
                )
            tables[path] = pq.read_table(path).to_pydict()
        table = tables[path]
        lo, hi = int(ep["dataset_from_index"]), int(ep["dataset_to_index"])
        index = np.asarray(table.get("index", []), dtype=np.int64)
        rows = np.flatnonzero((np.asarray(table["episode_index"]) == e) & (index >= lo) & (index < hi))
        if len(rows) != hi - lo:
            raise DataError(
                f"LeRobot dataset {str(root)!r}: episode {e} has {len(rows)} frames in {path.name!r}: expected "
                f"{hi - lo} (index {lo} to {hi}, as meta/episodes says). The data file and the episodes table "
                "disagree: export the dataset again."
            )
        rows = rows[np.argsort(np.asarray(table["frame_index"])[rows])]
        state = np.asarray([table["observation.state"][k] for k in rows], float)
        t = np.asarray(table["timestamp"], float)[rows]
        streams = {}
        for a in arms:
            cols = [names.index(f"{a}.{n}") for n in _STATE]
            joints_key = f"observation.joints.{a}"
            joints = np.asarray([table[joints_key][k] for k in rows], float) if joints_key in table else None
            pose = state[:, cols[:7]]
            pose[:, 3:] = quat.normalize(pose[:, 3:])
            value = state[:, cols[7]]
            closed = value > gripper[0] if gripper[1] == "above" else value < gripper[0]
            streams[a] = ArmStream(t=t - t[0], pose=pose, gripper=closed, joints=joints)
        meta = episodes_meta[e] if e < len(episodes_meta) else {}
        objects = tuple(ObjectObservation(o["name"], o["pose"], o["size"]) for o in meta.get("objects", []))
        out.append(
            Recording(
                arms=streams,
                objects=objects,
                teacher=meta.get("teacher", ""),
                name=meta.get("name") or f"episode_{e:06d}",
                meta={"source": "lerobot", "path": str(root), "episode_index": e},
            )
        )
    return out
