"""The one grammar of task names, checked where a name enters lfd.

A task name is 1 to 64 characters from ``A-Z a-z 0-9 _ . -``, starting with a letter
or a digit, without ``..``: so it is one safe file-name component (exports name their
files ``<task>_v<n>_...``) and never a path (no ``/``, ``\\``, NUL, ``.`` or ``..``).
An explicit bad name (``task=``, ``library.task=``) is refused; a name derived from a
file's stem (``my data (1).npy``) is made valid by :func:`safe_task_name`. A name an
older lfd already stored keeps working where a stored task is read (library, correct,
export): :func:`check_task_name` accepts it when the library holds it.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from lfd.errors import ParameterError

if TYPE_CHECKING:
    from lfd.io.library import TaskLibrary

__all__ = ["MAX_LENGTH", "RULE", "task_name_problem", "check_task_name", "safe_task_name"]

MAX_LENGTH = 64
_NAME = re.compile(rf"[A-Za-z0-9][A-Za-z0-9_.-]{{0,{MAX_LENGTH - 1}}}")
_BAD = re.compile(r"[^A-Za-z0-9_.-]")
#: the grammar, as the error messages and the README say it
RULE = (
    f"1 to {MAX_LENGTH} characters from A-Z a-z 0-9 _ . -, starting with a letter or a digit, without '..' "
    "(the name becomes part of the exported file names)"
)


def task_name_problem(name: str) -> str | None:
    """Why ``name`` is not a valid task name (``"it contains '/'"``), or None when it is."""
    if not name:
        return "it is empty"
    if len(name) > MAX_LENGTH:
        return f"it has {len(name)} characters"
    bad = _BAD.search(name)
    if bad:
        return f"it contains {bad.group()!r}"
    if ".." in name:
        return "it contains '..'"
    if not _NAME.fullmatch(name):
        return f"it starts with {name[0]!r}"
    return None


def check_task_name(name: object, key: str = "task", library: TaskLibrary | None = None) -> str:
    """``name`` when it follows the grammar (or ``library`` already stores it); else a :class:`ParameterError`.

    Parameters
    ----------
    name : object
        What the user gave (a ``task=`` or ``library.task=`` value).
    key : str
        The config key it came from, named in the message.
    library : TaskLibrary, optional
        Where a stored task is read: a name stored before this rule existed is accepted.
    """
    text = str(name)
    problem = task_name_problem(text)
    if problem is None or (library is not None and _storable(text) and library.versions(text)):
        return text
    shown = text if len(text) <= 80 else text[:80] + "..."
    raise ParameterError(
        f"{key}={shown!r} is not a valid task name ({problem}): expected {RULE}, received {shown!r}. "
        f"Choose a name such as {safe_task_name(text, 'my_task')!r}."
    )


def _storable(text: str) -> bool:
    """Whether ``text`` is text SQLite can hold (a lone surrogate, from bytes that are not UTF-8, is not)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def safe_task_name(raw: str, fallback: str = "task") -> str:
    """``raw`` if valid, else made valid: ``"my data (1)"`` -> ``"my_data_1"`` (``fallback`` if nothing is left).

    For names lfd derives itself (a file's stem), never for a name the user chose.
    """
    if task_name_problem(raw) is None:
        return raw
    name = re.sub(r"_+", "_", _BAD.sub("_", raw))
    name = re.sub(r"\.{2,}", ".", name).strip("_.-")[:MAX_LENGTH].rstrip("_.-")
    if task_name_problem(name) is None:
        return name
    return fallback if task_name_problem(fallback) is None else "task"
