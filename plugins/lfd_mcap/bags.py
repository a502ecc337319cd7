"""Which bags a path holds, as ROS users record them: one recording per bag, whatever its split.

- An ``.mcap`` file is one bag, named by its stem. A file that rosbag2 split
  (``<name>_0.mcap``, ``<name>_1.mcap``, ...) belongs with its siblings: the files of one
  split sit in one folder and share ``<name>``; they are one bag named ``<name>``.
- A bag folder (``ros2 bag record -o <name>``) holds ``metadata.yaml``: the bag is the
  folder, named by it, its files those that ``metadata.yaml`` lists
  (``rosbag2_bagfile_information.relative_file_paths``), in that order.
- Any other folder is searched recursively for bag folders and ``.mcap`` files whose path
  relative to it matches ``pattern`` (a glob, as in ``source=files``).

lfd's own recording files (``rec-000001-<name>.mcap``, one recording each) are never
grouped into splits.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from lfd.errors import DataError

__all__ = ["Bag", "METADATA_MAX_BYTES", "SPLIT", "find_bags", "metadata_files"]

#: the size limit of a bag folder's metadata.yaml (rosbag2 writes a few kB; ~100 kB for hundreds of topics)
METADATA_MAX_BYTES = 1 << 20
#: ``<name>_<index>.mcap``: a file of a split bag
SPLIT = re.compile(r"^(?P<name>.+)_(?P<index>\d+)\.mcap$")


@dataclass(frozen=True)
class Bag:
    """One recording's files, in the order they were written."""

    name: str
    files: tuple[Path, ...]
    folder: Path | None = None  # the bag folder (with metadata.yaml), if any

    @property
    def where(self) -> str:
        return str(self.folder) if self.folder is not None else str(self.files[0])


def metadata_files(folder: Path) -> list[Path]:
    """The files a bag folder's ``metadata.yaml`` lists, in its order (every ``.mcap`` if it lists none).

    ``relative_file_paths`` (else ``files[].path``) name them; each must stay inside the folder.

    Raises
    ------
    DataError
        ``metadata.yaml`` is not YAML (or crosses a bound of :mod:`lfd.io.bounded`), lists a file
        outside the folder, or names a file that is not there.
    """
    from lfd.io.bounded import read_yaml

    meta = read_yaml(folder / "metadata.yaml", "Bag metadata file", METADATA_MAX_BYTES, "METADATA_MAX_BYTES")
    info = meta.get("rosbag2_bagfile_information") if isinstance(meta, dict) else None
    if not isinstance(info, dict):
        raise DataError(
            f"Bag folder {str(folder)!r}: its metadata.yaml cannot be read: expected the mapping "
            f"rosbag2_bagfile_information that `ros2 bag record` writes, received {_kind(meta)}. Restore it, or "
            "remove it to read the folder's .mcap files in the order of their names."
        )
    names = _listed(folder, info)
    if not names:
        return sorted(folder.glob("*.mcap"), key=_split_key)
    files = [_inside(folder, name) for name in names]
    missing = [str(f.name) for f in files if not f.is_file()]
    if missing:
        raise DataError(
            f"Bag folder {str(folder)!r}: metadata.yaml lists {missing}, which are not in the folder: expected "
            f"every file of relative_file_paths, received the files {sorted(p.name for p in folder.glob('*.mcap'))}. "
            "Copy the whole bag folder, or run `ros2 bag reindex` on it."
        )
    return [f for f in files if f.suffix == ".mcap"] or files


def _listed(folder: Path, info: dict) -> list[str]:
    """The file names of ``relative_file_paths``, else of ``files[].path`` (both are checked)."""
    relative = info.get("relative_file_paths") or []
    entries = info.get("files") or []
    if not isinstance(relative, list) or not isinstance(entries, list):
        raise DataError(
            f"Bag folder {str(folder)!r}: metadata.yaml's relative_file_paths or files is not a list: expected "
            f"lists of file names, received {_kind(relative)} and {_kind(entries)}. Restore the metadata.yaml "
            "that `ros2 bag record` wrote, or remove it."
        )
    paths = [e.get("path") if isinstance(e, dict) else e for e in entries]
    for name in relative + paths:
        if not isinstance(name, str) or not name or "\x00" in name:
            raise DataError(
                f"Bag folder {str(folder)!r}: metadata.yaml lists the file {name!r:.120}: expected file names "
                "(text) relative to the bag folder. Restore the metadata.yaml that `ros2 bag record` wrote, or "
                "remove it."
            )
        _inside(folder, name)
    return [str(n) for n in relative or paths]


def _inside(folder: Path, name: str) -> Path:
    """``folder / name``, refused when it leaves the folder (absolute, ``..``, or a symlink out)."""
    from pathlib import PurePath

    path = folder / name
    if PurePath(name).is_absolute():
        why = "an absolute path"
    elif ".." in PurePath(name).parts:
        why = "a path through '..'"
    else:
        try:
            inside = path.resolve().is_relative_to(folder.resolve())
            why = "a symbolic link to a file outside it"
        except (OSError, RuntimeError):  # a symlink loop (RuntimeError before Python 3.13)
            inside, why = False, "a symbolic link that cannot be resolved"
        if inside:
            return path
    # the name only: the file it leads to is not the user's bag, and none of its bytes is read
    raise DataError(
        f"Bag folder {str(folder)!r}: metadata.yaml lists {name!r:.120}, which is outside the folder ({why}): "
        "expected the bag's own files, inside its folder, as `ros2 bag record` writes them. Copy the files into "
        "the bag folder and list them by name, or fix metadata.yaml."
    )


def _kind(value: object) -> str:
    return "nothing" if value is None else f"a {type(value).__name__}"


def _split_key(p: Path) -> tuple[str, int, str]:
    m = SPLIT.match(p.name)
    return (m.group("name"), int(m.group("index")), p.name) if m else (p.stem, -1, p.name)


def _group(files: Iterable[Path]) -> list[Bag]:
    """Loose ``.mcap`` files as bags: the ``<name>_<k>.mcap`` of one folder together (when there are several)."""
    from lfd.io.store import STORE_FILE

    files = sorted(files, key=lambda p: (str(p.parent), _split_key(p)))
    splits: dict[tuple[Path, str], list[Path]] = {}
    for f in files:
        m = SPLIT.match(f.name)
        if m and not STORE_FILE.match(f.name):
            splits.setdefault((f.parent, m.group("name")), []).append(f)
    bags: list[Bag] = []
    grouped: set[Path] = set()
    for (_, name), members in splits.items():
        if len(members) > 1 or SPLIT.match(members[0].name).group("index") == "0":  # type: ignore[union-attr]
            bags.append(Bag(name, tuple(members)))
            grouped.update(members)
    bags += [Bag(f.stem, (f,)) for f in files if f not in grouped]
    return bags


def find_bags(path: Path, pattern: str = "*") -> list[Bag]:
    """The bags at ``path`` (a file, a bag folder or a folder of them; see the module docstring)."""
    if path.is_file():
        if (path.parent / "metadata.yaml").is_file():
            return [Bag(path.parent.name, tuple(metadata_files(path.parent)), path.parent)]
        return [Bag(path.stem, (path,))]
    if (path / "metadata.yaml").is_file():
        return [Bag(path.name, tuple(metadata_files(path)), path)]
    bags: list[Bag] = []
    folders = sorted(p.parent for p in path.rglob("metadata.yaml") if p.is_file())
    for folder in folders:
        if _matches(folder, path, pattern):
            bags.append(Bag(folder.name, tuple(metadata_files(folder)), folder))
    loose = [
        p
        for p in path.rglob("*.mcap")
        if p.is_file()
        and not p.name.startswith(".")
        and not any(folder in p.parents for folder in folders)
        and _matches(p, path, pattern)
    ]
    return bags + _group(loose)


def _matches(p: Path, root: Path, pattern: str) -> bool:
    """``pattern`` against the path relative to the searched folder (``*``, the default, matches everything)."""
    return pattern in ("*", "**", "**/*") or p.relative_to(root).match(pattern)
