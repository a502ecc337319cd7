"""Task names and stage=export through the real CLI (a subprocess): exit status 2 with a clear message, nothing written.

The grammar itself is tested in tests/io/test_task_names.py, the export's places in
tests/io/test_export_safety.py; here each place a name or a path enters the CLI.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from lfd.io.library import TaskLibrary
from tests.app.test_cli import FAST, lfd_cli, summary_of
from tests.io.test_export_safety import tree


@pytest.fixture
def home(tmp_path, assembly) -> Path:
    """A task library with ``assembly`` v1 and a task an older lfd stored under ``../../legacy``."""
    home = tmp_path / "home"
    home.mkdir()
    with TaskLibrary(home / "library.sqlite") as lib:
        lib.add(assembly)
        lib.add(dataclasses.replace(assembly, name="../../legacy"))
    return home


def refused(proc, message: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert message in proc.stderr, proc.stderr


RULE = "expected 1 to 64 characters from A-Z a-z 0-9 _ . -, starting with a letter or a digit, without '..'"


@pytest.mark.parametrize(
    "args",
    [
        ["stage=learn", "task=../../x"],
        ["stage=correct", "task=../../x", "correct.arm=left", "correct.action=carry"],
        ["stage=export", "task=../../x"],
        ["stage=export", "library.task=../../x"],
        ["stage=library", "library.action=show", "library.task=../../x"],
    ],
)
def test_a_task_name_with_a_path_is_refused_where_it_enters(tmp_path, home, args):
    before = tree(tmp_path)
    proc = lfd_cli([*args, *FAST, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path, home, check=False)
    key = "library.task" if "library.task=../../x" in args else "task"
    refused(proc, f"{key}='../../x' is not a valid task name (it contains '/'): {RULE}")
    written = set(tree(tmp_path)) - set(before)
    assert all(p.startswith("run/") for p in written), written  # only the run directory's own files


def test_a_task_an_older_lfd_stored_keeps_working_and_exports_inside(tmp_path, home):
    out = tmp_path / "out"
    lfd_cli(["stage=library", "library.action=show", "library.task=../../legacy"], tmp_path, home)
    lfd_cli(
        ["stage=export", "library.task=../../legacy", f"export.path={out}", f"hydra.run.dir={tmp_path / 'r'}"],
        tmp_path,
        home,
    )
    assert sorted(p.name for p in out.iterdir()) == [
        "legacy_v1.json",
        "legacy_v1_left.csv",
        "legacy_v1_left.npy",
        "legacy_v1_right.csv",
        "legacy_v1_right.npy",
    ]
    assert not (tmp_path.parent / "legacy_v1.json").exists() and not list(tmp_path.glob("legacy*"))


def test_an_existing_export_is_refused_then_replaced_with_overwrite(tmp_path, home):
    out = tmp_path / "out"
    lfd_cli(["stage=export", f"export.path={out}", f"hydra.run.dir={tmp_path / 'r1'}"], tmp_path, home)
    (out / "assembly_v1_left.csv").write_text("hand-edited\n")
    before = tree(out)
    proc = lfd_cli(
        ["stage=export", f"export.path={out}", f"hydra.run.dir={tmp_path / 'r2'}"], tmp_path, home, check=False
    )
    refused(proc, "expected a new or empty place, so that no file is replaced without asking")
    assert "Set export.overwrite=true to replace it" in proc.stderr and tree(out) == before
    args = ["stage=export", f"export.path={out}", "export.overwrite=true", f"hydra.run.dir={tmp_path / 'r3'}"]
    lfd_cli(args, tmp_path, home)
    assert (out / "assembly_v1_left.csv").read_text().startswith("t_s,x_m,y_m,z_m")  # the columns name their units
    assert sorted(summary_of(tmp_path / "r3")["export"]["files"]) == sorted(str(out / n) for n in before)
    assert sorted(p.name for p in out.iterdir()) == sorted(before)  # no staging folder or backup left


@pytest.mark.parametrize(
    ("path", "message"),
    [
        (
            "/dev/null",
            "export.path='/dev/null' cannot be written: expected a folder (or a path that does not exist "
            "yet), received a device",
        ),
        ("{tmp}/file.txt", "received an existing file. Set export.overwrite=true to replace it"),
        ("{tmp}/file.txt/out", "expected a path through folders, received a path through a file"),
        ("{tmp}/" + "n" * 256, "expected every folder or file name at most 255 bytes long, received a name of 256"),
    ],
)
def test_a_path_lfd_cannot_use_is_exit_status_2(tmp_path, home, path, message):
    (tmp_path / "file.txt").write_text("mine")
    proc = lfd_cli(["stage=export", f"export.path={path.format(tmp=tmp_path)}"], tmp_path, home, check=False)
    refused(proc, message)
    assert (tmp_path / "file.txt").read_text() == "mine"


@pytest.mark.parametrize(
    ("source", "name"),
    [
        (["source=files", "source.path='/data/my data (1).npy'"], "my_data_1"),
        (["source=files", "source.path=/data/../..npy"], "files"),  # nothing left of the stem: the source's name
        (["source=files", "source.path=/data/robottasks9/pouring.npy"], "pouring"),  # a valid stem: unchanged
        (["source=sim"], "assembly"),
    ],
)
def test_the_default_name_derived_from_a_file_is_valid(tmp_path, source, name):
    from hydra import compose, initialize_config_module

    from lfd.app.config import register_configs
    from lfd.app.run import default_task_name

    register_configs()
    with initialize_config_module(config_module="lfd.conf", version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"paths.root={tmp_path}", *source])
    assert default_task_name(cfg) == name


@pytest.mark.slow
def test_a_file_called_my_data_1_still_learns_under_a_valid_name(tmp_path, synth):
    data = tmp_path / "my data (1)"
    data.mkdir()
    for seed in (1, 2, 3):
        rec = synth.recording(seed=seed)
        rows = ["arm,t,x,y,z,qx,qy,qz,qw,gripper"]
        for arm, stream in rec.arms.items():
            for t, p, g in zip(stream.t, stream.pose, stream.gripper):
                rows.append(",".join([arm, f"{t:.6f}", *(f"{v:.9f}" for v in p), str(int(g))]))
        (data / f"demo {seed}.csv").write_text("\n".join(rows) + "\n")
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in rec.objects]
    (data / "objects.yaml").write_text(yaml.safe_dump({"objects": objects}))
    home, run = tmp_path / "home", tmp_path / "run"
    source = ["source=files", f"source.path='{data}'"]  # quoted: Hydra's grammar reads the parentheses
    lfd_cli(["stage=learn", *source, *FAST, f"hydra.run.dir={run}"], tmp_path, home)
    assert summary_of(run)["task"]["name"] == "my_data_1"
    out = tmp_path / "out"  # the export finds it by the same derived name
    lfd_cli(["stage=export", *source, f"export.path={out}", f"hydra.run.dir={tmp_path / 'export'}"], tmp_path, home)
    assert sorted(p.name for p in out.iterdir())[0] == "my_data_1_v1.json"
