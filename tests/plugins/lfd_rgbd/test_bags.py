"""scene=cloud on ROS 2 bags: a sensor_msgs/PointCloud2, and a depth Image with its CameraInfo."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.geometry import look_at
from lfd_rgbd.bags import read_bag_cloud
from tests.plugins.lfd_rgbd.clouds import tabletop

pytest.importorskip("rosbags", reason="the ROS extra (rosbags) is not installed")

CAMERA = {"position": [0.62, 0.0, 1.85], "target": [0.72, 0.0, 0.75]}
PERCEPTION = {"name": "rgbd", "workspace": [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]]}


def _store():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _header(store, frame: str):
    t = store.types
    return t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id=frame)


def _write(folder: Path, messages: list[tuple[str, str, object]], store, storage: str = "mcap") -> Path:
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(folder, version=9, storage_plugin=plugin) as writer:
        conns = {}
        for topic, kind, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, kind, typestore=store)
            writer.write(conns[topic], 1_000_000_000, store.serialize_cdr(msg, kind))
    return folder


def _camera_points() -> np.ndarray:
    pose = look_at(CAMERA["position"], CAMERA["target"])
    return (tabletop(seed=5) - pose[:3, 3]) @ pose[:3, :3]


def _pointcloud2(store, points: np.ndarray):
    t = store.types
    field = t["sensor_msgs/msg/PointField"]
    pts = np.asarray(points, dtype="<f4")
    return t["sensor_msgs/msg/PointCloud2"](
        header=_header(store, "camera_depth_optical_frame"),
        height=1,
        width=len(pts),
        fields=[field(name=k, offset=4 * i, datatype=7, count=1) for i, k in enumerate("xyz")],
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(pts),
        data=np.frombuffer(pts.tobytes(), dtype=np.uint8),
        is_dense=True,
    )


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_pointcloud2_bag_is_perceived(tmp_path, storage):
    store = _store()
    msg = _pointcloud2(store, _camera_points())
    bag = _write(tmp_path / "bag", [("/camera/depth/points", "sensor_msgs/msg/PointCloud2", msg)], store, storage)
    points, frame = read_bag_cloud(bag)
    assert frame == "camera_depth_optical_frame" and points.shape == (msg.width, 3)
    scene = lfd.create("scene", "cloud", path=str(bag), camera=CAMERA, perception=PERCEPTION)
    seen = scene.perceive()
    np.testing.assert_allclose(sorted(o.pose[0] for o in seen), [0.65, 0.65, 0.75], atol=0.003)


def test_depth_image_with_camera_info_is_back_projected(tmp_path):
    from lfd_pybullet.camera import DepthCamera
    from lfd_pybullet.layout import layout_from_params

    cam = DepthCamera(noise="none")
    layout = layout_from_params()
    depth_mm = np.nan_to_num(cam.render_depth(layout.observations(), layout) * 1000).round().astype("<u2")
    store = _store()
    t = store.types
    k = cam.intrinsics
    image = t["sensor_msgs/msg/Image"](
        header=_header(store, "camera"),
        height=cam.height,
        width=cam.width,
        encoding="16UC1",
        is_bigendian=0,
        step=2 * cam.width,
        data=np.frombuffer(depth_mm.tobytes(), dtype=np.uint8),
    )
    info = t["sensor_msgs/msg/CameraInfo"](
        header=_header(store, "camera"),
        height=cam.height,
        width=cam.width,
        distortion_model="plumb_bob",
        d=np.zeros(5),
        k=np.array([k["fx"], 0, k["cx"], 0, k["fy"], k["cy"], 0, 0, 1.0]),
        r=np.eye(3).ravel(),
        p=np.zeros(12),
        binning_x=0,
        binning_y=0,
        roi=t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )
    messages = [
        ("/camera/camera_info", "sensor_msgs/msg/CameraInfo", info),
        ("/camera/depth/image_raw", "sensor_msgs/msg/Image", image),
    ]
    bag = _write(tmp_path / "bag", messages, store)
    camera = {"position": list(cam.position), "target": list(cam.target)}
    seen = lfd.create("scene", "cloud", path=str(bag), camera=camera, perception=PERCEPTION).perceive()
    truth = {o.name: o for o in layout.observations()}
    assert len(seen) == 3
    for obj in seen:
        nearest = min(truth.values(), key=lambda o: np.linalg.norm(o.pose[:2] - obj.pose[:2]))
        assert np.linalg.norm(obj.pose[:3] - nearest.pose[:3]) < 0.003  # millimetre depth quantisation


def test_a_bag_without_a_cloud_is_refused(tmp_path):
    store = _store()
    msg = store.types["std_msgs/msg/String"](data="hello")
    bag = _write(tmp_path / "bag", [("/chatter", "std_msgs/msg/String", msg)], store)
    with pytest.raises(DataError, match="has no cloud to perceive"):
        read_bag_cloud(bag)
    with pytest.raises(DataError, match="has no topic '/camera/points' to perceive"):
        read_bag_cloud(bag, "/camera/points")


def _tf(store, parent: str, child: str, matrix: np.ndarray):
    from scipy.spatial.transform import Rotation

    t = store.types
    x, y, z, w = Rotation.from_matrix(matrix[:3, :3]).as_quat()
    return t["geometry_msgs/msg/TransformStamped"](
        header=_header(store, parent),
        child_frame_id=child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](x=matrix[0, 3], y=matrix[1, 3], z=matrix[2, 3]),
            rotation=t["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
        ),
    )


def test_the_camera_pose_from_the_bags_tf_chain(tmp_path):
    store = _store()
    pose = look_at(CAMERA["position"], CAMERA["target"])
    mount = np.eye(4)
    mount[:3, 3] = [0.0, 0.0, 1.0]  # base_link -> camera_mount: 1 m up; camera_mount -> optical: the rest
    optical = np.linalg.inv(mount) @ pose
    tf = store.types["tf2_msgs/msg/TFMessage"](
        transforms=[_tf(store, "base_link", "camera_mount", mount), _tf(store, "camera_mount", "camera_depth", optical)]
    )
    cloud = _pointcloud2(store, _camera_points())
    cloud.header.frame_id = "camera_depth"
    messages = [("/tf_static", "tf2_msgs/msg/TFMessage", tf), ("/points", "sensor_msgs/msg/PointCloud2", cloud)]
    bag = _write(tmp_path / "bag", messages, store)
    seen = lfd.create("scene", "cloud", path=str(bag), frame="tf", perception=PERCEPTION).perceive()
    np.testing.assert_allclose(sorted(o.pose[0] for o in seen), [0.65, 0.65, 0.75], atol=0.003)
    with pytest.raises(DataError, match="has no tf chain from 'world' to the camera's frame 'camera_depth'"):
        lfd.create("scene", "cloud", path=str(bag), frame="tf", base_frame="world", perception=PERCEPTION).perceive()


def test_tf_placement_needs_a_bag(tmp_path):
    from lfd.errors import ParameterError
    from tests.plugins.lfd_rgbd.clouds import write_pcd

    path = write_pcd(tmp_path / "view.pcd", tabletop(), "binary")
    with pytest.raises(ParameterError, match="is not a bag"):
        lfd.create("scene", "cloud", path=str(path), frame="tf", perception=PERCEPTION).perceive()
