"""source.cloud_topic: each bag's objects perceived (perception=rgbd) in its first PointCloud2 or depth Image."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.errors import DataError, ParameterError
from tests.plugins.lfd_mcap.rosbag import DEMO_SOURCE, T0_NS, Messages, demonstration, write_bag
from tests.plugins.lfd_rgbd.clouds import tabletop

pytest.importorskip("rosbags", reason="the rosbags package (the test extra) writes the bags")

#: the camera's optical frame in the world: 1.1 m over the table, looking straight down (x right = -y world)
CAMERA = np.array([0.7, 0.0, 1.85, *quat.from_axis_angle([1.0, 0.0, 0.0], np.pi)])
PERCEPTION = {"name": "rgbd", "workspace": [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]]}
KNOWN = {
    "A": {"size": [0.06, 0.06, 0.06], "position": [0.65, 0.30], "yaw_deg": 0.0},
    "B": {"size": [0.08, 0.08, 0.06], "position": [0.65, -0.30], "yaw_deg": 0.0},
    "C": {"size": [0.12, 0.12, 0.06], "position": [0.75, 0.0], "yaw_deg": 0.0},
}


@pytest.fixture(scope="module")
def m() -> Messages:
    return Messages()


def boxes_of(objects) -> list[tuple]:
    """``tabletop``'s boxes (name, x, y, yaw deg, sx, sy, sz) at the objects' poses (yaw-only)."""
    out = []
    for o in objects:
        yaw = np.degrees(2 * np.arctan2(o.pose[5], o.pose[6]))
        out.append((o.name, o.pose[0], o.pose[1], yaw, *o.size))
    return out


def pointcloud2(m: Messages, ns: int, frame: str, points: np.ndarray):
    field = m.T["sensor_msgs/msg/PointField"]
    pts = np.asarray(points, dtype="<f4").reshape(-1, 3)
    return m.T["sensor_msgs/msg/PointCloud2"](
        header=m.header(ns, frame),
        height=1,
        width=len(pts),
        fields=[field(name=k, offset=4 * i, datatype=7, count=1) for i, k in enumerate("xyz")],
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(pts),
        data=np.frombuffer(pts.tobytes(), dtype=np.uint8),
        is_dense=True,
    )


def in_camera(world_points: np.ndarray) -> np.ndarray:
    """World points in the camera's optical frame (what the camera publishes)."""
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_quat(CAMERA[3:]).as_matrix()
    return (world_points - CAMERA[:3]) @ rot


def camera_messages(m: Messages, boxes: list[tuple], seed: int, frames: int = 2) -> list:
    """A /tf_static world -> camera_optical and ``frames`` clouds on /camera/points (the first at the start)."""
    out = [("/tf_static", "tf2_msgs/msg/TFMessage", T0_NS, m.tf(m.transform(T0_NS, "world", "camera_optical", CAMERA)))]
    for k in range(frames):  # later frames: the boxes have moved (a teacher carries them); only the first counts
        moved = [(n, x + 0.1 * k, y, yaw, *size) for n, x, y, yaw, *size in boxes]
        pts = in_camera(tabletop(moved, seed=seed + k, noise_m=0.001))
        out.append(
            (
                "/camera/points",
                "sensor_msgs/msg/PointCloud2",
                T0_NS + k,
                pointcloud2(m, T0_NS + k, "camera_optical", pts),
            )
        )
    return out


def source(path, **params):
    cfg = {
        **DEMO_SOURCE,
        "objects_topic": None,
        "cloud_topic": "/camera/points",
        "perception": {**PERCEPTION, "objects": KNOWN},
    }
    return lfd.create("source", "mcap", path=str(path), **{**cfg, **params})


def demo_bag(tmp_path, m, rec, boxes=None, seed=0, storage="mcap"):
    messages = [x for x in demonstration(rec, m) if x[0] != "/objects"]
    boxes = boxes_of(rec.objects) if boxes is None else boxes
    return write_bag(tmp_path / rec.name, messages + camera_messages(m, boxes, seed), m, storage=storage)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_two_boxes_on_a_table_are_the_recordings_objects(tmp_path, m, synth, storage):
    rec = synth.recording(seed=3)
    two = [b for b in boxes_of(rec.objects) if b[0] in ("A", "B")]
    (got,) = source(demo_bag(tmp_path, m, rec, two, storage=storage)).load()
    assert [o.name for o in got.objects] == ["A", "B"]
    for o, (_, x, y, _, *size) in zip(got.objects, two):
        np.testing.assert_allclose(o.pose[:3], [x, y, 0.75 + size[2] / 2], atol=0.004)
        np.testing.assert_allclose(o.size, size, atol=0.006)


def test_the_task_learned_from_bags_has_the_perceived_objects(tmp_path, m, synth):
    recs = [synth.recording(seed=s) for s in (1, 2, 3)]
    for i, rec in enumerate(recs):
        demo_bag(tmp_path / "bags", m, rec, seed=10 * i)
    loaded = source(tmp_path / "bags").load()
    assert sorted(r.name for r in loaded) == sorted(r.name for r in recs)
    for got in loaded:
        truth = {o.name: o for o in next(r for r in recs if r.name == got.name).objects}
        assert sorted(o.name for o in got.objects) == ["A", "B", "C"]
        for o in got.objects:  # the first cloud's boxes, not the later frame's (moved by 0.1 m)
            np.testing.assert_allclose(o.pose[:3], truth[o.name].pose[:3], atol=0.004)
            np.testing.assert_allclose(o.size, truth[o.name].size, atol=0.006)
    arms = synth.arm_results(loaded, (0, 1), 100)
    seg = lfd.create("segmenter", "gripper").segment(loaded, arms)
    labelled = {o.name: o for o in seg.objects}
    assert {"left_pick_1", "left_place_1", "right_pick_1"} <= set(labelled), sorted(labelled)
    want = synth.task(seed=0)  # the same task learned from the true objects labels them alike
    for o in want.objects:
        if o.name in labelled:
            np.testing.assert_allclose(labelled[o.name].size, o.size, atol=0.006)


def test_an_explicit_sidecar_wins_over_the_cloud(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    bag = demo_bag(tmp_path, m, rec)
    sidecar = tmp_path / "mine.json"
    sidecar.write_text(json.dumps({"objects": [{"name": "D", "pose": [0.5, 0, 0.8, 0, 0, 0, 1], "size": [0.1] * 3}]}))
    (got,) = source(bag, objects=str(sidecar)).load()
    assert [o.name for o in got.objects] == ["D"]
    (beside := tmp_path / f"{rec.name}.objects.json").write_text(sidecar.read_text())
    (got,) = source(bag).load()  # a sidecar found beside the bag does not: the cloud does
    assert sorted(o.name for o in got.objects) == ["A", "B", "C"] and beside.exists()


def test_bad_cloud_topics_are_named_with_the_bag(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    bag = demo_bag(tmp_path, m, rec)
    with pytest.raises(
        DataError, match=rf"ROS 2 bag '.*{rec.name}'.*source.cloud_topic '/camera/depth'.*no such topic"
    ):
        source(bag, cloud_topic="/camera/depth").load()
    with pytest.raises(DataError, match=r"source.cloud_topic '/left/ee_pose': the topic has the type .*PoseStamped"):
        source(bag, cloud_topic="/left/ee_pose").load()
    with pytest.raises(DataError, match=r"perception=truth does not look at one.*perception=rgbd"):
        source(bag, perception={"name": "truth"}).load()
    with pytest.raises(ParameterError, match="both objects_topic='/objects' and cloud_topic='/camera/points'"):
        source(bag, objects_topic="/objects").load()


def test_a_cloud_topic_without_messages_is_named(tmp_path, m, synth):
    from rosbags.rosbag2 import StoragePlugin, Writer

    rec = synth.recording(seed=4)
    messages = sorted(demonstration(rec, m), key=lambda x: x[2])
    with Writer(tmp_path / "quiet", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {"/camera/points": w.add_connection("/camera/points", "sensor_msgs/msg/PointCloud2", typestore=m.store)}
        for topic, type_, ns, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, type_, typestore=m.store)
            w.write(conns[topic], ns, m.store.serialize_cdr(msg, type_))
    with pytest.raises(DataError, match=r"'.*quiet', source.cloud_topic '/camera/points': the topic has no message"):
        source(tmp_path / "quiet").load()


def test_a_cloud_where_perception_finds_nothing_is_named(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    with pytest.raises(DataError, match=rf"ROS 2 bag '.*{rec.name}', source.cloud_topic '/camera/points': .*object"):
        source(demo_bag(tmp_path, m, rec, [])).load()


def test_a_cloud_in_another_frame_without_tf_is_refused(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    messages = [x for x in demonstration(rec, m) if x[0] != "/objects"]
    clouds = [x for x in camera_messages(m, boxes_of(rec.objects), 0) if x[0] == "/camera/points"]
    bag = write_bag(tmp_path / "notf", messages + clouds, m)
    with pytest.raises(
        DataError, match=r"source.cloud_topic '/camera/points': placing the cloud of frame 'camera_optical'"
    ):
        source(bag).load()


def depth_messages(m: Messages, boxes: list[tuple], w: int = 640, h: int = 480, f: float = 525.0) -> list:
    """The camera's view as a 32FC1 depth image (z-buffered points) on /camera/depth/image_raw, with its CameraInfo."""
    pts = in_camera(tabletop(boxes, pitch=0.0015, noise_m=0.0005, seed=1))
    u = np.round(f * pts[:, 0] / pts[:, 2] + (w - 1) / 2).astype(int)
    v = np.round(f * pts[:, 1] / pts[:, 2] + (h - 1) / 2).astype(int)
    ok = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    depth = np.full((h, w), np.inf)
    np.minimum.at(depth, (v[ok], u[ok]), pts[ok, 2])
    depth[~np.isfinite(depth)] = np.nan
    T = m.T
    image = T["sensor_msgs/msg/Image"](
        header=m.header(T0_NS, "camera_optical"),
        height=h,
        width=w,
        encoding="32FC1",
        is_bigendian=0,
        step=4 * w,
        data=np.frombuffer(depth.astype("<f4").tobytes(), dtype=np.uint8),
    )
    k = [f, 0.0, (w - 1) / 2, 0.0, f, (h - 1) / 2, 0.0, 0.0, 1.0]
    info = T["sensor_msgs/msg/CameraInfo"](
        header=m.header(T0_NS, "camera_optical"),
        height=h,
        width=w,
        distortion_model="plumb_bob",
        d=np.zeros(5),
        k=np.array(k),
        r=np.eye(3).ravel(),
        p=np.array([*k[:3], 0.0, *k[3:6], 0.0, *k[6:], 0.0]),
        binning_x=0,
        binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )
    return [
        ("/camera/depth/image_raw", "sensor_msgs/msg/Image", T0_NS, image),
        ("/camera/depth/camera_info", "sensor_msgs/msg/CameraInfo", T0_NS, info),
    ]


def test_a_depth_image_with_its_camera_info_gives_the_objects(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    boxes = boxes_of(rec.objects)
    messages = [x for x in demonstration(rec, m) if x[0] != "/objects"] + camera_messages(m, boxes, 0, frames=0)
    bag = write_bag(tmp_path / "depth", messages + depth_messages(m, boxes), m)
    (got,) = source(bag, cloud_topic="/camera/depth/image_raw").load()
    truth = {o.name: o for o in rec.objects}
    assert [o.name for o in got.objects] == ["A", "B", "C"]
    for o in got.objects:
        np.testing.assert_allclose(o.pose[:3], truth[o.name].pose[:3], atol=0.004)
    (info := messages + depth_messages(m, boxes)).pop()  # without its CameraInfo
    with pytest.raises(DataError, match=r"source.cloud_topic '/camera/depth/image_raw': the depth image has no"):
        source(write_bag(tmp_path / "noinfo", info, m), cloud_topic="/camera/depth/image_raw").load()


@pytest.mark.slow
def test_the_cli_learns_a_task_whose_objects_came_from_the_bags_clouds(tmp_path, m, synth):
    from tests.app.test_cli import FAST, lfd_cli, summary_of
    from tests.app.test_from_your_robot_cli import BAG_ARGS

    recs = [synth.recording(seed=s) for s in (1, 2, 3)]
    for i, rec in enumerate(recs):
        demo_bag(tmp_path / "bags", m, rec, seed=10 * i)
    args = [a for a in BAG_ARGS if not a.startswith("source.objects_topic")]
    run, home = tmp_path / "run", tmp_path / "home"
    lfd_cli(
        [
            "stage=learn",
            *args,
            f"source.path={tmp_path / 'bags'}",
            "source.cloud_topic=/camera/points",
            "perception=rgbd",
            "task=assembly",
            *FAST,
            f"hydra.run.dir={run}",
        ],
        tmp_path,
        home,
    )
    assert summary_of(run)["task"]["version"] == 1
    task = lfd.TaskLibrary(home / "library.sqlite").get("assembly")
    truth = {"left_pick_1": "A", "left_place_1": "C", "right_pick_1": "B"}
    for o in task.objects:
        if o.name in truth:
            errors = [
                np.linalg.norm(o.pose[:3] - x.pose[:3]) for r in recs for x in r.objects if x.name == truth[o.name]
            ]
            assert min(errors) < 0.004, (o.name, errors)


def test_a_cloud_already_in_the_base_frame_is_taken_as_it_is(tmp_path, m, synth):
    rec = synth.recording(seed=3)
    messages = [x for x in demonstration(rec, m) if x[0] != "/objects"]
    cloud = pointcloud2(m, T0_NS, "world", tabletop(boxes_of(rec.objects), seed=2))
    bag = write_bag(tmp_path / "world", [*messages, ("/points", "sensor_msgs/msg/PointCloud2", T0_NS, cloud)], m)
    (got,) = source(bag, cloud_topic="/points").load()
    truth = {o.name: o for o in rec.objects}
    for o in got.objects:
        np.testing.assert_allclose(o.pose[:3], truth[o.name].pose[:3], atol=0.004)
