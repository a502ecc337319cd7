"""Benchmark of ``perception=rgbd`` against the simulator's truth, and its time per frame.

Run from the repository root::

    python -m tests.bench.bench_perception                  # 50 seeded scenes, camera.noise=kinect
    python -m tests.bench.bench_perception --scenes 10 --noise none

Per seed ``s``: the cell's boxes A, B, C are moved by up to ``--displacement`` (5 cm) and turned by up
to ``--rotation`` (45 degrees) as ``scene=sim`` does (``scene.displacement_m``, ``scene.rotation_deg``);
the simulated depth camera (``camera.*`` defaults: 640 x 480, 43 degrees vertical) renders them once,
its noise model is applied (seeded), and ``perception=rgbd`` (the shipped ``conf/perception/rgbd.yaml``)
finds the boxes. Errors: position (3-D distance of the centres), yaw modulo 90 degrees (the boxes
are square: their symmetry), size (the largest of the three extents' errors, with the footprint
sides matched regardless of which is called x). Time: ``perceive`` alone (rendering aside), median
and 95th percentile over the scenes, on however many cores the machine has.
"""

from __future__ import annotations

import argparse
import platform
import time
from typing import Any

import numpy as np
from omegaconf import OmegaConf

import lfd
from lfd_pybullet.camera import camera_from_params
from lfd_pybullet.layout import DEFAULT_OBJECTS, layout_from_params
from lfd_pybullet.scene import arrange


def rgbd_params() -> dict[str, Any]:
    """The shipped perception=rgbd options, with the cell's objects and seed 0."""
    from importlib import resources

    text = resources.files("lfd.conf").joinpath("perception/rgbd.yaml").read_text()
    node = OmegaConf.create(text)
    node.objects = None
    node.seed = 0
    params: dict[str, Any] = OmegaConf.to_container(node)  # type: ignore[assignment]
    params.pop("name")
    params["objects"] = DEFAULT_OBJECTS
    return params


def yaw_deg(pose: np.ndarray) -> float:
    x, y, z, w = pose[3:]
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def errors(seen: Any, truth: Any, symmetry_deg: float = 90.0) -> dict[str, float]:
    """position_error_m, yaw_error_deg (modulo ``symmetry_deg``), size_error_m of one object."""
    d = (yaw_deg(seen.pose) - yaw_deg(truth.pose)) % symmetry_deg
    s, t = np.asarray(seen.size), np.asarray(truth.size)
    s_fp, t_fp = np.sort(s[:2]), np.sort(t[:2])
    return {
        "position_error_m": float(np.linalg.norm(seen.pose[:3] - truth.pose[:3])),
        "yaw_error_deg": float(min(d, symmetry_deg - d)),
        "size_error_m": float(max(np.max(np.abs(s_fp - t_fp)), abs(s[2] - t[2]))),
    }


def run(scenes: int = 50, noise: str = "kinect", displacement: float = 0.05, rotation: float = 45.0) -> dict:
    camera = camera_from_params({"noise": noise}, "bench")
    base = layout_from_params()
    rows: list[dict[str, float]] = []
    seconds, missed = [], 0
    for seed in range(scenes):
        layout = arrange(base, np.random.default_rng([seed, 0]), displacement, rotation)
        truth = {o.name: o for o in layout.observations()}
        cloud = camera.cloud(camera.render_depth(tuple(truth.values()), layout), np.random.default_rng([seed, 2]))
        stage = lfd.create("perception", "rgbd", **rgbd_params())
        started = time.perf_counter()
        seen = stage.perceive(cloud)
        seconds.append(time.perf_counter() - started)
        named = {o.name: o for o in seen}
        for name, obj in truth.items():
            if name in named:
                rows.append(errors(named[name], obj))
            else:
                missed += 1
    out: dict[str, Any] = {"scenes": scenes, "noise": noise, "objects": len(rows), "missed": missed}
    for key in ("position_error_m", "yaw_error_deg", "size_error_m"):
        values = np.array([r[key] for r in rows])
        out[key] = {"median": float(np.median(values)), "p95": float(np.percentile(values, 95))}
    out["seconds_per_frame"] = {"median": float(np.median(seconds)), "p95": float(np.percentile(seconds, 95))}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", type=int, default=50)
    parser.add_argument("--noise", choices=("kinect", "none"), default="kinect")
    parser.add_argument("--displacement", type=float, default=0.05)
    parser.add_argument("--rotation", type=float, default=45.0)
    args = parser.parse_args()
    result = run(args.scenes, args.noise, args.displacement, args.rotation)
    print(f"perception=rgbd over {result['scenes']} scenes, camera.noise={result['noise']}, {platform.processor()}")
    print(f"objects found {result['objects']}, missed {result['missed']}")
    for key, unit, scale in (
        ("position_error_m", "mm", 1000),
        ("yaw_error_deg", "deg", 1),
        ("size_error_m", "mm", 1000),
        ("seconds_per_frame", "ms", 1000),
    ):
        r = result[key]
        print(f"{key:20s} median {r['median'] * scale:7.2f} {unit}   95th {r['p95'] * scale:7.2f} {unit}")


if __name__ == "__main__":
    main()
