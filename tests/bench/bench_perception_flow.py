"""The whole flow with perceived objects: perception=rgbd beside perception=truth.

Run from the repository root::

    python -m tests.bench.bench_perception_flow              # 20 seeds
    python -m tests.bench.bench_perception_flow --seeds 5

Per perception (``truth``: the simulator's boxes with its 2 mm / 1 degree noise; ``rgbd``: the boxes found in
the simulated depth camera's view, ``camera.noise=kinect``): a task is learned from 5 simulated teachers
(seed 0) whose recordings hold the objects that perception gave at their start (as the paper's data
acquisition stores them), stored in a task library of its own; then, per seed, ``scene=sim`` lays the
boxes out anew (moved by up to 5 cm, turned by up to 20 degrees), the same perception perceives them,
:func:`lfd.online.matching.match` looks the task up, and ``executor=pybullet`` executes it on the perceived
scene. Printed: how often the match found the task, and the success rate, per perception.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import lfd
from lfd.errors import NoMatchError
from lfd.io.library import TaskLibrary
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.task import assemble_task
from lfd.online.matching import match
from lfd_pybullet.layout import DEFAULT_OBJECTS
from tests.bench.bench_perception import rgbd_params

PERCEPTIONS = {"truth": {"name": "truth"}, "rgbd": {"name": "rgbd", **rgbd_params(), "objects": DEFAULT_OBJECTS}}


def learned(perception: dict):
    source = lfd.create("source", "sim", n_teachers=5, seed=0, perception=perception)
    recordings = source.load(seed=0)
    stages = LearningStages(
        dtw=lfd.create("dtw", "numba"),
        compute=lfd.create("compute", "local"),
        selector=lfd.create("selector", "paper"),
        gmm=lfd.create("gmm", "numpy", random_state=0),  # conf/gmm/numpy.yaml's n_components: auto
    )
    results = learn_arms(recordings, stages, 400)
    seg = lfd.create("segmenter", "gripper").segment(recordings, results)
    return assemble_task("assembly", seg, results, {"recordings": [r.name for r in recordings]})


def run(seeds: int = 20) -> dict[str, dict[str, float]]:
    out = {}
    executor = lfd.create("executor", "pybullet", render=False)
    for label, perception in PERCEPTIONS.items():
        started = time.perf_counter()
        task = learned(perception)
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "library.sqlite"
            with TaskLibrary(path) as lib:
                lib.add(task)
            found = done = 0
            for seed in range(seeds):
                scene = lfd.create(
                    "scene", "sim", displacement_m=0.05, rotation_deg=20.0, seed=seed, perception=perception
                )
                objects = scene.perceive(seed=seed)
                try:
                    with TaskLibrary(path) as lib:
                        result = match(lib, objects)
                except NoMatchError:
                    continue
                found += 1
                done += bool(executor.execute(result.loaded or task, objects).success)
        out[label] = {"matched": found / seeds, "success": done / seeds, "seconds": time.perf_counter() - started}
    getattr(executor, "close", lambda: None)()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    for label, row in run(args.seeds).items():
        print(
            f"perception={label:5s}  matched {row['matched']:6.0%}  success {row['success']:6.0%}  "
            f"({row['seconds']:.0f} s)"
        )


if __name__ == "__main__":
    main()
