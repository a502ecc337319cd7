"""Which bags a path holds, as ROS users record them: one recording per bag, whatever its split.

- An ``.mcap`` file (or a ``.db3`` file, rosbag2's sqlite3 storage) is one bag, named by its
  stem. Loose files that rosbag2 split (``<name>_0.mcap``, ``<name>_1.mcap``, ...) belong
  together when they can be one split: one folder, one ``<name>``, numbered from 0 without a
  hole, each starting where the previous ends (within :data:`LOOSE_GAP_S`). Files named so
  that cannot be one (``demo_1.mcap`` and ``demo_2.mcap`` recorded minutes apart) are
  separate recordings, named by their stems, and the log (``lfd.mcap``) says why.
- A bag folder (``ros2 bag record -o <name>``) holds ``metadata.yaml``: the bag is the
  folder, named by it, its files those that ``metadata.yaml`` lists
  (``rosbag2_bagfile_information.relative_file_paths``), in that order.
  Its ``storage_identifier`` is ``mcap`` or ``sqlite3``; a compressed bag is refused.
- Any other folder is searched recursively for bag folders and ``.mcap`` / ``.db3`` files whose
  path relative to it matches ``pattern`` (a glob, as in ``source=files``). A bag folder found
  so whose ``metadata.yaml`` cannot be used (an incomplete copy) is kept as a :class:`Bag` with
  its ``problem``: the source reports it with a warning and skips it.

lfd's own recording files (``rec-000001-<name>.mcap``, one recording each) are never
grouped into splits.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from lfd.errors import DataError

__all__ = ["Bag", "METADATA_MAX_BYTES", "SPLIT", "STORAGES", "SUFFIXES", "find_bags", "metadata_files"]

log = logging.getLogger("lfd.mcap")

#: the size limit of a bag folder's metadata.yaml (rosbag2 writes a few kB; ~100 kB for hundreds of topics)
METADATA_MAX_BYTES = 1 << 20
#: ``<name>_<index>.mcap`` (or ``.db3``): a file of a split bag
SPLIT = re.compile(r"^(?P<name>.+)_(?P<index>\d+)\.(?:mcap|db3)$")
#: the storages lfd reads (metadata.yaml's storage_identifier) and their files' suffixes
STORAGES = ("mcap", "sqlite3")
SUFFIXES = (".mcap", ".db3")
#: loose files named like one split are one only when each starts at most this long after the previous ends
LOOSE_GAP_S = 1.0


@dataclass(frozen=True)
class Bag:
    """One recording's files, in the order they were written."""

    name: str
    files: tuple[Path, ...]
    folder: Path | None = None  # the bag folder (with metadata.yaml), if any
    problem: str = ""  # why the bag cannot be read (found in a folder search: reported and skipped)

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
    _check_storage(folder, info)
    names = _listed(folder, info)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:  # before any file is read: 5,000 listings of one file would read it 5,000 times
        raise DataError(
            f"Bag folder {str(folder)!r}: metadata.yaml lists {twice[:5]} more than once: expected each file of the "
            "bag once, in the order rosbag2 wrote them. Restore the metadata.yaml that `ros2 bag record` wrote, or "
            "remove it to read the folder's files in the order of their names."
        )
    if not names:
        return sorted([*folder.glob("*.mcap"), *folder.glob("*.db3")], key=_split_key)
    files = [_inside(folder, name) for name in names]
    missing = [str(f.name) for f in files if not f.is_file()]
    if missing:
        present = sorted(p.name for p in folder.iterdir() if p.suffix in SUFFIXES)
        raise DataError(
            f"Bag folder {str(folder)!r}: metadata.yaml lists {missing}, which are not in the folder: expected "
            f"every file of relative_file_paths, received the files {present}. "
            "Copy the whole bag folder, or run `ros2 bag reindex` on it."
        )
    return [f for f in files if f.suffix in SUFFIXES] or files


def _check_storage(folder: Path, info: dict) -> None:
    """The storage metadata.yaml names must be one lfd reads (mcap, sqlite3), uncompressed."""
    storage = info.get("storage_identifier")
    if storage not in (None, "", *STORAGES):
        raise DataError(
            f"Bag folder {str(folder)!r}: metadata.yaml names the storage {str(storage)[:60]!r}: expected one of "
            f"{list(STORAGES)} (rosbag2's MCAP and sqlite3 storages). Convert the bag to MCAP with "
            "`ros2 bag convert`."
        )
    compression = info.get("compression_format")
    if compression:
        raise DataError(
            f"Bag folder {str(folder)!r} is compressed (compression_format {str(compression)[:40]!r}, mode "
            f"{str(info.get('compression_mode'))[:20]!r}): expected an uncompressed bag (MCAP compresses its chunks "
            "itself). Convert it with `ros2 bag convert` to an output without compression_format, then read that."
        )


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
        why = _not_one_split(members)
        if not why:
            bags.append(Bag(name, tuple(members)))
            grouped.update(members)
        elif len(members) > 1:
            log.info(
                "The files %s are named like the parts of one split bag %r but are not one (%s; no metadata.yaml "
                "says otherwise): read as %d separate recordings. Put the parts of one split into a bag folder "
                "with its metadata.yaml to read them as one.",
                ", ".join(m.name for m in members),
                name,
                why,
                len(members),
            )
    bags += [Bag(f.stem, (f,)) for f in files if f not in grouped]
    return bags


def _not_one_split(members: list[Path]) -> str:
    """Why loose ``<name>_<k>`` files cannot be one split bag ('' when they can be).

    rosbag2 numbers a split's files from 0 without a hole and starts each where the previous ends.
    """
    indices = [int(SPLIT.match(m.name).group("index")) for m in members]  # type: ignore[union-attr]
    if indices != list(range(len(members))):
        return f"their numbers {indices} do not count from 0 without a hole"
    if len({m.suffix for m in members}) > 1:
        return "they mix storages (.mcap and .db3)"
    spans = [_span_ns(m) for m in members]
    for a, b, sa, sb in zip(members, members[1:], spans, spans[1:]):
        if sa is None or sb is None:
            return f"{(a if sa is None else b).name} has no readable time span"
        gap = (sb[0] - sa[1]) / 1e9
        if gap < 0:
            return f"{b.name} starts {-gap:.3f} s before {a.name} ends"
        if gap > LOOSE_GAP_S:
            return f"{b.name} starts {gap:.3f} s after {a.name} ends"
    return ""


def _span_ns(path: Path) -> tuple[int, int] | None:
    """The first and last log time (ns) of a bag file, from its summary; None when it has none or is damaged."""
    if path.suffix == ".db3":
        from lfd_mcap.sqlite import span_ns

        return span_ns(path)
    try:
        from mcap.reader import make_reader

        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
        stats = summary.statistics if summary is not None else None
        if stats is None or not stats.message_count:
            return None
        return int(stats.message_start_time), int(stats.message_end_time)
    except Exception:  # damaged: the file is read on its own, and its error said then
        return None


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
            try:
                bags.append(Bag(folder.name, tuple(metadata_files(folder)), folder))
            except DataError as exc:  # one incomplete bag: reported and skipped when the folder is read
                bags.append(Bag(folder.name, (), folder, str(exc)))
    loose = [
        p
        for p in [*path.rglob("*.mcap"), *path.rglob("*.db3")]
        if p.is_file()
        and not p.name.startswith(".")
        and not any(folder in p.parents for folder in folders)
        and _matches(p, path, pattern)
    ]
    return bags + _group(loose)


def _matches(p: Path, root: Path, pattern: str) -> bool:
    """``pattern`` against the path relative to the searched folder (``*``, the default, matches everything)."""
    return pattern in ("*", "**", "**/*") or p.relative_to(root).match(pattern)
