"""Where ``stage=export`` may write: only inside ``export.path``, never over something without ``export.overwrite``.

:func:`write_export` checks the path first (not a device such as ``/dev/null``, not through a
file, no component longer than the file system allows, a folder lfd can write in), refuses
what is already there unless ``overwrite``, then lets the exporter write into a fresh
staging folder and moves the result into place only when it is complete: a failed export
leaves what was there whole. Two kinds of export:

- ``entries`` given (csv, urscript, ros2): the export is those files or folders inside the
  folder ``export.path``; only they are refused or replaced, the folder's other files are
  left alone. The staging folder is a hidden folder inside ``export.path``.
- ``entries=None`` (lerobot): the export is the folder ``export.path`` itself, replaced whole;
  the staging folder is its hidden sibling.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from lfd.errors import ParameterError

__all__ = ["NAME_MAX", "check_export_path", "write_export"]

#: the longest file-name component (bytes) of the usual file systems (ext4, xfs, btrfs, APFS, NTFS)
NAME_MAX = 255
_FIX = "Choose another export.path"


def _kind(mode: int) -> str:
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a file"


def _refuse(path: Path, expected: str, received: str, fix: str = _FIX) -> ParameterError:
    shown = str(path) if len(str(path)) <= 120 else str(path)[:120] + "..."
    return ParameterError(f"export.path={shown!r} cannot be written: expected {expected}, received {received}. {fix}.")


def check_export_path(path: Path, whole: bool, overwrite: bool) -> None:
    """Refuse an ``export.path`` lfd cannot or must not write (see the module docstring), before any work."""
    for part in path.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise _refuse(
                path,
                f"every folder or file name at most {NAME_MAX} bytes long",
                f"a name of {len(os.fsencode(part))} bytes ({part[:40]!r}...)",
                "Choose a shorter export.path",
            )
    ancestor = path
    while True:  # the nearest part of the path that exists: it must be a folder (or the target itself)
        try:
            info = os.stat(ancestor)
            break
        except (FileNotFoundError, NotADirectoryError):
            ancestor = ancestor.parent
        except OSError as exc:  # a symlink loop, no permission to look
            raise _refuse(path, "a path the operating system can look up", exc.strerror or str(exc)) from None
    if ancestor != path and not stat.S_ISDIR(info.st_mode):
        raise _refuse(path, "a path through folders", f"a path through {_kind(info.st_mode)}, {str(ancestor)!r}")
    if ancestor == path and not stat.S_ISDIR(info.st_mode):
        if not stat.S_ISREG(info.st_mode):
            raise _refuse(path, "a folder (or a path that does not exist yet)", _kind(info.st_mode))
        if not overwrite:
            raise _refuse(
                path,
                "a folder (or a path that does not exist yet)",
                "an existing file",
                "Set export.overwrite=true to replace it, or choose another export.path",
            )
    writable = ancestor if ancestor != path or (stat.S_ISDIR(info.st_mode) and not whole) else path.parent
    if not os.access(writable, os.W_OK | os.X_OK):
        raise _refuse(path, "a folder lfd may write in", f"{str(writable)!r}, which it may not write in")


def _existing(path: Path, entries: Sequence[str] | None) -> list[str]:
    """What the export would replace: ``path`` itself (a file, a non-empty folder) or its entries inside it."""
    if not os.path.lexists(path):
        return []
    if not path.is_dir() or path.is_symlink():
        return [str(path)]
    if entries is None:
        return [str(path)] if any(os.scandir(path)) else []
    return [str(path / e) for e in entries if os.path.lexists(path / e)]


def _conflict(path: Path, existing: list[str]) -> ParameterError:
    shown = ", ".join(repr(e) for e in existing[:5]) + (" ..." if len(existing) > 5 else "")
    return _refuse(
        path,
        "a new or empty place, so that no file is replaced without asking",
        f"what an export there would replace: {shown}",
        "Set export.overwrite=true to replace it (the old one stays whole until the new one is complete), "
        "or choose another export.path",
    )


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def _swap(new: Path, old: Path) -> None:
    """Put ``new`` at ``old``'s place; the old one is removed only once the new one is there."""
    if not os.path.lexists(old):
        os.rename(new, old)
        return
    if old.is_dir() and not old.is_symlink() and not any(os.scandir(old)):
        old.rmdir()
        os.rename(new, old)
        return
    backup = Path(tempfile.mkdtemp(prefix=f".{old.name[:40]}.lfd-old-", dir=old.parent))
    backup.rmdir()  # a free name beside it
    os.rename(old, backup)
    try:
        os.rename(new, old)
    except OSError:
        os.rename(backup, old)
        raise
    _remove(backup)


def _inside(folder: Path, path: Path) -> bool:
    return path.resolve().is_relative_to(folder.resolve())


def _created_dirs(path: Path) -> list[Path]:
    """The folders that creating ``path`` (a folder) would create, deepest first."""
    missing = []
    while not os.path.lexists(path):
        missing.append(path)
        path = path.parent
    return missing


def write_export(
    path: Path,
    write: Callable[[Path], Iterable[Path]],
    entries: Sequence[str] | None,
    overwrite: bool = False,
    replaceable: Callable[[Path], bool] | None = None,
    what: str = "an earlier export",
) -> list[Path]:
    """Run ``write(staging)`` and move what it wrote to ``path``; return the written files at their place.

    Parameters
    ----------
    path : Path
        ``export.path``.
    write : callable
        Writes the export into the folder it is given, returns the files it wrote.
    entries : sequence of str or None
        The names the export puts inside ``path`` (single file-name components), or None when
        the export is the folder ``path`` itself.
    overwrite : bool
        Replace what is there (``export.overwrite``) instead of refusing.
    replaceable, what : callable, str
        With ``entries=None``: whether the non-empty folder at ``path`` is ``what`` (e.g. "a LeRobot
        dataset"), which ``overwrite`` may replace; another folder is refused even so.
    """
    path = Path(os.path.abspath(path))
    whole = entries is None or (os.path.lexists(path) and not path.is_dir())  # a file replaced by the folder
    check_export_path(path, whole, overwrite)
    for name in entries or ():
        if Path(name).name != name or name in ("", ".", ".."):
            raise ValueError(f"an export entry must be one file name, received {name!r}")  # lfd's own bug
    existing = _existing(path, None if whole else entries)
    if existing and not overwrite:
        raise _conflict(path, existing)
    if existing and replaceable is not None and path.is_dir() and not path.is_symlink() and not replaceable(path):
        raise _refuse(
            path,
            f"{what} (export.overwrite=true replaces only that)",
            "a folder of something else",
            "Choose another export.path, or empty that folder yourself",
        )
    created = _created_dirs(path if not whole else path.parent)
    try:
        (path if not whole else path.parent).mkdir(parents=True, exist_ok=True)
        home = path if not whole else path.parent
        staging = Path(tempfile.mkdtemp(prefix=f".{path.name[:40]}.lfd-export-", dir=home))
    except OSError as exc:
        raise _refuse(path, "a folder lfd can create and write in", exc.strerror or str(exc)) from None
    try:
        written = [Path(p) for p in write(staging)]
        outside = [str(p) for p in written if not _inside(staging, p)]
        if outside:
            raise RuntimeError(f"the export wrote outside its folder: {outside}")  # lfd's own bug
        if whole:
            _swap(staging, path)
            return [path / p.relative_to(staging) for p in written]
        for name in os.listdir(staging):
            target = path / name
            if not _inside(path, target.parent) or (os.path.lexists(target) and not overwrite):
                raise _conflict(path, [str(target)])  # appeared while the export was written
            _swap(staging / name, target)
        staging.rmdir()
        return [path / p.relative_to(staging) for p in written]
    except OSError as exc:
        raise _refuse(path, "a place lfd can write the export in", f"{type(exc).__name__}: {exc}") from None
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        for folder in created:  # nothing left behind by a failed export
            if folder.is_dir() and not any(os.scandir(folder)):
                folder.rmdir()
