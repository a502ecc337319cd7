"""Exports of a stored task (CSV/npy/JSON, URScript) and LeRobot datasets of recordings, read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.io.export_files import COLUMNS, trajectory_table, write_files
from lfd.io.export_urscript import from_rotation_vector, program, read_movel, rotation_vector
from lfd.io.lerobot import read_dataset, state_names, write_dataset

BASE = np.array([0.0, 0.3, 0.9, *quat.from_axis_angle([0, 0, 1], np.pi)])
TCP = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0])


def test_the_csv_and_npy_hold_the_learned_trajectory_exactly(tmp_path, assembly):
    files = write_files(assembly, tmp_path)
    assert sorted(p.name for p in files) == [
        "assembly_v0.json",
        "assembly_v0_left.csv",
        "assembly_v0_left.npy",
        "assembly_v0_right.csv",
        "assembly_v0_right.npy",
    ]
    traj = assembly.arms["left"].trajectory
    table = np.load(tmp_path / "assembly_v0_left.npy", allow_pickle=False)
    np.testing.assert_array_equal(table, trajectory_table(assembly, "left"))
    np.testing.assert_array_equal(table[:, 1:8], traj.pose)
    np.testing.assert_array_equal(table[:, 9:].reshape(-1, 7, 7), traj.covariance)
    csv = np.loadtxt(tmp_path / "assembly_v0_left.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv, table, rtol=1e-9, atol=1e-12)
    assert (tmp_path / "assembly_v0_left.csv").read_text().splitlines()[0] == ",".join(COLUMNS)
    grasp = assembly.action_points["left"][0]
    assert table[grasp.grasp, 8] == 1.0 and table[grasp.release, 8] == 0.0  # the gripper column
    meta = json.loads((tmp_path / "assembly_v0.json").read_text())
    assert meta["columns"] == COLUMNS and meta["action_points"]["left"][0]["grasp"] == grasp.grasp
    assert [a["kind"] for a in meta["actions"]][:3] == ["approach", "grasp", "carry"]


def test_rotation_vectors_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = quat.normalize(rng.normal(size=4))
        back = from_rotation_vector(rotation_vector(q))
        assert abs(abs(np.dot(q, back)) - 1.0) < 1e-12
    np.testing.assert_allclose(rotation_vector(np.array([0.0, 0.0, 0.0, 1.0])), 0.0)


def _program_and_tips():
    """A program like the cell's (tests/io/robot_programs.py) and a tool path for its points (a slow helix)."""
    from lfd.io.joint_program import build_program
    from tests.io.robot_programs import UR10, preview_like_plan, starts

    prog = build_program(preview_like_plan(), starts(), {"left": UR10, "right": UR10})["left"]
    s = np.linspace(0.0, 1.0, len(prog.t))
    down = quat.from_axis_angle([1, 0, 0], np.pi)
    tips = np.column_stack([0.5 + 0.1 * np.cos(3 * s), 0.2 * np.sin(3 * s), 1.0 + 0.1 * s, np.tile(down, (len(s), 1))])
    return prog, tips


def test_the_urscript_movel_waypoints_lie_on_the_plan_s_tool_path(assembly):
    prog, tips = _program_and_tips()
    text = program(assembly, "left", BASE, TCP, prog, tips)
    assert text.splitlines()[2] == "def lfd_assembly_v0_left():" and text.rstrip().endswith("lfd_assembly_v0_left()")
    assert "set_tcp(p[0.000000, 0.000000, 0.100000" in text
    assert (
        text.count("set_standard_digital_out(0, True)") == 1 and text.count("set_standard_digital_out(0, False)") == 2
    )  # off at the start, on at the grasp, off at the release
    waypoints = read_movel(text, BASE)
    gaps = np.min(np.linalg.norm(waypoints[:, None, :3] - tips[None, :, :3], axis=2), axis=1)
    assert gaps.max() < 2e-6  # printed with 6 decimals: the round trip loses a micrometre at most
    grasp = tips[np.flatnonzero(np.diff(prog.gripper.astype(int)) == 1)[0] + 1, :3]
    assert np.linalg.norm(waypoints[:, :3] - grasp, axis=1).min() < 2e-6  # a waypoint at the grasp point


def test_urscript_servoj_switches_the_chosen_output(assembly):
    prog, _ = _program_and_tips()
    text = program(assembly, "left", BASE, TCP, prog, motion="servoj", gripper_output=3)
    assert text.count("servoj(") == int(round(prog.t[-1] * 125))  # every 8 ms of a CB3
    assert "set_standard_digital_out(3, True)" in text


def test_a_lerobot_dataset_holds_the_recordings_and_reads_back(tmp_path, synth):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    recs = [synth.recording(seed=s) for s in (1, 2)]
    root = write_dataset(recs, tmp_path / "ds", task="assembly")
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == 2 and info["fps"] == 20
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["features"]["observation.state"]["names"] == state_names(["left", "right"])
    data = pq.read_table(root / "data" / "chunk-000" / "file-000.parquet")
    assert data.num_rows == info["total_frames"] and data.schema.field("index").type == pa.int64()
    episodes = pq.read_table(root / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    assert [(e["episode_index"], e["dataset_from_index"]) for e in episodes] == [(0, 0), (1, episodes[0]["length"])]
    assert pq.read_table(root / "meta" / "tasks.parquet").to_pylist() == [{"task_index": 0, "task": "assembly"}]
    back = read_dataset(root)
    assert [r.name for r in back] == [r.name for r in recs]
    for got, want in zip(back, recs):
        for arm in ("left", "right"):
            np.testing.assert_allclose(got.arms[arm].pose[:, :3], want.arms[arm].pose[:, :3], atol=1e-6)  # float32
            assert got.arms[arm].gripper.tolist() == want.arms[arm].gripper.tolist()
        assert [o.name for o in got.objects] == [o.name for o in want.objects]


def test_lerobot_refuses_what_it_cannot_hold(tmp_path, synth):
    pytest.importorskip("pyarrow")
    rec = synth.recording(seed=1)
    one_arm = type(rec)(arms={"left": rec.arms["left"]}, name="one")
    with pytest.raises(DataError, match=r"expected every recording to have the arms \['left', 'right'\].*\['one'\]"):
        write_dataset([rec, one_arm], tmp_path / "ds")
    with pytest.raises(DataError, match=r"is not a LeRobot dataset: expected meta/info.json"):
        read_dataset(tmp_path)


def test_lerobot_s_own_loader_opens_the_dataset(tmp_path, synth):
    pytest.importorskip("ledataset.datasets.lerobot_dataset", reason="lerobot-dataset (needs torch) is not installed")
    from ledataset.datasets.lerobot_dataset import LeRobotDatasetMetadata

    root = write_dataset([synth.recording(seed=1)], tmp_path / "ds")
    meta = LeRobotDatasetMetadata("local/lfd", root=root)
    assert meta.total_episodes == 1
