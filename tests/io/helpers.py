"""Test helpers: seeded synthetic recordings, reading MCAP files back, JSON Schema checks (jsonschema)."""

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


def conforms(value: Any, schema: dict[str, Any]) -> list[str]:
    """Problems of ``value`` against the JSON Schema ``schema`` (``jsonschema``'s full validation), one per line."""
    import jsonschema

    validator = jsonschema.validators.validator_for(schema)(schema)
    return [f"$.{'.'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(value)]


def published_schema(name: str) -> dict[str, Any]:
    """Foxglove's own JSON Schema of ``name`` (``foxglove.SceneUpdate``, ...), as shipped in lfd/io/foxglove_schemas."""
    return json.loads((Path(__file__).parents[2] / "lfd" / "io" / "foxglove_schemas" / f"{name}.json").read_text())


def foxglove_problems(path: Path) -> tuple[set[str], list[str]]:
    """Every ``foxglove.*`` message of the MCAP file ``path`` checked against Foxglove's published schema.

    Returns the schema names seen and the problems: an embedded schema that is not Foxglove's, or a
    message that does not validate (topic, log time and what is wrong).
    """
    import jsonschema
    from mcap.reader import make_reader

    seen: set[str] = set()
    problems: list[str] = []
    validators: dict[str, Any] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if not schema.name.startswith("foxglove."):
                continue
            if schema.name not in validators:
                published = published_schema(schema.name)
                if json.loads(schema.data) != published:
                    problems.append(f"{channel.topic}: the embedded {schema.name} schema is not Foxglove's")
                validators[schema.name] = jsonschema.validators.validator_for(published)(published)
            seen.add(schema.name)
            for error in validators[schema.name].iter_errors(json.loads(message.data)):
                where = ".".join(map(str, error.absolute_path))
                problems.append(f"{channel.topic} @{message.log_time}: {where}: {error.message}")
    return seen, problems


def saved_recording(tmp_path: Path, seed: int = 7) -> Path:
    """A 200-sample recording of ``make_recording(seed)`` saved as ``tmp_path/recs/take.mcap``."""
    from lfd.io.recordings import save_recording

    folder = tmp_path / "recs"
    folder.mkdir()
    return save_recording(make_recording(seed, n=200), folder / "take.mcap")
