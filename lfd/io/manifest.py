"""The manifest of a recording file (``lfd/recording.json``): its integrity check and its structure.

A recording file written by lfd carries, besides the manifest attachment, an MCAP
metadata record ``lfd/recording`` with ``manifest_sha256``: the SHA-256 of the
manifest's bytes. A manifest whose digest differs is refused as corrupt (one
flipped bit is enough); files written before the digest existed have no such
record and get the structural check only. The structural check looks at every key
the reader uses, its type and, with the arrays, every shape, so that a tampered
or damaged manifest ends in one :class:`DataError` naming the file (never a raw
``KeyError``, ``TypeError``, ``JSONDecodeError`` or ``RecursionError``).
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfd.errors import DataError
from lfd.io.mcap_records import LIMITS

__all__ = ["MANIFEST", "DIGEST_METADATA", "SCHEMA_VERSION", "URDF", "Manifest", "digest", "parse_manifest"]

MANIFEST = "lfd/recording.json"
DIGEST_METADATA = "lfd/recording"  # MCAP metadata record: {"manifest_sha256": <hex>}
SCHEMA_VERSION = 1
URDF = "robot_description.urdf"  # the attachment with the recording robot's URDF (optional)
_HEX64 = re.compile(r"^[0-9a-f]{64}$")
_FIX = "Re-copy or re-record the file, or move it out of the folder."


@dataclass(frozen=True)
class Manifest:
    """What ``lfd/recording.json`` says, checked."""

    schema_version: int
    teacher: str
    name: str
    arms: tuple[str, ...]
    objects: tuple[str, ...]
    meta: dict[str, Any]
    sha256: dict[str, str]


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _bad(path: Path, problem: str, expected: str, received: str) -> DataError:
    return DataError(
        f"Recording file {str(path)!r}: its manifest {MANIFEST!r} {problem}: expected {expected}, received "
        f"{received}. {_FIX}"
    )


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def _kind(value: Any) -> str:
    return f"{type(value).__name__} {_short(value)}"


def parse_manifest(path: Path, data: bytes, metadata: dict[str, dict[str, str]]) -> Manifest:
    """The checked manifest of the recording file ``path`` from its bytes and the file's metadata records."""
    limit = LIMITS["manifest_bytes"]
    if len(data) > limit:
        raise _bad(path, "is too large", f"at most {limit} bytes (LIMITS['manifest_bytes'])", f"{len(data)} bytes")
    if DIGEST_METADATA in metadata:
        recorded = metadata[DIGEST_METADATA].get("manifest_sha256")
        if recorded != digest(data):
            raise DataError(
                f"Recording file {str(path)!r}: its manifest {MANIFEST!r} is corrupt: expected the SHA-256 recorded "
                f"in the file's {DIGEST_METADATA!r} metadata ({_short(recorded)}), received {len(data)} bytes whose "
                f"SHA-256 is {digest(data)}. {_FIX}"
            )
    try:
        man = json.loads(data)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise _bad(path, "is not readable JSON", "a JSON object", f"{type(exc).__name__}: {str(exc)[:120]}") from exc
    if not isinstance(man, dict):
        raise _bad(path, "is not a JSON object", "a JSON object", _kind(man))
    version = man.get("schema_version")
    if type(version) is not int or version < 1:
        raise _bad(path, "has no valid 'schema_version'", f"an integer in [1, {SCHEMA_VERSION}]", _kind(version))
    if version > SCHEMA_VERSION:
        raise DataError(
            f"Recording file {str(path)!r} has schema version {version}: expected at most {SCHEMA_VERSION}, "
            "received a newer file. Upgrade lfd to read it."
        )

    def field(key: str, kind: type, what: str) -> Any:
        if key not in man:
            raise _bad(path, f"has no {key!r}", what, f"the keys {sorted(man)[:20]}")
        value = man[key]
        if type(value) is not kind:
            raise _bad(path, f"has a wrong {key!r}", what, _kind(value))
        return value

    teacher = field("teacher", str, "a string")
    name = field("name", str, "a string")
    meta = field("meta", dict, "a JSON object")
    arms = field("arms", list, "a list of arm names")
    objects = field("objects", list, "a list of object names")
    sha256 = field("sha256", dict, "an object of array name -> SHA-256 hex digest")
    if not arms or len(set(map(str, arms))) != len(arms) or not all(type(a) is str and a for a in arms):
        raise _bad(path, "has a wrong 'arms'", "a non-empty list of distinct, non-empty arm names", _kind(arms))
    if not all(type(o) is str for o in objects):
        raise _bad(path, "has a wrong 'objects'", "a list of object names (strings)", _kind(objects))
    for key, value in sha256.items():
        if type(value) is not str or not _HEX64.match(value):
            raise _bad(path, f"has a wrong SHA-256 for {key!r}", "64 lowercase hex digits", _kind(value))
    needed = [f"arms/{arm}/{f}.npy" for arm in arms for f in ("t", "pose", "gripper")]
    needed += ["objects/pose.npy", "objects/size.npy"] if objects else []
    missing = [n for n in needed if n not in sha256]
    if missing:
        raise _bad(path, "does not list every array", f"a SHA-256 for each of {needed}", f"none for {missing}")
    return Manifest(version, teacher, name, tuple(arms), tuple(objects), meta, dict(sha256))
