"""lfd.io.bounded: a user's YAML and JSON data files are read with bounded work, or refused naming file and bound."""

from __future__ import annotations

import os
import threading

import pytest

from lfd.errors import DataError
from lfd.io.bounded import MAX_DEPTH, MAX_INT_DIGITS, MAX_NODES, read_json, read_yaml


def billion_laughs() -> str:
    """The classic alias bomb: 9 levels of 9 aliases each, 9**9 (387 million) strings from about 400 bytes."""
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_the_bomb_is_small():
    assert len(billion_laughs().encode()) < 576


def test_an_alias_bomb_is_refused_while_it_is_composed(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(billion_laughs())
    with pytest.raises(
        DataError, match=rf"Test file '.*bomb\.yaml' is refused: it stands for more than {MAX_NODES} nodes"
    ):
        read_yaml(path, "Test file")


def test_a_recursive_alias_is_refused(tmp_path):
    for text in ("a: &a [1, *a]\n", "a: &a {k: *a}\n"):
        (tmp_path / "loop.yaml").write_text(text)
        with pytest.raises(DataError, match=r"'.*loop\.yaml' is refused: an alias refers to a node that contains it"):
            read_yaml(tmp_path / "loop.yaml", "Test file")


def test_aliases_and_merge_keys_within_the_bounds_are_read(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("base: &b {x: 1, y: [2, 3]}\nother: {<<: *b, z: 4}\nlist: [*b, *b]\nbig: 0x1F\nok: " + "9" * 100)
    data = read_yaml(path, "Test file")
    assert data["other"] == {"x": 1, "y": [2, 3], "z": 4} and data["list"] == [data["base"]] * 2
    assert data["big"] == 31 and data["ok"] == int("9" * 100)


def test_a_file_over_the_size_limit_is_refused_by_its_size(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("a: 1\n" * 300)  # 1500 bytes
    with pytest.raises(
        DataError, match=r"'.*big\.yaml' is too large: expected at most 1000 bytes \(SMALL_LIMIT\), received a file of"
    ):
        read_yaml(path, "Test file", 1000, "SMALL_LIMIT")
    assert read_yaml(path, "Test file", 1500) == {"a": 1}


def test_text_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: café\n".encode("latin-1"))
    with pytest.raises(DataError, match=r"'.*latin1\.yaml' is not UTF-8 text: .* at offset 9\. Save the file as UTF-8"):
        read_yaml(path, "Test file")
    path.write_bytes("\ufeffname: café\n".encode())  # a byte-order mark is UTF-8
    assert read_yaml(path, "Test file") == {"name": "café"}


@pytest.mark.parametrize("text", ["x: " + "9" * 5000, "x: -" + "1_0" * 2500, "[" + "7" * 5000 + "]"])
def test_an_integer_of_5000_digits_is_refused(tmp_path, text):
    path = tmp_path / "int.yaml"
    path.write_text(text)
    with pytest.raises(
        DataError, match=rf"integer of 5000 digits: expected at most {MAX_INT_DIGITS} \(MAX_INT_DIGITS\)"
    ):
        read_yaml(path, "Test file")
    if text.startswith("["):
        path.with_suffix(".json").write_text(text)
        with pytest.raises(DataError, match=r"'.*int\.json' is refused: it holds an integer of 5000 digits"):
            read_json(path.with_suffix(".json"), "Test file")


@pytest.mark.parametrize(
    "text",
    [
        "[" * 100_000 + "]" * 100_000,
        "{a: " * 100_000 + "1" + "}" * 100_000,
        "".join(" " * i + "- \n" for i in range(0, 2 * (MAX_DEPTH + 10), 2)),
        "".join(" " * i + "a:\n" for i in range(MAX_DEPTH + 10)),
    ],
    ids=["flow lists", "flow mappings", "block lists", "block mappings"],
)
def test_nesting_deeper_than_the_bound_is_refused(tmp_path, text):
    path = tmp_path / "deep.yaml"
    path.write_text(text)
    with pytest.raises(DataError, match=rf"'.*deep\.yaml' is refused: it nests deeper than {MAX_DEPTH} levels"):
        read_yaml(path, "Test file")


@pytest.mark.parametrize("depth", [100_000, MAX_DEPTH + 1])
def test_json_nesting_deeper_than_the_bound_is_refused(tmp_path, depth):
    path = tmp_path / "deep.json"
    path.write_text("[" * depth + "]" * depth)
    with pytest.raises(DataError, match=rf"'.*deep\.json' is refused: it nests deeper than {MAX_DEPTH} levels"):
        read_json(path, "Test file")
    path.write_text("[" * MAX_DEPTH + "]" * MAX_DEPTH)
    assert read_json(path, "Test file") is not None


def test_tags_that_would_build_python_objects_are_refused_and_never_run(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "tag.yaml"
    path.write_text(f"!!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(DataError, match=r"is not valid YAML: .*ConstructorError: could not determine a constructor"):
        read_yaml(path, "Test file")
    assert not marker.exists()


def test_errors_say_where_but_quote_no_line_of_the_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("SECRET-KEY: [unclosed\nSECRET-VALUE: x\n")
    with pytest.raises(
        DataError, match=r"is not valid YAML: expected one YAML document, received .* at line 2"
    ) as info:
        read_yaml(path, "Test file")
    assert "SECRET" not in str(info.value)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "objects.yaml"
    os.mkfifo(fifo)
    outcome: list[BaseException] = []
    reader = threading.Thread(target=lambda: _catch(outcome, lambda: read_yaml(fifo, "Test file")), daemon=True)
    reader.start()
    reader.join(timeout=60)
    assert not reader.is_alive(), "read_yaml blocked on a FIFO"
    assert isinstance(outcome[0], DataError)
    assert "expected a regular file, received a FIFO (named pipe)" in str(outcome[0])
    with pytest.raises(DataError, match=r"'.*missing\.yaml' cannot be read: expected a regular file, received a path"):
        read_yaml(tmp_path / "missing.yaml", "Test file")


def _catch(into: list[BaseException], call) -> None:
    try:
        call()
    except BaseException as exc:  # handed to the test thread
        into.append(exc)


@pytest.mark.parametrize(
    ("value", "tag"),
    [
        ("!!int ''", "int"),
        ("!!int '-'", "int"),
        ("!!float ''", "float"),
        ("!!int '+'", "int"),
        ("!!bool maybe", "bool"),
        ("!!bool ''", "bool"),
    ],
)
def test_an_explicit_tag_on_a_value_it_does_not_fit_is_refused(tmp_path, value, tag):
    """PyYAML's safe constructors index the text and look it up unchecked: an IndexError or KeyError, not a YAML error
    (found by the fuzz kind metadata, e.g. metadata:tags:3)."""
    path = tmp_path / "tagged.yaml"
    path.write_text(f"version: {value}\n")
    with pytest.raises(
        DataError,
        match=rf"Test file '.*tagged\.yaml' is not valid YAML: expected one YAML document, received ConstructorError: "
        rf"expected an? {tag}, received a value that is not one at line 1, column 10\. Fix the file\.",
    ):
        read_yaml(path, "Test file")
    path.write_text("version: !!int '1_0'\nratio: !!float '-1.5'\nok: !!bool yes\n")
    assert read_yaml(path, "Test file") == {"version": 10, "ratio": -1.5, "ok": True}
