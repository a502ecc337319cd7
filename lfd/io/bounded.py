"""Reading a user's YAML and JSON data files with bounded work, whatever they hold.

Every YAML file lfd reads from a user's data (a bag folder's ``metadata.yaml``, an objects
sidecar) goes through :func:`read_yaml`; JSON data files through :func:`read_json`. Both

- read at most ``max_bytes`` (a named limit, said in the error), and only regular files
  (a FIFO would block, a device never ends);
- accept UTF-8 text only;
- refuse integers of more than :data:`MAX_INT_DIGITS` digits (Python's int-from-text
  conversion is quadratic, and stops at 4300 digits with its own error);
- refuse nesting deeper than :data:`MAX_DEPTH` (no ``RecursionError``).

YAML is parsed with the safe constructor only (plain data, no tags that build objects), and
aliases are counted while the document is composed: a document whose nodes, each alias
counted with everything it stands for, exceed :data:`MAX_NODES` is refused before it is
built (a "billion laughs" bomb is a few hundred bytes that expand to 10**9 nodes), and so is
an alias to a node that contains it. Every refusal is a :class:`~lfd.errors.DataError` that
names the file and the limit; none quotes more of the file than the parser's short problem.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from lfd.errors import DataError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_INT_DIGITS", "MAX_NODES", "read_json", "read_text", "read_yaml"]

#: the default size limit of a data file (1 MiB: a rosbag2 metadata.yaml of hundreds of topics is ~100 kB)
MAX_BYTES = 1 << 20
#: nodes a YAML document may stand for, every alias counted with what it expands to
MAX_NODES = 100_000
#: how deep lists and mappings may nest
MAX_DEPTH = 100
_DEEP = f"it nests deeper than {MAX_DEPTH} levels (MAX_DEPTH)"
#: digits of an integer (sign and ``_`` not counted)
MAX_INT_DIGITS = 100

if getattr(yaml, "__with_libyaml__", False):

    class _Parser(yaml.cyaml.CParser):
        """libyaml's event parser (the C scanner); the composing stays in Python, bounded."""

        def __init__(self, stream: str) -> None:
            yaml.cyaml.CParser.__init__(self, stream)

else:  # pragma: no cover - PyYAML built without libyaml

    class _Parser(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser):  # type: ignore[no-redef]
        """PyYAML's own event parser."""

        def __init__(self, stream: str) -> None:
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)


class _Limit(yaml.YAMLError):
    """A bound of this module was crossed (the message says which)."""


class _BoundedLoader(yaml.composer.Composer, _Parser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
    """``yaml.SafeLoader`` that counts and bounds what it composes (see the module docstring)."""

    def __init__(self, stream: str) -> None:
        _Parser.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        self._depth = 0
        self._weights: dict[Any, int] = {}  # node (by identity) -> nodes it stands for, aliases expanded

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Limit(_DEEP)
        alias = self.check_event(yaml.AliasEvent)
        node = super().compose_node(parent, index)
        self._depth -= 1
        if alias:
            if node not in self._weights:  # composed, not weighed: its own content is still being composed
                raise _Limit("an alias refers to a node that contains it (a recursive alias)")
            return node
        children: list[Any] = []
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        weight = 1
        for child in children:
            weight += self._weights[child]
        if weight > MAX_NODES:
            raise _Limit(
                f"it stands for more than {MAX_NODES} nodes (MAX_NODES) once its aliases are expanded "
                "(an alias bomb, or a file far larger than lfd's data files)"
            )
        self._weights[node] = weight
        return node

    def construct_yaml_int(self, node: Any) -> int:
        digits = str(node.value).replace("_", "").lstrip("+-")
        if len(digits) > MAX_INT_DIGITS:
            raise _Limit(
                f"line {node.start_mark.line + 1} holds an integer of {len(digits)} digits: expected at most "
                f"{MAX_INT_DIGITS} (MAX_INT_DIGITS)"
            )
        return int(self._checked_scalar(super().construct_yaml_int, node, "an int"))

    def construct_yaml_float(self, node: Any) -> Any:
        return self._checked_scalar(super().construct_yaml_float, node, "a float")

    def construct_yaml_bool(self, node: Any) -> Any:
        return self._checked_scalar(super().construct_yaml_bool, node, "a bool")

    def _checked_scalar(self, construct: Any, node: Any, what: str) -> Any:
        """PyYAML's scalar constructor, whose IndexError or KeyError on an explicitly tagged misfit
        (``!!int ''``, ``!!bool maybe``) becomes a ConstructorError at the node."""
        try:
            return construct(node)
        except (IndexError, KeyError):
            raise yaml.constructor.ConstructorError(
                None, None, f"expected {what}, received a value that is not one", node.start_mark
            ) from None


for _tag, _construct in (
    ("int", _BoundedLoader.construct_yaml_int),
    ("float", _BoundedLoader.construct_yaml_float),
    ("bool", _BoundedLoader.construct_yaml_bool),
):
    _BoundedLoader.add_constructor(f"tag:yaml.org,2002:{_tag}", _construct)


def read_text(path: Path, what: str, max_bytes: int = MAX_BYTES, limit_name: str = "MAX_BYTES") -> str:
    """The UTF-8 text of the regular file ``path``, of at most ``max_bytes`` bytes.

    ``what`` names the file in errors (``"Objects file"``); ``limit_name`` names the limit.

    Raises
    ------
    DataError
        Not a regular file, cannot be read, too large, or not UTF-8.
    """
    from lfd.io.mcap import not_a_file

    odd = not_a_file(path)
    if odd:
        raise DataError(f"{what} {str(path)!r} cannot be read: expected a regular file, received {odd}. Fix the path.")
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise DataError(
            f"{what} {str(path)!r} cannot be read: expected a file lfd can read, received "
            f"{type(exc).__name__}: {exc.strerror or exc}. Check its permissions."
        ) from exc
    if len(data) > max_bytes:
        raise DataError(
            f"{what} {str(path)!r} is too large: expected at most {max_bytes} bytes ({limit_name}), received a "
            f"file of more. lfd reads small data files only: check that this is the file meant, or shorten it."
        )
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise DataError(
            f"{what} {str(path)!r} is not UTF-8 text: expected YAML or JSON in UTF-8, received a byte that is "
            f"not UTF-8 at offset {exc.start}. Save the file as UTF-8."
        ) from exc


def read_yaml(path: Path, what: str, max_bytes: int = MAX_BYTES, limit_name: str = "MAX_BYTES") -> Any:
    """The plain data (dicts, lists, scalars) of the YAML file ``path``, with bounded work (module docstring).

    Raises
    ------
    DataError
        As :func:`read_text`, or the text is not one YAML document within the bounds.
    """
    text = read_text(path, what, max_bytes, limit_name)
    loader = _BoundedLoader(text)
    try:
        return loader.get_single_data()
    except _Limit as exc:
        raise DataError(f"{what} {str(path)!r} is refused: {exc}. Fix the file.") from exc
    except (yaml.YAMLError, ValueError, RecursionError) as exc:
        if "nesting depth" in str(getattr(exc, "problem", "")):  # libyaml's own bound (1000) met first
            raise DataError(f"{what} {str(path)!r} is refused: {_DEEP}. Fix the file.") from exc
        raise DataError(
            f"{what} {str(path)!r} is not valid YAML: expected one YAML document, received {_problem(exc)}. "
            "Fix the file."
        ) from exc
    finally:
        loader.dispose()


def read_json(path: Path, what: str, max_bytes: int = MAX_BYTES, limit_name: str = "MAX_BYTES") -> Any:
    """The data of the JSON file ``path``, with the bounds of :func:`read_yaml` (JSON has no aliases)."""
    text = read_text(path, what, max_bytes, limit_name)
    try:
        value = json.loads(text, parse_int=_json_int)
    except _Limit as exc:
        raise DataError(f"{what} {str(path)!r} is refused: {exc}. Fix the file.") from exc
    except RecursionError as exc:
        raise DataError(f"{what} {str(path)!r} is refused: {_DEEP}. Fix the file.") from exc
    except ValueError as exc:
        raise DataError(
            f"{what} {str(path)!r} is not valid JSON: expected one JSON value, received {_problem(exc)}. Fix the file."
        ) from exc
    if _depth(value) > MAX_DEPTH:
        raise DataError(f"{what} {str(path)!r} is refused: {_DEEP}. Fix the file.")
    return value


def _json_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _Limit(
            f"it holds an integer of {len(text.lstrip('-'))} digits: expected at most {MAX_INT_DIGITS} (MAX_INT_DIGITS)"
        )
    return int(text)


def _depth(value: Any) -> int:
    """How deep ``value`` nests (iterative: JSON that Python parsed can be ~1000 deep)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, depth)
            stack.extend((v, depth + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def _problem(exc: BaseException) -> str:
    """The parser's problem and where, never a snippet of the file (it may not be the user's own)."""
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        return f"{type(exc).__name__}: {str(exc.problem or exc.context)[:120]}{where}"
    if isinstance(exc, json.JSONDecodeError):
        return f"JSONDecodeError: {exc.msg} at line {exc.lineno}, column {exc.colno}"
    return f"{type(exc).__name__}: {str(exc)[:120]}"
