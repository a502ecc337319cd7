"""The one grammar of task names (lfd/io/task_names.py): what is refused, why, and what a derived name becomes."""

from __future__ import annotations

import dataclasses

import pytest

from lfd.errors import ParameterError
from lfd.io.library import TaskLibrary
from lfd.io.task_names import MAX_LENGTH, check_task_name, safe_task_name, task_name_problem

VALID = ["assembly", "pouring", "A", "BaxterValveDemos2", "tower-2", "v1.2", "x_" + "a" * (MAX_LENGTH - 2)]
INVALID = {
    "../../x": "it contains '/'",
    "/etc/cron.d/x": "it contains '/'",
    "a\\b": "it contains '\\\\\\\\'",
    "a\x00b": "it contains '\\\\x00'",
    "..": "it contains '..'",
    "a..b": "it contains '..'",
    ".": "it starts with '.'",
    ".hidden": "it starts with '.'",
    "-rf": "it starts with '-'",
    "my data": "it contains ' '",
    "": "it is empty",
    "a" * (MAX_LENGTH + 1): f"it has {MAX_LENGTH + 1} characters",
    "x" * 300: "it has 300 characters",
}


@pytest.mark.parametrize("name", VALID)
def test_valid_names_pass_unchanged(name):
    assert task_name_problem(name) is None
    assert check_task_name(name) == name and safe_task_name(name) == name


@pytest.mark.parametrize(("name", "why"), INVALID.items())
def test_an_explicit_bad_name_is_refused_with_the_name_and_the_rule(name, why):
    with pytest.raises(ParameterError, match=rf"^task=.* is not a valid task name \({why}\): expected 1 to 64 chara"):
        check_task_name(name, "task")


def test_the_message_names_the_key_the_received_name_and_a_fix():
    with pytest.raises(
        ParameterError,
        match=r"library\.task='\.\./\.\./x' is not a valid task name.*starting with a letter or a digit, without "
        r"'\.\.'.*received '\.\./\.\./x'\. Choose a name such as 'x'\.$",
    ):
        check_task_name("../../x", "library.task")
    with pytest.raises(ParameterError, match=r"task='x{80}\.\.\.' is not a valid task name \(it has 300 characters\)"):
        check_task_name("x" * 300)  # shown cut short


@pytest.mark.parametrize(
    ("stem", "name"),
    [
        ("my data (1)", "my_data_1"),
        ("données", "donn_es"),
        ("..", "task"),
        ("../../x", "x"),
        (".hidden", "hidden"),
        ("a" * 100, "a" * MAX_LENGTH),
        ("((()))", "task"),
    ],
)
def test_a_derived_name_is_made_valid(stem, name):
    assert safe_task_name(stem) == name and task_name_problem(name) is None


def test_a_name_an_older_lfd_stored_is_still_accepted_where_the_library_is_read(tmp_path, assembly):
    legacy = dataclasses.replace(assembly, name="../legacy")
    with TaskLibrary(tmp_path / "library.sqlite") as lib:
        lib.add(legacy)
        assert check_task_name("../legacy", "library.task", lib) == "../legacy"
        with pytest.raises(ParameterError, match=r"library\.task='\.\./other' is not a valid task name"):
            check_task_name("../other", "library.task", lib)  # not stored: refused


@pytest.mark.parametrize("name", ["\ud800", "a\udcffb", "\udcff/../x"])
def test_a_name_that_is_not_text_sqlite_can_store_is_refused_not_looked_up(tmp_path, assembly, name):
    """A lone surrogate (what Python makes of bytes that are not UTF-8 in a command line) was bound in SQLite's
    lookup of stored names: a UnicodeEncodeError, exit status 1 (found by the fuzz kind names, names:name:1000037)."""
    with TaskLibrary(tmp_path / "library.sqlite") as lib:
        lib.add(assembly)
        with pytest.raises(ParameterError, match=r"task='.*' is not a valid task name \(it contains '\\+ud"):
            check_task_name(name, "task", lib)
