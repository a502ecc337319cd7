"""``scene=sim`` perception, the YAML options of this plugin, and cheap registration."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from omegaconf import OmegaConf

import lfd
from lfd.errors import DataError, ParameterError
from lfd.quaternion import angle_deg
from lfd_pybullet.layout import DEFAULT_OBJECTS, layout_from_params, perceive, yaw_deg_of
from lfd_pybullet.scene import SimScene, footprints_overlap
from lfd_pybullet.source import SimSource
from tests.conftest import REPO

CONF = REPO / "conf"
DEFAULT = layout_from_params()


def test_default_scene_is_the_teaching_scene_plus_camera_noise():
    seen = lfd.create("scene", "sim", seed=3).perceive()
    assert [o.name for o in seen] == ["A", "B", "C"]
    for obj, true in zip(seen, DEFAULT.observations()):
        err = np.abs(obj.pose[:3] - true.pose[:3])
        assert 0 < err.max() < 0.01
        assert angle_deg(obj.pose[3:], true.pose[3:]) < 5
        assert np.linalg.norm(obj.pose[3:]) == pytest.approx(1.0)


def test_without_noise_or_displacement_the_truth_is_perceived():
    seen = SimScene(perception_noise_m=0.0, perception_noise_deg=0.0).perceive(seed=5)
    for obj, true in zip(seen, DEFAULT.observations()):
        assert np.allclose(obj.pose, true.pose) and np.allclose(obj.size, true.size)


def test_perception_is_seeded():
    scene = SimScene(displacement_m=0.1, rotation_deg=30.0)
    a, b, c = (scene.perceive(seed=s) for s in (1, 2, 1))
    assert all(np.array_equal(x.pose, z.pose) for x, z in zip(a, c))
    assert not np.allclose(a[0].pose, b[0].pose)
    assert np.array_equal(SimScene(seed=4).perceive()[0].pose, SimScene().perceive(seed=4)[0].pose)


def test_displacement_and_rotation_stay_within_their_limits_without_overlap():
    scene = SimScene(displacement_m=0.08, rotation_deg=25.0)
    shifts, turns = [], []
    for seed in range(60):
        truth = scene.layout(seed=seed)
        for i, a in enumerate(truth.objects):
            base = DEFAULT.box(a.name)
            shifts.append(np.linalg.norm(a.position - base.position))
            turns.append(abs(a.yaw_deg - base.yaw_deg))
            assert all(not footprints_overlap(a, b) for b in truth.objects[i + 1 :])
        seen = scene.perceive(seed=seed)
        for obj, true in zip(seen, truth.observations()):
            assert np.linalg.norm(obj.pose[:3] - true.pose[:3]) < 0.015
            assert abs(yaw_deg_of(obj.pose[3:]) - yaw_deg_of(true.pose[3:])) < 6
    assert max(shifts) <= 0.08 and max(shifts) > 0.06
    assert max(turns) <= 25.0 and max(turns) > 20.0


def test_overlap_is_detected_for_rotated_boxes():
    a, b = DEFAULT.box("A"), DEFAULT.box("C")
    assert not footprints_overlap(a, b)
    assert footprints_overlap(replace(a, position=b.position + [0.085, 0.0]), b)  # 5 mm into C
    assert not footprints_overlap(
        replace(a, position=b.position + [0.1, 0.0]), b
    )  # 1 cm apart: more than the 5 mm kept gap
    assert footprints_overlap(
        replace(a, position=b.position + [0.1, 0.0], yaw_deg=45.0), b
    )  # turned 45 deg, its corner reaches C


def test_an_impossible_arrangement_is_a_clear_error():
    crowded = {**DEFAULT_OBJECTS, "D": {"size": [0.5, 0.5, 0.05], "position": [0.75, 0.0], "yaw_deg": 0.0, "mass": 1.0}}
    with pytest.raises(DataError, match=r"SimScene could not lay out the boxes without overlap.*Lower displacement_m"):
        SimScene(objects=crowded, displacement_m=0.05).perceive()


def test_scene_parameters_are_checked():
    with pytest.raises(
        ParameterError, match=r"The 'displacement_m' parameter of SimScene must be a float in \[0, 0.5\]"
    ):
        SimScene(displacement_m=-0.1).perceive()
    with pytest.raises(
        ParameterError, match=r"The 'objects' parameter of SimScene must describe the boxes 'A', 'B' and 'C'"
    ):
        SimScene(objects={"A": DEFAULT_OBJECTS["A"]}).perceive()


def test_camera_noise_has_the_configured_spread():
    rng = np.random.default_rng(0)
    true = DEFAULT.observations()[0]
    seen = [perceive([true], rng, 0.004, 2.0)[0] for _ in range(2000)]
    pos = np.array([o.pose[:3] for o in seen]) - true.pose[:3]
    assert pos.std(axis=0) == pytest.approx([0.004] * 3, rel=0.1)
    angles = angle_deg(np.array([o.pose[3:] for o in seen]), true.pose[3:])
    assert np.sqrt(np.mean(angles**2)) == pytest.approx(2.0, rel=0.1)


@pytest.mark.parametrize(("group", "cls"), [("source", SimSource), ("scene", SimScene)])
def test_yaml_lists_every_parameter_with_its_default(group, cls):
    raw = OmegaConf.load(CONF / group / "sim.yaml")
    primary = OmegaConf.load(CONF / "config.yaml")
    cell, camera = primary.cell, primary.camera  # the teaching cell and its camera, said once in the primary config
    truth = OmegaConf.load(CONF / "perception" / "truth.yaml")
    node = OmegaConf.create({"seed": 7, "cell": cell, "camera": camera, "perception": truth, group: raw})
    cfg = OmegaConf.to_container(node[group], resolve=True)
    assert cfg.pop("name") == "sim"
    assert sorted(cfg) == sorted(cls.param_names())
    assert cfg.pop("perception")["name"] == "truth"  # ${perception}: the configured perception
    assert cfg.pop("camera")["noise"] == "kinect"  # ${camera}
    assert cfg.pop("seed") == 7  # ${seed} interpolation
    assert cfg.pop("objects") == DEFAULT_OBJECTS  # the None default means exactly these boxes
    defaults = cls.default_params()
    assert cfg == {k: v for k, v in defaults.items() if k in cfg}
    stage = lfd.create(group, "sim", **cfg, seed=7, objects=DEFAULT_OBJECTS)
    assert isinstance(stage, cls)


def test_registering_does_not_import_pybullet():
    code = (
        "import sys, lfd; from lfd.plugins import get_plugin_manager; get_plugin_manager(); "
        "import lfd_pybullet; print(lfd.available('source'), lfd.available('scene')); "
        "print(sorted(m for m in ('pybullet', 'pybullet_data', 'lfd_pybullet.world') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "'sim'" in out.splitlines()[0]
    assert out.splitlines()[1] == "[]"
