"""The run log's JSON MCAP beside foxglove-sdk's protobuf MCAP, for the same messages: size and write time.

Run from the repository root (needs the extra ``lfd[live]``)::

    python -m tests.bench.bench_foxglove_sdk RUN_DIR/run.mcap [--rounds 3]

Reads the ``foxglove.PoseInFrame``, ``foxglove.FrameTransform(s)`` and ``foxglove.Log`` messages
of a run log written by ``python -m lfd`` and writes them again, in one process, side by side:
with lfd's writer (JSON, zstd chunks) and with foxglove-sdk's MCAP writer and typed channels
(protobuf). Prints both files' sizes and the best write time of ``--rounds``, and the ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from lfd.io.mcap import JsonMcapWriter, iter_json
from tests.bench.bench_correct import cpu

SCHEMAS = ("foxglove.PoseInFrame", "foxglove.FrameTransform", "foxglove.FrameTransforms", "foxglove.Log")


def read(path: Path) -> list[tuple[str, str, int, dict[str, Any]]]:
    """(topic, schema, log time ns, message) of the Foxglove-schema messages of ``path``."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    schema_of = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    topics = [t for t, s in schema_of.items() if s in SCHEMAS]
    return [(topic, schema_of[topic], ns, msg) for topic, ns, msg in iter_json(path, topics)]


def write_json(messages: list[tuple[str, str, int, dict[str, Any]]], out: Path) -> float:
    start = time.perf_counter()
    with open(out, "wb") as f:
        writer = JsonMcapWriter(f)
        for topic, schema, ns, msg in messages:
            writer.write(topic, schema, ns / 1e9, msg)
        writer.finish()
    return time.perf_counter() - start


def _sdk_message(schema: str, msg: dict[str, Any]) -> Any:
    from foxglove import messages as m

    def stamp(s: dict[str, int]) -> Any:
        return m.Timestamp(sec=int(s["sec"]), nsec=int(s["nsec"]))

    def transform(t: dict[str, Any]) -> Any:
        return m.FrameTransform(
            timestamp=stamp(t["timestamp"]),
            parent_frame_id=t["parent_frame_id"],
            child_frame_id=t["child_frame_id"],
            translation=m.Vector3(**t["translation"]),
            rotation=m.Quaternion(**t["rotation"]),
        )

    if schema == "foxglove.PoseInFrame":
        p = msg["pose"]
        pose = m.Pose(position=m.Vector3(**p["position"]), orientation=m.Quaternion(**p["orientation"]))
        return m.PoseInFrame(timestamp=stamp(msg["timestamp"]), frame_id=msg["frame_id"], pose=pose)
    if schema == "foxglove.FrameTransform":
        return transform(msg)
    if schema == "foxglove.FrameTransforms":
        return m.FrameTransforms(transforms=[transform(t) for t in msg["transforms"]])
    return m.Log(
        timestamp=stamp(msg["timestamp"]),
        level=[m.LogLevel.Unknown, m.LogLevel.Debug, m.LogLevel.Info, m.LogLevel.Warning, m.LogLevel.Error][
            min(int(msg["level"]), 4)
        ],
        message=msg["message"],
        name=msg.get("name", ""),
        file=msg.get("file", ""),
        line=int(msg.get("line", 0)),
    )


def write_sdk(messages: list[tuple[str, str, int, dict[str, Any]]], out: Path) -> float:
    import foxglove
    from foxglove import channels as c

    kinds = {
        "foxglove.PoseInFrame": c.PoseInFrameChannel,
        "foxglove.FrameTransform": c.FrameTransformChannel,
        "foxglove.FrameTransforms": c.FrameTransformsChannel,
        "foxglove.Log": c.LogChannel,
    }
    context = foxglove.Context()
    start = time.perf_counter()  # building the message objects counts, as building the dicts does for JSON
    converted = [(topic, schema, ns, _sdk_message(schema, msg)) for topic, schema, ns, msg in messages]
    with foxglove.open_mcap(out, allow_overwrite=True, context=context):
        opened: dict[str, Any] = {}
        for topic, schema, ns, msg in converted:
            if topic not in opened:
                opened[topic] = kinds[schema](topic, context=context)
            opened[topic].log(msg, log_time=ns)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_log", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    messages = read(args.run_log)
    with tempfile.TemporaryDirectory() as tmp:
        json_path, sdk_path = Path(tmp) / "json.mcap", Path(tmp) / "sdk.mcap"
        json_s = min(write_json(messages, json_path) for _ in range(args.rounds))
        sdk_s = min(write_sdk(messages, sdk_path) for _ in range(args.rounds))
        json_b, sdk_b = json_path.stat().st_size, sdk_path.stat().st_size
    print(f"{len(messages)} messages ({', '.join(SCHEMAS)}) of {args.run_log}; CPU: {cpu()}")
    print(f"| writer | file bytes | write s (best of {args.rounds}) |")
    print("|---|---|---|")
    print(f"| lfd JSON (zstd chunks) | {json_b} | {json_s:.3f} |")
    print(f"| foxglove-sdk protobuf | {sdk_b} | {sdk_s:.3f} |")
    print(f"| sdk / JSON | {sdk_b / json_b:.2f} | {sdk_s / json_s:.2f} |")


if __name__ == "__main__":
    main()
