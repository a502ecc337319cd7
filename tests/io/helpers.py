"""Test helpers: seeded synthetic recordings, reading MCAP files back, a minimal JSON Schema check."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from lfd.types import ArmStream, ObjectObservation, Recording


def unit_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def make_recording(seed: int, n: int = 40, name: str = "demo", t0: float = 0.0, joints: bool = True) -> Recording:
    """Two arms (left with joints), two objects, nested meta; every value from ``seed``."""
    rng = np.random.default_rng(seed)
    arms = {}
    for k, arm in enumerate(("left", "right")):
        t = t0 + np.cumsum(rng.uniform(0.005, 0.02, n))
        pose = np.column_stack([rng.normal(size=(n, 3)), unit_quaternions(rng, n)])
        grip = np.zeros(n, bool)
        grip[n // 3 : 2 * n // 3] = True
        arms[arm] = ArmStream(
            t=t, pose=pose, gripper=grip, joints=rng.normal(size=(n, 7)) if joints and k == 0 else None
        )
    objects = tuple(
        ObjectObservation(
            o, np.concatenate([rng.normal(size=3), unit_quaternions(rng, 1)[0]]), rng.uniform(0.02, 0.1, 3)
        )
        for o in ("A", "B")
    )
    meta = {"style": "careful", "mistake": None, "seed": seed, "weights": [0.1, 1 / 3], "nested": {"ok": True}}
    return Recording(arms=arms, objects=objects, teacher=f"teacher-{seed}", name=name, meta=meta)


def read_messages(path: Path) -> dict[str, list[tuple[str, str, int, Any]]]:
    """``{topic: [(schema name, schema encoding, log_time_ns, decoded JSON), ...]}`` read with mcap's reader."""
    from mcap.reader import make_reader

    out: dict[str, list[tuple[str, str, int, Any]]] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert channel.message_encoding == "json"
            out.setdefault(channel.topic, []).append(
                (schema.name, schema.encoding, message.log_time, json.loads(message.data))
            )
    return out


def schema_of(path: Path, name: str) -> dict[str, Any]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return next(json.loads(s.data) for s in summary.schemas.values() if s.name == name)


_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "integer": int, "number": (int, float)}


def conforms(value: Any, schema: dict[str, Any], where: str = "$") -> list[str]:
    """Problems of ``value`` against the subset of JSON Schema lfd uses (type, properties, required, items)."""
    kinds = schema.get("type")
    problems: list[str] = []
    if kinds is not None:
        kinds = kinds if isinstance(kinds, list) else [kinds]
        ok = any(
            isinstance(value, _TYPES[k]) and not (k in ("integer", "number") and isinstance(value, bool)) for k in kinds
        )
        if not ok:
            return [f"{where}: expected {kinds}, got {type(value).__name__}"]
    if isinstance(value, dict):
        problems += [f"{where}.{k}: missing" for k in schema.get("required", []) if k not in value]
        for k, sub in schema.get("properties", {}).items():
            if k in value:
                problems += conforms(value[k], sub, f"{where}.{k}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            problems += conforms(item, schema["items"], f"{where}[{i}]")
    if "minimum" in schema and isinstance(value, (int, float)) and value < schema["minimum"]:
        problems.append(f"{where}: {value} < {schema['minimum']}")
    return problems


def saved_recording(tmp_path: Path, seed: int = 7) -> Path:
    """A 200-sample recording of ``make_recording(seed)`` saved as ``tmp_path/recs/take.mcap``."""
    from lfd.io.recordings import save_recording

    folder = tmp_path / "recs"
    folder.mkdir()
    return save_recording(make_recording(seed, n=200), folder / "take.mcap")
