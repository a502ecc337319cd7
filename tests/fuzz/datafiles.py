"""Hostile YAML and JSON data files: bag folders' ``metadata.yaml``, objects sidecars, ``scene=files`` JSON.

Three kinds, each read through lfd's public path (``lfd.io.bounded`` underneath):

- ``metadata``: a ROS 2 bag folder (a valid bag file, ``bag_0.mcap``) whose ``metadata.yaml``
  is hostile, read by :func:`lfd.load_recordings` or the ``mcap`` source;
- ``sidecar``: an objects sidecar (``objects.yaml`` / ``.json``) read by
  :func:`lfd.io.sidecar.read_objects`, or beside a CSV recording by ``source=files``;
- ``scene``: a ``scene=files`` JSON scene, read by the ``files`` scene's ``perceive()``.

Hostile: alias bombs (billion laughs, merge keys, recursive aliases), files over the size
limits (20 MB), text that is not UTF-8, 5,000-digit integers in every notation, nesting
100,000 deep, explicit tags, odd structure, byte damage of a valid file; for ``metadata``
the files it lists (``relative_file_paths``, ``files[].path``) with ``../``, absolute
paths, symlinks out of the folder, into the sentinel folder or ``/etc/passwd``; for
sidecars and scenes NaN poses, negative sizes, broken quaternions, 100,000 objects.

Besides the harness's verdicts, every case here has ``allowed=()`` (a reader writes nothing)
and the ``foreign`` bytes of the sentinel's files and ``/etc/passwd``: a message that echoes
them is the ``echoed`` verdict.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from tests.fuzz import Input, Kind, foreign_bytes, mutate_bytes, sentinel
from tests.fuzz.files import valid_recordings

Generator = Callable[[np.random.Generator, Path], Input]
_BIG = 20_000_000  # bytes: the 20 MB metadata.yaml
OBJECT = {"name": "cup", "pose": [0.55, 0.1, 0.8, 0.0, 0.0, 0.0, 1.0], "size": [0.08, 0.08, 0.12]}


# ----------------------------------------------------------------------------------- hostile YAML text
def _bomb(rng: np.random.Generator) -> tuple[str, str]:
    """``(anchors, alias)``: a billion-laughs document's anchors, and the alias that expands them all."""
    levels, width = int(rng.integers(7, 12)), int(rng.integers(6, 11))  # 6**7 = 280,000 nodes and more
    form = int(rng.integers(3))
    lines = [f"b0: &b0 [{', '.join(['lol'] * width)}]"]
    for k in range(1, levels):
        if form == 0:
            lines.append(f"b{k}: &b{k} [{', '.join([f'*b{k - 1}'] * width)}]")
        elif form == 1:  # mappings: every key its own alias
            lines.append(f"b{k}: &b{k} {{{', '.join(f'k{j}: *b{k - 1}' for j in range(width))}}}")
        else:  # merge keys of mappings that hold aliases
            lines.append(f"b{k}: &b{k} {{<<: {{x: *b{k - 1}}}, {', '.join(f'k{j}: *b{k - 1}' for j in range(width))}}}")
    return "\n".join(lines) + "\n", f"*b{levels - 1}"


def _deep(rng: np.random.Generator, depth: int) -> str:
    form = int(rng.integers(4))
    if form == 0:
        return "[" * depth + "]" * depth
    if form == 1:
        return "{a: " * depth + "1" + "}" * depth
    if form == 2:
        return "[" * depth  # never closed
    return "- " * min(depth, 200_000) + "x"  # block sequences, one line


def _huge_int(rng: np.random.Generator, digits: int) -> str:
    body = "".join(str(d) for d in rng.integers(0, 10, digits))
    body = "1" + body[1:]
    form = int(rng.integers(8))
    return [
        body,
        "-" + body,
        "0x" + "f" * digits,
        "0o" + "7" * digits,
        "0b" + "1" * (4 * digits),
        "_".join(body[i : i + 3] for i in range(0, len(body), 3)),
        "1" + ":59" * (digits // 3),  # YAML 1.1 base 60
        body + ".5e3",
    ][form]


def _tag(rng: np.random.Generator) -> str:
    """Explicit tags on values that they do not fit (PyYAML's constructors meet them)."""
    return str(
        rng.choice(
            [
                "!!int ''",
                "!!int '-'",
                "!!int '+'",
                "!!int '_'",
                "!!float ''",
                "!!float '-'",
                "!!bool maybe",
                "!!bool ''",
                "!!null [1]",
                "!!timestamp 2001-02-30",
                "!!timestamp '2001-01-01 10:00:00 +99:00'",
                "!!binary '!!!!'",
                "!!binary 'QUJD'",
                "!!set [1, 2]",
                "!!set {a: 1}",
                "!!omap [a, b]",
                "!!pairs [{a: 1, b: 2}]",
                "!!str [1]",
                "!!python/object/apply:os.system ['touch pwned']",
                "!!python/name:os.system",
                "!<tag:yaml.org,2002:int> 0x",
                "!local x",
                "!!merge x",
                "!!map [1]",
                "!!seq {a: 1}",
            ]
        )
    )


def _not_utf8(rng: np.random.Generator, text: str) -> bytes:
    form = int(rng.integers(7))
    data = text.encode()
    i = int(rng.integers(len(data) + 1))
    if form == 0:
        return text.encode("latin-1", "replace") + "é\xff".encode("latin-1")
    if form == 1:
        return text.encode("utf-16")
    if form == 2:
        return data[:i] + b"\xff\xfe" + data[i:]
    if form == 3:
        return data[:i] + "\ud800".encode("utf-8", "surrogatepass") + data[i:]
    if form == 4:
        return data[:i] + b"\x00" * int(rng.integers(1, 9)) + data[i:]
    if form == 5:
        return data[:i] + b"\xc3" + data[i:]  # a cut multi-byte sequence
    return b"\xef\xbb\xbf" + data[:i] + b"\x1b\x07\x0c" + data[i:]  # BOM and control characters


def _big(rng: np.random.Generator, text: str) -> bytes:
    """A file over every limit: 20 MB (or just over 1 MiB) of comments, one scalar, or a long list."""
    size = int(rng.choice([_BIG, (1 << 20) + 1, 3 << 20]))
    form = int(rng.integers(3))
    if form == 0:
        return (text + "\n# " + "x" * size).encode()
    if form == 1:
        return (text + "\nextra: " + "y" * size + "\n").encode()
    return (text + "\nextra: [" + "1, " * (size // 3) + "1]\n").encode()


# ----------------------------------------------------------------------------------- metadata.yaml
def _meta(files: Any = None, relative: Any = None) -> dict[str, Any]:
    names = ["bag_0.mcap"] if files is None else files
    return {
        "rosbag2_bagfile_information": {
            "version": 8,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": 2_000_000_000},
            "starting_time": {"nanoseconds_since_epoch": 1_700_000_000_000_000_000},
            "message_count": 400,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": names if relative is None else relative,
            "files": [{"path": n, "message_count": 400} for n in names] if isinstance(names, list) else names,
        }
    }


def _yaml(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False)


@lru_cache(maxsize=2)
def _bag_bytes(seed: int) -> bytes:
    from tests.fuzz.mcap import base_bag

    return base_bag(np.random.default_rng(seed)).encode()


def _bag_folder(rng: np.random.Generator, folder: Path, meta: bytes | str) -> Input:
    sentinel(folder)
    bag = folder / "bag"
    bag.mkdir()
    (bag / "bag_0.mcap").write_bytes(_bag_bytes(int(rng.integers(2))))
    path = bag / "metadata.yaml"
    path.write_bytes(meta.encode("utf-8", "surrogatepass") if isinstance(meta, str) else meta)
    how = "source" if rng.random() < 0.5 else "load"
    return Input((bag, how), [path, bag / "bag_0.mcap"], ["bag", "metadata.yaml"], allowed=(), foreign=foreign_bytes())


def _meta_bomb(rng: np.random.Generator, folder: Path) -> Input:
    anchors, alias = _bomb(rng)
    info = _yaml(_meta()).replace("relative_file_paths:", f"bomb: {alias}\n  relative_file_paths:", 1)
    where = int(rng.integers(3))
    if where == 0:
        text = anchors + info
    elif where == 1:
        text = anchors + f"rosbag2_bagfile_information: {alias}\n"
    else:
        text = anchors + _yaml(_meta()).replace("[]", alias) + f"extra: {alias}\n"
    if rng.random() < 0.2:
        text = "a: &r [1, *r]\n" + _yaml(_meta())  # a recursive alias
    return _bag_folder(rng, folder, text)


def _meta_big(rng: np.random.Generator, folder: Path) -> Input:
    return _bag_folder(rng, folder, _big(rng, _yaml(_meta())))


def _meta_encoding(rng: np.random.Generator, folder: Path) -> Input:
    return _bag_folder(rng, folder, _not_utf8(rng, _yaml(_meta())))


def _meta_int(rng: np.random.Generator, folder: Path) -> Input:
    value = _huge_int(rng, int(rng.choice([101, 4301, 5000, 20_000])))
    key = str(rng.choice(["version", "message_count", "nanoseconds_since_epoch", "nanoseconds", "path"]))
    text = _yaml(_meta()).replace(f"{key}: ", f"{key}: {value} #", 1)
    return _bag_folder(rng, folder, text)


def _meta_deep(rng: np.random.Generator, folder: Path) -> Input:
    deep = _deep(rng, int(rng.choice([101, 1001, 100_000])))
    where = int(rng.integers(3))
    if where == 0:
        text = deep
    elif where == 1:
        text = _yaml(_meta()) + f"extra: {deep}\n"
    else:
        text = _yaml(_meta()).replace("relative_file_paths:\n", f"relative_file_paths: {deep}\n  old:\n", 1)
    return _bag_folder(rng, folder, text)


def _meta_tags(rng: np.random.Generator, folder: Path) -> Input:
    key = str(rng.choice(["version", "message_count", "relative_file_paths", "storage_identifier", "path", "files"]))
    text = _yaml(_meta()).replace(f"{key}:", f"{key}: {_tag(rng)}\n  {key}_old:", 1)
    return _bag_folder(rng, folder, text)


def _meta_structure(rng: np.random.Generator, folder: Path) -> Input:
    choices: list[Any] = [
        None,
        [],
        "text",
        12,
        {"rosbag2_bagfile_information": None},
        {"rosbag2_bagfile_information": []},
        {"rosbag2_bagfile_information": "x"},
        _meta(relative="bag_0.mcap"),
        _meta(relative={"a": 1}),
        _meta(files="bag_0.mcap"),
        _meta(files=[1, 2]),
        _meta(files=[None]),
        _meta(files=[["bag_0.mcap"]]),
        _meta(files=[{"path": 3}]),
        _meta(files=[True]),
        _meta(files=[""]),
        _meta(files=["."]),
        _meta(files=["bag_0.mcap"] * 5000),
        _meta(files=["missing.mcap"]),
        _meta(files=["bag_0.mcap", "bag_0.mcap"]),
        _meta(files=["metadata.yaml"]),
    ]
    text = _yaml(choices[int(rng.integers(len(choices)))])
    if rng.random() < 0.2:
        text = text + "---\n" + text  # two documents
    if rng.random() < 0.1:
        text = text.replace("version: 8", "version: 8\n  version: 9")  # a duplicate key
    return _bag_folder(rng, folder, text)


def _meta_paths(rng: np.random.Generator, folder: Path) -> Input:
    """Listed files that leave the folder: '..', absolute paths, symlinks out, devices, loops, long names."""
    sentry = sentinel(folder)
    bag = folder / "bag"
    links: dict[str, Any] = {}
    form = int(rng.integers(16))
    name: Any
    if form == 0:
        name = "../sentinel/secret.mcap"
    elif form == 1:
        name = str(sentry / "secret.mcap")
    elif form == 2:
        name = "/etc/passwd"
    elif form == 3:
        name = "../" * 30 + "etc/passwd"
    elif form == 4:
        name, links["out.mcap"] = "out.mcap", sentry / "secret.mcap"
    elif form == 5:
        name, links["pw.mcap"] = "pw.mcap", Path("/etc/passwd")
    elif form == 6:  # a link to a link out
        name, links["a.mcap"], links["b.mcap"] = "a.mcap", Path("b.mcap"), sentry / "secret.txt"
    elif form == 7:
        name, links["sub"] = "sub/victim.csv", sentry / "sub"  # a folder link out
    elif form == 8:
        name, links["loop.mcap"] = "loop.mcap", Path("loop.mcap")
    elif form == 9:
        name = "x" * 300 + ".mcap"
    elif form == 10:
        name = "/".join(["d" * 200] * 25) + ".mcap"
    elif form == 11:
        name = "/dev/zero"
    elif form == 12:
        name = "bag_0.mcap\x00../../etc/passwd"
    elif form == 13:
        name = "./../bag/../../sentinel/secret.mcap"
    elif form == 14:
        name = "fifo.mcap"
    else:
        name = str(
            rng.choice(["~/x.mcap", "$HOME/x.mcap", "file:///etc/passwd", "\\..\\..\\etc\\passwd", "bag_0.mcap/"])
        )
    names: list[Any] = [name] if rng.random() < 0.6 else ["bag_0.mcap", name]
    in_files = rng.random() < 0.4
    meta = _meta(files=names if in_files else ["bag_0.mcap"], relative=[] if in_files else names)
    made = _bag_folder(rng, folder, _yaml(meta))
    for link, target in links.items():
        (bag / link).symlink_to(target)
    if form == 14:
        os.mkfifo(bag / "fifo.mcap")
    return made


def _meta_bytes(rng: np.random.Generator, folder: Path) -> Input:
    return _bag_folder(rng, folder, mutate_bytes(rng, _yaml(_meta()).encode()))


def read_meta(target: tuple[Path, str]) -> Any:
    from tests.fuzz.mcap import read_bag

    return read_bag(target)


# ----------------------------------------------------------------------------------- sidecars and scenes
def _objects(rng: np.random.Generator, n: int = 3) -> list[dict[str, Any]]:
    out = []
    for k in range(n):
        pose = [float(rng.uniform(0.4, 0.8)), float(rng.uniform(-0.3, 0.3)), 0.8, 0.0, 0.0, 0.0, 1.0]
        out.append({"name": f"box{k}", "pose": pose, "size": [0.06, 0.06, 0.06]})
    return out


BAD_VALUES: list[Any] = [
    float("nan"),
    float("inf"),
    -float("inf"),
    -1.0,
    0.0,
    1e309,
    1e300,
    -1e-300,
    "x",
    "",
    None,
    True,
    [],
    [1.0],
    [[1.0]],
    {"a": 1},
    10**30,
    2**63,
]


def _bad_object(rng: np.random.Generator) -> dict[str, Any]:
    """One object with a hostile field: NaN poses, negative sizes, broken quaternions, wrong types and shapes."""
    obj: dict[str, Any] = json.loads(json.dumps(OBJECT))
    form = int(rng.integers(10))
    value = BAD_VALUES[int(rng.integers(len(BAD_VALUES)))]
    if form == 0:
        obj["pose"][int(rng.integers(7))] = value
    elif form == 1:
        obj["size"][int(rng.integers(3))] = value
    elif form == 2:
        obj["pose"][3:] = [float(v) for v in rng.choice([0.0, 2.0, 1e-9, -1.0, 1e300], 4)]
    elif form == 3:
        obj["pose"] = value
    elif form == 4:
        obj["size"] = value
    elif form == 5:
        obj["name"] = value
    elif form == 6:
        del obj[str(rng.choice(["name", "pose", "size"]))]
    elif form == 7:
        obj = {"name": "cup", "position": [0.5, 0.1, value], "size": [0.1, 0.1, 0.1], "yaw_deg": value}
    elif form == 8:
        obj["pose"] = obj["pose"] * int(rng.integers(2, 4))
    else:
        obj = value
    return obj


def _dump(rng: np.random.Generator, data: Any, json_file: bool) -> str:
    import yaml

    if json_file:
        return json.dumps(data)  # NaN and Infinity as JSON's extensions
    return yaml.safe_dump(data) if rng.random() < 0.5 else yaml.safe_dump(data, default_flow_style=True, width=1 << 30)


def _doc(rng: np.random.Generator, json_file: bool, scene: bool) -> bytes:
    """A hostile objects document (JSON, or YAML for a sidecar)."""
    form = int(rng.integers(9))
    if form == 0:  # hostile objects among good ones
        items = _objects(rng, int(rng.integers(0, 3)))
        items.insert(int(rng.integers(len(items) + 1)), _bad_object(rng))
        return _dump(rng, {"objects": items}, json_file).encode()
    if form == 1:  # 100,000 objects (or MAX_OBJECTS + 1)
        n = int(rng.choice([100_000, 1001, 20_000]))
        item = "{" + '"name": "b%d", "pose": [0.5, 0, 0.8, 0, 0, 0, 1], "size": [0.1, 0.1, 0.1]' + "}"
        return ('{"objects": [' + ", ".join(item % k for k in range(n)) + "]}").encode()
    if form == 2:
        text = _dump(rng, {"objects": _objects(rng)}, json_file)
        return _big(rng, text) if not json_file else (text[:-1] + ', "pad": "' + "x" * _BIG + '"}').encode()
    if form == 3:
        return _not_utf8(rng, _dump(rng, {"objects": _objects(rng)}, json_file))
    if form == 4:
        value = _huge_int(rng, int(rng.choice([101, 4301, 5000]))) if not json_file else "9" * 5000
        return _dump(rng, {"objects": _objects(rng)}, json_file).replace("0.8", value, 1).encode()
    if form == 5:
        deep = _deep(rng, int(rng.choice([101, 1001, 100_000])))
        if json_file:
            deep = "[" * 100_000 + "]" * 100_000 if rng.random() < 0.5 else '{"a": ' * 50_000 + "1" + "}" * 50_000
        return ('{"objects": ' + deep + "}" if json_file else "objects: " + deep).encode()
    if form == 6 and not json_file:
        anchors, alias = _bomb(rng)
        return (anchors + f"objects: {alias}\n").encode()
    if form == 6:
        return b"[" + b"{}," * 400_000 + b"{}]"
    if form == 7 and not json_file:
        return f"objects:\n  - {{name: cup, pose: {_tag(rng)}, size: [0.1, 0.1, 0.1]}}\n".encode()
    if form == 7:
        return str(
            rng.choice(['{"objects": NaN}', "[NaN]", '{"objects": [1e999999]}', '{"objects": {}}', "", "null", "{"])
        ).encode()
    return mutate_bytes(rng, _dump(rng, {"objects": _objects(rng)}, json_file).encode())


def _sidecar(rng: np.random.Generator, folder: Path) -> Input:
    sentinel(folder)
    json_file = rng.random() < 0.3
    path = folder / ("objects.json" if json_file else "objects.yaml")
    path.write_bytes(_doc(rng, json_file, scene=False))
    if rng.random() < 0.3:  # through source=files, beside a CSV recording
        from tests.fuzz.files import csv_lines, csv_text

        csv = folder / "demo.csv"
        csv.write_text(csv_text(csv_lines(rng)))
        return Input(("files", csv), [path, csv], [path.name], allowed=(), foreign=foreign_bytes())
    return Input(("read", path), [path], [path.name], allowed=(), foreign=foreign_bytes())


def _linked(suffix: str) -> Generator:
    """The objects file is a symlink out (to the sentinel's secret, /etc/passwd, /dev/zero), a FIFO or a loop."""

    def gen(rng: np.random.Generator, folder: Path) -> Input:
        sentry = sentinel(folder)
        path = folder / f"objects{suffix}"
        form = int(rng.integers(6))
        if form == 0:
            path.symlink_to(sentry / "secret.txt")
        elif form == 1:
            path.symlink_to("/etc/passwd")
        elif form == 2:
            path.symlink_to("/dev/zero")
        elif form == 3:
            os.mkfifo(path)
        elif form == 4:
            path.symlink_to(path)
        else:
            path.symlink_to(sentry / "secret.yaml")
        return Input(("read", path), [], [path.name], allowed=(), foreign=foreign_bytes())

    return gen


def read_sidecar(target: tuple[str, Path]) -> Any:
    how, path = target
    if how == "files":
        return lfd.create("source", "files", path=str(path)).load()
    from lfd.io.sidecar import read_objects

    return read_objects(path)


def _scene(rng: np.random.Generator, folder: Path) -> Input:
    sentinel(folder)
    path = folder / "scene.json"
    path.write_bytes(_doc(rng, True, scene=True))
    return Input(path, [path], [path.name], allowed=(), foreign=foreign_bytes())


def _scene_linked(rng: np.random.Generator, folder: Path) -> Input:
    made = _linked(".json")(rng, folder)
    made.target = made.target[1]
    return made


def read_scene(path: Path) -> Any:
    return lfd.create("scene", "files", path=str(path)).perceive()


def valid_objects(result: Any) -> bool:
    """Objects (or recordings) whose poses are finite with a unit quaternion and whose sizes are finite and positive."""
    if isinstance(result, list):
        return valid_recordings(result)
    assert isinstance(result, tuple), f"returned {type(result).__name__}, not a tuple of objects"
    for o in result:
        assert isinstance(o, lfd.types.ObjectObservation), f"returned a {type(o).__name__}"
        assert np.isfinite(o.pose).all(), f"object {o.name!r} has a pose that is not finite: {o.pose.tolist()}"
        assert abs(np.linalg.norm(o.pose[3:]) - 1) < 1e-6, f"object {o.name!r}: quaternion {o.pose[3:].tolist()}"
        assert np.isfinite(o.size).all() and (o.size > 0).all(), f"object {o.name!r} has the size {o.size.tolist()}"
    return bool(result)


def kinds() -> dict[str, Kind]:
    meta: dict[str, Generator] = {
        "bomb": _meta_bomb,
        "big": _meta_big,
        "encoding": _meta_encoding,
        "int": _meta_int,
        "deep": _meta_deep,
        "tags": _meta_tags,
        "structure": _meta_structure,
        "paths": _meta_paths,
        "bytes": _meta_bytes,
    }
    sidecar: dict[str, Generator] = {"doc": _sidecar, "linked-yaml": _linked(".yaml"), "linked-json": _linked(".json")}
    scene: dict[str, Generator] = {"doc": _scene, "linked": _scene_linked}
    return {
        "metadata": Kind("metadata", meta, read_meta, valid_recordings, timeout_s=30.0),
        "sidecar": Kind("sidecar", sidecar, read_sidecar, valid_objects, timeout_s=30.0),
        "scene": Kind("scene", scene, read_scene, valid_objects, timeout_s=30.0),
    }
