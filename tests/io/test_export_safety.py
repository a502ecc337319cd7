"""stage=export writes only inside export.path, replaces nothing without export.overwrite, and fails whole.

In-process, on the real writers (lfd/io/export_target.py with the csv, URScript, ros2 and LeRobot
writers) and real folders; tests/app/test_task_names.py runs the same refusals through the CLI.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

import lfd.io.export_files as export_files
from lfd.errors import ParameterError
from lfd.io.export_files import file_names, write_files
from lfd.io.export_target import write_export
from lfd.io.export_urscript import write_scripts

BASE = np.array([0.0, 0.3, 0.9, 0.0, 0.0, 0.0, 1.0])
TCP = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0])


def tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (hidden ones too) with its bytes: what a test compares before and after."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def csv_export(task, folder: Path, overwrite: bool = False) -> list[Path]:
    return write_export(folder, lambda staging: write_files(task, staging), file_names(task), overwrite)


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/abs/escaped", "a/../../escaped", "..\\escaped"])
def test_a_stored_name_with_a_path_never_leaves_export_path(tmp_path, assembly, name):
    task = dataclasses.replace(assembly, name=name)  # what an older lfd stored without a grammar
    out = tmp_path / "a" / "b" / "out"
    files = csv_export(task, out)
    assert {p.parent for p in files} == {out} and all(p.is_file() for p in files)
    assert sorted(tree(tmp_path)) == sorted(f"a/b/out/{p.name}" for p in files)  # nothing anywhere else
    assert all("escaped_v0" in p.name for p in files)
    from lfd.io.joint_program import build_program
    from tests.io.robot_programs import UR10, preview_like_plan, starts

    programs = build_program(preview_like_plan(), starts(), {"left": UR10, "right": UR10})
    frames = {arm: {"base": BASE, "tcp": TCP, "plan": programs[arm]} for arm in task.arms}
    scripts = write_scripts(task, tmp_path / "s", frames, motion="servoj")
    assert [p.parent for p in scripts] == [tmp_path / "s"] * 2


def test_an_existing_export_is_refused_and_left_as_it_was(tmp_path, assembly):
    out = tmp_path / "out"
    csv_export(assembly, out)
    (out / "assembly_v0_left.csv").write_text("hand-edited\n")
    (out / "notes.txt").write_text("mine")
    before = tree(out)
    with pytest.raises(
        ParameterError,
        match=r"export\.path='.*out' cannot be written: expected a new or empty place, so that no file is replaced "
        r"without asking, received what an export there would replace: '.*assembly_v0_left\.csv'.*Set "
        r"export\.overwrite=true to replace it",
    ):
        csv_export(assembly, out)
    assert tree(out) == before


def test_overwrite_replaces_only_the_export_s_own_files(tmp_path, assembly):
    out = tmp_path / "out"
    csv_export(assembly, out)
    (out / "assembly_v0_left.csv").write_text("hand-edited\n")
    (out / "notes.txt").write_text("mine")
    files = csv_export(assembly, out, overwrite=True)
    after = tree(out)
    assert after["notes.txt"] == b"mine" and after["assembly_v0_left.csv"].startswith(b"t_s,x_m,y_m,z_m")
    assert sorted(after) == sorted(["notes.txt", *(p.name for p in files)])  # no staging or backup left


def test_a_failed_overwrite_leaves_the_old_export_whole(tmp_path, assembly, monkeypatch):
    out = tmp_path / "out"
    csv_export(assembly, out)
    before = tree(out)

    def fail(task):  # after the CSV and npy files of both arms are written: midway
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(export_files, "task_json", fail)
    with pytest.raises(
        ParameterError, match=r"expected a place lfd can write the export in, received OSError: .*No space"
    ):
        csv_export(assembly, out, overwrite=True)
    assert tree(out) == before  # the old files whole, no staging folder left


def test_a_failed_export_into_a_new_folder_leaves_nothing(tmp_path, assembly, monkeypatch):
    monkeypatch.setattr(export_files, "task_json", lambda task: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        csv_export(assembly, tmp_path / "new" / "out")
    assert list(tmp_path.iterdir()) == []  # not even the folders it created


def test_a_symlink_where_a_file_goes_is_replaced_never_followed(tmp_path, assembly):
    out, victim = tmp_path / "out", tmp_path / "victim.txt"
    out.mkdir()
    victim.write_text("precious")
    (out / "assembly_v0.json").symlink_to(victim)
    with pytest.raises(ParameterError, match=r"would replace: '.*assembly_v0\.json'"):
        csv_export(assembly, out)
    csv_export(assembly, out, overwrite=True)
    assert victim.read_text() == "precious" and not (out / "assembly_v0.json").is_symlink()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda t: (t / "f").write_text("x") and t / "f",
            r"expected a folder \(or a path that does not exist yet\), "
            r"received an existing file\. Set export\.overwrite=true to replace it",
        ),
        (
            lambda t: (t / "f").write_text("x") and t / "f" / "out",
            r"expected a path through folders, received a "
            r"path through a file, '.*/f'",
        ),
        (
            lambda t: Path("/dev/null"),
            r"export\.path='/dev/null' cannot be written: expected a folder .*received a "
            r"device",
        ),
        (lambda t: Path("/dev/null/out"), r"received a path through a device, '/dev/null'"),
        (
            lambda t: t / ("n" * 256) / "out",
            r"expected every folder or file name at most 255 bytes long, received a "
            r"name of 256 bytes",
        ),
        (lambda t: t / ("é" * 128), r"received a name of 256 bytes"),  # bytes, not characters
    ],
)
def test_a_path_lfd_cannot_use_is_a_clear_error(tmp_path, assembly, make, message):
    path = make(tmp_path)
    before = tree(tmp_path)
    with pytest.raises(ParameterError, match=message):
        csv_export(assembly, path)
    assert tree(tmp_path) == before


def test_a_folder_lfd_may_not_write_in_is_a_clear_error(tmp_path, assembly):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("this user (root) may write into a read-only folder")
        with pytest.raises(ParameterError, match=r"expected a folder lfd may write in, received '.*locked', which"):
            csv_export(assembly, locked / "out")
    finally:
        locked.chmod(0o755)


def test_overwrite_replaces_an_existing_file_with_the_export_folder(tmp_path, assembly):
    out = tmp_path / "out"
    out.write_text("a file")
    files = csv_export(assembly, out, overwrite=True)
    assert out.is_dir() and sorted(p.name for p in files) == sorted(file_names(assembly))
    with pytest.raises(ParameterError, match=r"received a device"):
        csv_export(assembly, Path("/dev/null"), overwrite=True)  # never a device, even so


def test_a_ros2_bag_goes_into_export_path_only(tmp_path, assembly):
    pytest.importorskip("mcap_ros2", reason="mcap-ros2-support (the ros extra) writes the bag")
    from lfd.io.export_ros2 import bag_name, write_bag
    from lfd.io.joint_program import build_program
    from tests.io.robot_programs import UR10, preview_like_plan, starts

    task = dataclasses.replace(assembly, name="../../../bag_escape")
    programs = build_program(preview_like_plan(), starts(), {"left": UR10, "right": UR10})
    out = tmp_path / "x" / "out"

    def bag(staging):
        return sorted(write_bag(task, staging, programs).iterdir())

    files = write_export(out, bag, [bag_name(task)])
    assert sorted(tree(tmp_path)) == sorted(str(p.relative_to(tmp_path)) for p in files)
    assert {p.parent for p in files} == {out / "bag_escape_v0"}
    (out / "bag_escape_v0" / "foreign_1.mcap").write_text("someone else's")
    with pytest.raises(ParameterError, match=r"would replace: '.*bag_escape_v0'"):
        write_export(out, bag, [bag_name(task)])
    files = write_export(out, bag, [bag_name(task)], overwrite=True)
    assert not (out / "bag_escape_v0" / "foreign_1.mcap").exists()  # the bag folder was replaced whole
    assert sorted(p.name for p in files) == ["bag_escape_v0_0.mcap", "metadata.yaml"]


def test_a_lerobot_dataset_replaces_only_a_lerobot_dataset(tmp_path, synth):
    pytest.importorskip("pyarrow")
    from lfd.io.lerobot import read_dataset, write_dataset

    recs = [synth.recording(seed=1)]

    def dataset(staging):
        return sorted(p for p in write_dataset(recs, staging).rglob("*") if p.is_file())

    def is_dataset(path):
        return (path / "meta" / "info.json").is_file()

    ds = tmp_path / "ds"
    write_export(ds, dataset, None, replaceable=is_dataset, what="a LeRobot dataset")
    before = tree(tmp_path)
    with pytest.raises(ParameterError, match=r"export\.path='.*ds' cannot be written: expected a new or empty place"):
        write_export(ds, dataset, None, replaceable=is_dataset, what="a LeRobot dataset")
    assert tree(tmp_path) == before
    recs = [synth.recording(seed=2), synth.recording(seed=3)]
    write_export(ds, dataset, None, overwrite=True, replaceable=is_dataset, what="a LeRobot dataset")
    assert len(read_dataset(ds)) == 2 and sorted(p.name for p in tmp_path.iterdir()) == ["ds"]
    (tmp_path / "photos").mkdir()
    (tmp_path / "photos" / "a.jpg").write_text("jpg")
    with pytest.raises(
        ParameterError,
        match=r"expected a LeRobot dataset \(export\.overwrite=true replaces only "
        r"that\), received a folder of something else",
    ):
        write_export(
            tmp_path / "photos", dataset, None, overwrite=True, replaceable=is_dataset, what="a LeRobot dataset"
        )
    assert (tmp_path / "photos" / "a.jpg").read_text() == "jpg"
