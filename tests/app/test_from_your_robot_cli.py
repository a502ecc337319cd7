"""From a real robot's recordings to a stored task that succeeds in the simulator, through the real CLI."""

from __future__ import annotations

import pytest
import yaml

from tests.app.test_cli import FAST, lfd_cli, summary_of

pytestmark = pytest.mark.slow
pytest.importorskip("rosbags", reason="the rosbags package (the test extra) writes the bags")

#: the CLI overrides that read tests/plugins/lfd_mcap/rosbag.py's bags (the right arm only on /tf)
BAG_ARGS = [
    "source=mcap",
    "source.base_frame=world",
    "source.right.pose_topic=/tf",
    "source.right.parent_frame=world",
    "source.right.child_frame=right_tool",
    "source.right.gripper_topic=/joint_states",
    "source.right.gripper_joint=right_finger",
    "source.objects_topic=/objects",
]


def test_bags_become_a_stored_task_that_succeeds_in_the_simulator(tmp_path, synth):
    from tests.plugins.lfd_mcap.rosbag import Messages, demonstration, write_bag

    m = Messages()
    for seed in (1, 2, 3):  # one bag folder per demonstration, the last two split as rosbag2 splits them
        write_bag(tmp_path / "bags" / f"demo_{seed}", demonstration(synth.recording(seed=seed), m), m, parts=seed)
    home = tmp_path / "home"
    run = tmp_path / "learn"
    args = ["stage=learn", *BAG_ARGS, f"source.path={tmp_path / 'bags'}", "task=assembly", *FAST]
    lfd_cli([*args, f"hydra.run.dir={run}"], tmp_path, home)
    summary = summary_of(run)
    assert summary["task"]["version"] == 1 and summary["task"]["name"] == "assembly"
    assert sorted(r["name"] for r in summary["recordings"]) == ["demo_1", "demo_2", "demo_3"]
    online = tmp_path / "online"
    lfd_cli(["stage=online", "executor.render=false", f"hydra.run.dir={online}"], tmp_path, home)
    result = summary_of(online)["online"]
    assert result["task"] == "assembly" and result["success"] is True, result.get("checks")


def test_csv_recordings_with_an_objects_sidecar_become_a_task(tmp_path, synth):
    data = tmp_path / "csv"
    data.mkdir()
    for seed in (1, 2, 3):
        rec = synth.recording(seed=seed)
        rows = ["arm,t,x,y,z,qx,qy,qz,qw,gripper"]
        for arm, stream in rec.arms.items():
            for t, p, g in zip(stream.t, stream.pose, stream.gripper):
                rows.append(",".join([arm, f"{t:.6f}", *(f"{v:.9f}" for v in p), str(int(g))]))
        (data / f"demo_{seed}.csv").write_text("\n".join(rows) + "\n")
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in rec.objects]
    home, run = tmp_path / "home", tmp_path / "run"
    args = ["stage=learn", "source=files", f"source.path={data}", "task=assembly", *FAST, f"hydra.run.dir={run}"]
    without = lfd_cli(args, tmp_path, home)
    assert "task not stored" in without.stdout  # no objects: the old end of the road
    (data / "objects.yaml").write_text(yaml.safe_dump({"objects": objects}))
    lfd_cli(args, tmp_path, home)
    summary = summary_of(run)
    assert summary["task"]["version"] == 1
    for name in (r["name"] for r in summary["recordings"]):  # the quality report, per recording and arm
        for arm in ("left", "right"):
            entry = summary["quality"][name][arm]
            assert {"rank", "distance", "selected", "why", "worst_window_s", "suggestion"} <= set(entry)
    assert sorted(e["left"]["rank"] for e in summary["quality"].values()) == [1, 2, 3]
    for arm in ("left", "right"):  # issue 12's public names: the ends are pinned; the K scores are kept
        assert summary["arms"][arm]["final_point_error_m"] < 1e-9
        assert list(summary["arms"][arm]["n_components_scores"]) == [str(summary["arms"][arm]["n_components"])]


def test_a_broken_sidecar_is_a_clean_error(tmp_path, synth):
    data = tmp_path / "csv"
    data.mkdir()
    rows = ["t,x,y,z,qx,qy,qz,qw,gripper"] + [f"{k / 10},0.5,0,0.9,0,0,0,1,{int(k > 5)}" for k in range(20)]
    (data / "demo.csv").write_text("\n".join(rows) + "\n")
    (data / "demo.objects.yaml").write_text("objects:\n  - {name: cup, size: [0.1, 0.1]}\n")
    proc = lfd_cli(["stage=learn", "source=files", f"source.path={data}", *FAST], tmp_path, tmp_path / "h", check=False)
    assert proc.returncode == 2
    assert "demo.objects.yaml" in proc.stderr and "'cup'" in proc.stderr and "Traceback" not in proc.stderr


@pytest.fixture
def library_home(tmp_path, assembly):
    from lfd.io.library import TaskLibrary

    home = tmp_path / "home"
    home.mkdir()
    with TaskLibrary(home / "library.sqlite") as lib:
        lib.add(assembly)
        lib.add(assembly)
    return home


@pytest.mark.parametrize(
    ("fmt", "expected"), [("csv", "assembly_v2_left.npy"), ("urscript", "assembly_v2_right.script")]
)
def test_export_writes_the_newest_version(tmp_path, library_home, fmt, expected):
    out, run = tmp_path / "out", tmp_path / "run"
    lfd_cli(
        ["stage=export", f"export.format={fmt}", f"export.path={out}", f"hydra.run.dir={run}"], tmp_path, library_home
    )
    export = summary_of(run)["export"]
    assert export["format"] == fmt and export["version"] == 2 and (out / expected).is_file()
    run1 = tmp_path / "run1"
    lfd_cli(
        ["stage=export", f"export.path={out}", "library.version=1", f"hydra.run.dir={run1}"], tmp_path, library_home
    )
    assert summary_of(run1)["export"]["version"] == 1 and (out / "assembly_v1_left.csv").is_file()


def test_export_refusals_are_clean(tmp_path, library_home):
    proc = lfd_cli(["stage=export", "export.format=ros2", "executor=dryrun"], tmp_path, library_home, check=False)
    assert proc.returncode == 2 and "needs the robot model of an executor that has joint_plan()" in proc.stderr
    proc = lfd_cli(["stage=export", "library.task=pouring"], tmp_path, library_home, check=False)
    assert proc.returncode == 2 and "'pouring'" in proc.stderr and "assembly" in proc.stderr
    proc = lfd_cli(["stage=export", "export.format=pdf"], tmp_path, library_home, check=False)
    assert proc.returncode != 0 and "pdf" in proc.stderr and "lerobot" in proc.stderr


def test_recordings_to_lerobot_and_back_to_a_task(tmp_path, synth):
    pytest.importorskip("pyarrow")
    from lfd.io.store import RecordingStore

    home = tmp_path / "home"
    RecordingStore(home / "recordings").append([synth.recording(seed=s) for s in (1, 2, 3)])
    dataset, run = tmp_path / "dataset", tmp_path / "run"
    lfd_cli(["stage=export", "export.format=lerobot", f"export.path={dataset}", f"hydra.run.dir={run}"], tmp_path, home)
    assert summary_of(run)["export"]["episodes"] == 3 and (dataset / "meta" / "info.json").is_file()
    learn = tmp_path / "learn"
    args = ["stage=learn", "source=lerobot", f"source.path={dataset}", "task=assembly", *FAST, f"hydra.run.dir={learn}"]
    lfd_cli(args, tmp_path, home)
    assert summary_of(learn)["task"]["version"] == 1


def test_a_failed_import_changes_nothing_stored(tmp_path, library_home, synth):
    import shutil

    from tests.plugins.lfd_mcap.rosbag import Messages, demonstration, write_bag

    m = Messages()
    bag = write_bag(tmp_path / "bags" / "demo", demonstration(synth.recording(seed=1), m), m, parts=2)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"].reverse()  # out of order
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    shutil.copytree(bag, tmp_path / "bags" / "demo_copy")
    before = (library_home / "library.sqlite").read_bytes()
    args = ["stage=learn", *BAG_ARGS, f"source.path={bag}", "task=assembly", *FAST]
    proc = lfd_cli(args, tmp_path, library_home, check=False)
    assert proc.returncode == 2 and "split files out of order" in proc.stderr and "demo_1.mcap" in proc.stderr
    assert (library_home / "library.sqlite").read_bytes() == before
