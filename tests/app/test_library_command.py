"""``stage=library``'s text (lfd/app/commands/library.py): the listing and one task."""

from __future__ import annotations

from lfd.app.commands.library import format_listing, format_task
from lfd.io.library import TaskLibrary


def test_cli_text(tmp_path, assembly):
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        assert "empty" in format_listing(lib)
        lib.add(assembly)
        lib.add(assembly)
        listing = format_listing(lib)
        text = format_task(lib.get("assembly"))
    assert "2 task version(s)" in listing
    lines = listing.splitlines()
    assert lines[1].split()[:2] == ["name", "version"]
    assert [ln.split()[:2] for ln in lines[2:]] == [["assembly", "1"], ["assembly", "2"]]
    assert text.startswith("Task 'assembly' version 2")
    assert "left_place_1 (C)" in text and "right_pick_1 (B)" in text
    assert "1. left approach left_pick_1 [0," in text
    assert text.count("Gaussians") == 2
