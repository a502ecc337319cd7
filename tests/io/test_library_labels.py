"""Object labels in a task library file edited by hand: a clear damaged-row error naming task, version and label.

The task's actions, action points and labels refer to its objects by label
(``left_pick_1``); a label changed in the ``objects`` or ``shapes`` table breaks those
references. Reading the task (or matching it) says so, instead of a ``KeyError`` inside
an executor later, which the CLI could only report as a plugin's failure.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from lfd.errors import LibraryError
from lfd.io.library import TaskLibrary
from lfd.online.matching import match
from tests.conftest import REPO

DAMAGED = r"holds a damaged row: task 'assembly' version 1 cannot be read"


def library_with(path: Path, synth, *statements: str) -> Path:
    with TaskLibrary(path) as lib:
        lib.add(synth.task(seed=0))
    with sqlite3.connect(path) as conn:
        for statement in statements:
            conn.execute(statement)
    conn.close()
    return path


def test_the_synthetic_task_is_labelled_as_the_segmenter_labels(assembly):
    # the statements below rely on this order of the objects table
    assert [o.name for o in assembly.objects] == ["left_pick_1", "left_place_1", "right_pick_1", "right_place_1"]


@pytest.mark.parametrize(
    ("statement", "pattern"),
    [
        (
            "UPDATE objects SET label = 'bogus' WHERE position = 0",
            r"its approach action of arm 'left' names the object label 'left_pick_1', which is not one of its "
            r"stored object labels \['bogus', 'left_place_1', 'right_pick_1', 'right_place_1'\]",
        ),
        (
            "UPDATE objects SET label = 'left_place_1' WHERE position = 0",
            r"the object labels .* repeat \['left_place_1'\]: expected each label once",
        ),
        (
            "UPDATE objects SET label = 'left_pick_1' || char(10) || 'x' WHERE position = 0",
            r"the object label 'left_pick_1\\nx' is not a label lfd writes \(printable text",
        ),
        ("UPDATE objects SET label = x'00ff' WHERE position = 0", r"the object label b'\\x00\\xff' is not a label"),
        ("UPDATE objects SET label = '' WHERE position = 0", r"the object label '' is not a label lfd writes"),
        (
            "UPDATE tasks SET labels = json_set(labels, '$.ghost', 'A')",
            r"its labels \(label -> perceived object\) names the object label 'ghost'",
        ),
    ],
)
def test_a_tampered_object_label_is_a_damaged_row_naming_task_version_and_label(tmp_path, synth, statement, pattern):
    path = library_with(tmp_path / "lib.sqlite", synth, statement)
    with TaskLibrary(path) as lib:
        with pytest.raises(LibraryError, match=DAMAGED + r" \(reading it\): .*" + pattern) as info:
            lib.get("assembly")
        with pytest.raises(LibraryError, match=pattern):
            match(lib, synth.scene(0.0))
    assert "library.action=delete library.task=assembly library.version=1" in str(info.value)


def test_a_tampered_shape_label_is_found_when_matching(tmp_path, synth):
    path = library_with(tmp_path / "lib.sqlite", synth, "UPDATE shapes SET labels = 'bogus' WHERE position = 0")
    with TaskLibrary(path) as lib:
        lib.get("assembly")  # the task itself is whole
        with pytest.raises(
            LibraryError,
            match=DAMAGED + r" \(matching it\): .*its shapes name the labels \['bogus', .*\], its objects "
            r"\['left_pick_1', .*\]: expected the same",
        ):
            match(lib, synth.scene(0.0))


def test_a_task_whose_actions_name_another_label_is_not_stored(tmp_path, assembly):
    actions = tuple(dataclasses.replace(a, object_id="ghost") if a.kind == "grasp" else a for a in assembly.actions)
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        with pytest.raises(
            LibraryError, match=r"Task 'assembly' cannot be stored: its grasp action of arm 'left' names the object "
        ):
            lib.add(dataclasses.replace(assembly, actions=actions))
        assert lib.list() == []


def test_the_online_stage_reports_a_tampered_label_as_a_user_error(tmp_path, synth):
    path = library_with(tmp_path / "lib.sqlite", synth, "UPDATE objects SET label = 'bogus' WHERE position = 0")
    scene = tmp_path / "scene.json"
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in synth.scene(0.0)]
    scene.write_text(json.dumps({"objects": objects}))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "lfd",
            "stage=online",
            "scene=files",
            f"scene.path={scene}",
            "executor=dryrun",
            "confirm=no",
            "figures=false",
            f"paths.library={path}",
            f"hydra.run.dir={tmp_path / 'run'}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "names the object label 'left_pick_1'" in proc.stderr and "version 1" in proc.stderr
    assert "Traceback" not in proc.stderr and "failed in preview" not in proc.stderr
