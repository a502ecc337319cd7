"""LeRobot v3.0 as LeRobot writes it: statistics of every feature (quantiles too), per-episode statistics,
episodes read from the files meta/episodes names, other state names mapped, objects from a sidecar."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.io.lerobot import read_dataset, write_dataset
from lfd.io.lerobot_stats import STATS
from lfd.learning.task import why_no_task

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

FEATURES = ("observation.state", "action", "timestamp", "frame_index", "episode_index", "index", "task_index")
_LFD = ["x", "y", "z", "qx", "qy", "qz", "qw", "gripper"]
_THEIRS = ["ee.x", "ee.y", "ee.z", "ee.qx", "ee.qy", "ee.qz", "ee.qw", "gripper.pos"]


def other_names(arms=("left",)) -> list[str]:
    """The names a LeRobot end-effector dataset might use (``ee.x``; ``right/ee.x`` for a second arm), lfd's order."""
    return [f"{'' if a == 'left' else a + '/'}{n}" for a in arms for n in _THEIRS]


def mapping(arms=("left",)) -> dict[str, str]:
    return dict(zip(other_names(arms), [f"{a}.{n}" for a in arms for n in _LFD]))


OTHER = other_names()
MAPPING = mapping()


@pytest.fixture(scope="module")
def recs(synth):
    return [synth.recording(seed=s) for s in (1, 2)]


@pytest.fixture
def dataset(tmp_path: Path, recs) -> Path:
    return write_dataset(recs, tmp_path / "ds", task="assembly")


def test_stats_json_has_every_statistic_of_every_feature(dataset):
    stats = json.loads((dataset / "meta" / "stats.json").read_text())
    data = pq.read_table(dataset / "data" / "chunk-000" / "file-000.parquet").to_pydict()
    assert set(FEATURES) <= set(stats)
    for key in FEATURES:
        assert list(stats[key]) == list(STATS), key
        values = np.asarray(data[key], np.float64).reshape(len(data[key]), -1)
        assert stats[key]["count"] == [len(values)]
        for name, q in (("q01", 0.01), ("q10", 0.1), ("q50", 0.5), ("q90", 0.9), ("q99", 0.99)):
            np.testing.assert_allclose(stats[key][name], np.quantile(values, q, axis=0), rtol=1e-12)
        np.testing.assert_allclose(stats[key]["std"], values.std(0), rtol=1e-9)
        assert len(stats[key]["min"]) == values.shape[1]  # a scalar feature: lists of one value
    state = np.asarray(stats["observation.state"]["q01"])
    assert (state <= np.asarray(stats["observation.state"]["q99"])).all() and state.shape == (16,)


def test_meta_episodes_holds_each_episodes_statistics(dataset):
    episodes = pq.read_table(dataset / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    data = pq.read_table(dataset / "data" / "chunk-000" / "file-000.parquet").to_pydict()
    for ep in episodes:
        rows = slice(ep["dataset_from_index"], ep["dataset_to_index"])
        for key in FEATURES:
            for name in STATS:
                assert f"stats/{key}/{name}" in ep, (key, name)
        assert ep["stats/observation.state/count"] == [ep["length"]]
        state = np.asarray(data["observation.state"], np.float64)[rows]
        np.testing.assert_allclose(ep["stats/observation.state/q50"], np.median(state, 0), rtol=1e-12)
        assert ep["stats/episode_index/min"] == ep["stats/episode_index/max"] == [ep["episode_index"]]


def test_a_stale_data_file_that_meta_episodes_does_not_name_is_not_read(dataset, recs):
    chunk = dataset / "data" / "chunk-000"
    table = pq.read_table(chunk / "file-000.parquet")
    pq.write_table(table.slice(0, 10), chunk / "file-001.parquet")  # an older export's file, left behind
    (dataset / "data" / "chunk-001").mkdir()
    (dataset / "data" / "chunk-001" / "file-000.parquet").write_bytes(b"PAR1 not parquet PAR1")
    back = read_dataset(dataset)
    assert [r.name for r in back] == [r.name for r in recs]
    assert [len(r.arms["left"].t) for r in back] == [
        e["length"] for e in pq.read_table(dataset / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    ]


def test_episodes_their_files_do_not_hold_are_refused(dataset):
    eps = dataset / "meta" / "episodes" / "chunk-000" / "file-000.parquet"
    rows = pq.read_table(eps).to_pylist()
    rows[1]["data/file_index"] = 4
    pq.write_table(pa.Table.from_pylist(rows), eps)
    with pytest.raises(DataError, match=r"episode 1 is in 'data/chunk-000/file-004.parquet' \(meta/episodes\), which"):
        read_dataset(dataset)
    rows[1]["data/file_index"] = 0
    rows[1]["dataset_to_index"] += 5
    pq.write_table(pa.Table.from_pylist(rows), eps)
    with pytest.raises(DataError, match=r"episode 1 has \d+ frames in 'file-000.parquet': expected \d+ \(index"):
        read_dataset(dataset)
    pq.write_table(pa.Table.from_pylist([{k: v for k, v in r.items() if k != "dataset_from_index"} for r in rows]), eps)
    with pytest.raises(
        DataError, match=r"episodes table 'file-000.parquet' \(chunk-000\) has no column\(s\) \['dataset_"
    ):
        read_dataset(dataset)
    eps.unlink()
    with pytest.raises(DataError, match=r"has no meta/episodes/chunk-\*/file-\*.parquet: expected the table"):
        read_dataset(dataset)


def lerobot_way(root: Path, recs, fps: int = 50, arms=("left",)) -> Path:
    """A dataset as LeRobot's writer leaves it: an end-effector state of other names, one data file per episode,
    no meta/lfd.json (what LeRobotDataset.create / add_frame / save_episode write, made here with pyarrow)."""
    from lfd.io.lerobot import _resample

    names = other_names(arms)
    episodes, info_features = (
        [],
        {
            "observation.state": {"dtype": "float32", "shape": [len(names)], "names": names},
            "action": {"dtype": "float32", "shape": [len(names)], "names": names},
            **{
                k: {"dtype": "float32" if k == "timestamp" else "int64", "shape": [1], "names": None}
                for k in FEATURES[2:]
            },
        },
    )
    index = 0
    for e, rec in enumerate(recs):
        t = np.arange(0.0, min(rec.arms[a].t[-1] for a in arms), 1.0 / fps)
        state = np.concatenate([_resample(rec.arms[a], t)[0] for a in arms], axis=1).astype(np.float32)
        n = len(t)
        table = pa.table(
            {
                "observation.state": pa.array(state.tolist(), pa.list_(pa.float32())),
                "action": pa.array(state.tolist(), pa.list_(pa.float32())),
                "timestamp": pa.array(t.astype(np.float32), pa.float32()),
                "frame_index": pa.array(np.arange(n), pa.int64()),
                "episode_index": pa.array([e] * n, pa.int64()),
                "index": pa.array(np.arange(index, index + n), pa.int64()),
                "task_index": pa.array([0] * n, pa.int64()),
            }
        )
        path = root / f"data/chunk-000/file-{e:03d}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, path)
        episodes.append(
            {
                "episode_index": e,
                "tasks": ["stack the boxes"],
                "length": n,
                "data/chunk_index": 0,
                "data/file_index": e,
                "dataset_from_index": index,
                "dataset_to_index": index + n,
                "meta/episodes/chunk_index": 0,
                "meta/episodes/file_index": 0,
            }
        )
        index += n
    (root / "meta/episodes/chunk-000").mkdir(parents=True)
    pq.write_table(pa.Table.from_pylist(episodes), root / "meta/episodes/chunk-000/file-000.parquet")
    info = {"codebase_version": "v3.0", "fps": fps, "features": info_features, "total_episodes": len(recs)}
    info["data_path"] = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    (root / "meta" / "info.json").write_text(json.dumps(info))
    return root


def test_a_dataset_lerobot_wrote_with_other_names_becomes_a_task_with_a_sidecar(tmp_path, synth):
    recs = [synth.recording(seed=s) for s in (1, 2, 3)]
    root = lerobot_way(tmp_path / "so100", recs)
    with pytest.raises(DataError, match=r"observation.state names \['ee.x', .*no arm's pose is named.*state_names"):
        lfd.create("source", "lerobot", path=str(root)).load()
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in recs[0].objects]
    (tmp_path / "so100.objects.json").write_text(json.dumps({"objects": objects}))
    got = lfd.create("source", "lerobot", path=str(root), state_names=MAPPING).load()
    assert [r.name for r in got] == ["episode_000000", "episode_000001", "episode_000002"]
    assert [o.name for o in got[0].objects] == [o.name for o in recs[0].objects]
    assert got[0].meta["objects_file"].endswith("so100.objects.json") and list(got[0].arms) == ["left"]
    from lfd.io.lerobot import _resample

    want = _resample(recs[0].arms["left"], got[0].arms["left"].t)[0]
    np.testing.assert_allclose(got[0].arms["left"].pose, want[:, :7], atol=1e-6)  # float32
    assert got[0].arms["left"].gripper.tolist() == (want[:, 7] > 0.5).tolist()
    assert why_no_task(got) is None  # objects and gripper events: the segmenter can make a task of it
    as_list = lfd.create("source", "lerobot", path=str(root), state_names=list(MAPPING.values())).load()
    np.testing.assert_array_equal(as_list[1].arms["left"].pose, got[1].arms["left"].pose)


@pytest.mark.parametrize(
    ("state_names", "match"),
    [
        ({"ee.w": "left.qw"}, r"maps \['ee.w'\], which observation.state does not name: expected keys among"),
        ({**MAPPING, "ee.qw": "left.w"}, r"maps to \['left.w'\], which are not lfd's names: expected names among"),
        ({**MAPPING, "ee.qz": "left.qw"}, r"the state names \['left.qw'\] twice: expected each lfd name once"),
        (list(MAPPING.values())[:7], r"lists 7 names, observation.state has 8 dimensions"),
        ({k: v for k, v in list(MAPPING.items())[:7]}, r"left lacks \['gripper'\]"),
    ],
)
def test_a_wrong_state_names_mapping_is_refused_naming_it(tmp_path, recs, state_names, match):
    root = lerobot_way(tmp_path / "ds", recs)
    with pytest.raises(DataError, match=match):
        read_dataset(root, state_names)


def test_source_lerobot_takes_an_objects_file_and_keeps_lfds_own_objects(tmp_path, dataset, recs):
    sidecar = tmp_path / "scene.yaml"
    sidecar.write_text("objects:\n  - {name: crate, position: [0.5, 0.1, 0.8], size: [0.1, 0.1, 0.1]}\n")
    got = lfd.create("source", "lerobot", path=str(dataset), objects=str(sidecar)).load()
    assert [o.name for o in got[0].objects] == [o.name for o in recs[0].objects]  # meta/lfd.json's win
    (dataset / "meta" / "lfd.json").unlink()
    got = lfd.create("source", "lerobot", path=str(dataset), objects=str(sidecar)).load()
    assert [o.name for o in got[1].objects] == ["crate"] and got[1].meta["objects_file"] == str(sidecar)
    sidecar.write_text("objects: []\n")
    with pytest.raises(DataError, match=r"Objects file '.*scene.yaml' holds no objects"):
        lfd.create("source", "lerobot", path=str(dataset), objects=str(sidecar)).load()


@pytest.mark.slow  # the CLI in a subprocess: DTW, GMM, segmentation, the library (about 20 s)
def test_stage_learn_stores_a_task_from_a_dataset_lerobot_wrote(tmp_path, synth):
    from tests.app.test_cli import FAST, lfd_cli, summary_of

    recs = [synth.recording(seed=s) for s in (1, 2, 3)]
    root = lerobot_way(tmp_path / "ds", recs, arms=("left", "right"))
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in recs[0].objects]
    (root / "objects.json").write_text(json.dumps({"objects": objects}))
    names = ",".join(f"{k}:{v}" for k, v in mapping(("left", "right")).items())  # Hydra's dict syntax
    run = tmp_path / "run"
    args = ["stage=learn", "source=lerobot", f"source.path={root}", f"source.state_names={{{names}}}"]
    lfd_cli([*args, "task=stack", *FAST, f"hydra.run.dir={run}"], tmp_path, tmp_path / "home")
    summary = summary_of(run)
    assert summary["task"]["name"] == "stack" and summary["task"]["version"] == 1
    assert sorted(r["name"] for r in summary["recordings"]) == ["episode_000000", "episode_000001", "episode_000002"]


def test_a_data_path_out_of_the_dataset_or_a_state_names_of_another_kind_is_refused(dataset):
    info = json.loads((dataset / "meta" / "info.json").read_text())
    with pytest.raises(DataError, match=r"source.state_names is int: expected a mapping"):
        read_dataset(dataset, 5)  # type: ignore[arg-type]
    info["data_path"] = "../../elsewhere/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    (dataset / "meta" / "info.json").write_text(json.dumps(info))
    with pytest.raises(DataError, match=r"data_path leads to '../../elsewhere/chunk-000/file-000.parquet', outside"):
        read_dataset(dataset)


def test_a_gripper_that_reads_1_when_open_is_read_with_gripper_closed_below(tmp_path, recs):
    from lfd.errors import ParameterError

    root = lerobot_way(tmp_path / "ds", recs)
    table = pq.read_table(root / "data/chunk-000/file-000.parquet").to_pydict()
    table["observation.state"] = [[*row[:7], 1.0 - row[7]] for row in table["observation.state"]]  # 1 = open
    pq.write_table(
        pa.table({**table, "observation.state": pa.array(table["observation.state"], pa.list_(pa.float32()))}),
        root / "data/chunk-000/file-000.parquet",
    )
    src = lfd.create("source", "lerobot", path=str(root), state_names=MAPPING, gripper_closed="below")
    flipped, usual = src.load()[0], lfd.create("source", "lerobot", path=str(root), state_names=MAPPING).load()[0]
    assert flipped.arms["left"].gripper.tolist() == (~usual.arms["left"].gripper).tolist()
    assert flipped.arms["left"].gripper.tolist() == (np.asarray(table["observation.state"])[:, 7] < 0.5).tolist()
    with pytest.raises(ParameterError, match=r"'gripper_closed' parameter of LerobotSource must be"):
        lfd.create("source", "lerobot", path=str(root), gripper_closed="sideways").load()
    with pytest.raises(ParameterError, match=r"'gripper_threshold' parameter of LerobotSource must be"):
        lfd.create("source", "lerobot", path=str(root), gripper_threshold=float("nan")).load()
