"""Benchmark of the online phase: success under moved objects, and matching among 1000 tasks.

Run from the repository root::

    python -m tests.bench.bench_online            # 50 scenes per condition, pybullet
    python -m tests.bench.bench_online --quick    # 10 scenes per condition
    python -m tests.bench.bench_online --executor dryrun --n-components 6

1. A task is learned the way the flow learns it: simulated teachers
   (``source=sim``, 5 teachers, seed 0), :func:`lfd.learning.arms.learn_arms` with ``dtw=numba``, ``compute=local``,
   ``selector=paper``, ``gmm=numpy`` (``--n-components``, default
   ``n_components`` of ``conf/gmm/numpy.yaml``), GMR, then ``segmenter=gripper`` and
   :func:`lfd.learning.task.assemble_task`.
2. Success rate of the executor over seeded scenes in which every box is moved
   by exactly 0, 2, 5 and 10 cm (random direction) and turned by 0 or ±20
   degrees, with the simulated camera's noise (2 mm, 1 degree): plain replay
   (``adapt=false``, the paper) next to the adapted reproduction.
3. ``lfd.online.matching.match(library, scene)`` among 1000 stored tasks (median of 20 calls) next to a
   naive match that loads every task (ratio printed).

In the suite (``python -m tests.bench``), :func:`run` takes 10 scenes per
condition (3 with ``--quick``); the figures for the issue come from this
module's own 50 scenes.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import lfd
from lfd.geometry import distinct_objects, footprint_gap
from lfd.io.library import TaskLibrary
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.task import assemble_task
from lfd.online.matching import best_match, match
from lfd.types import Candidate, ObjectObservation
from lfd_pybullet.layout import layout_from_params, perceive

DISPLACEMENTS_M = (0.0, 0.02, 0.05, 0.10)
ROTATIONS_DEG = (0.0, 20.0)


def default_n_components() -> int:
    """``n_components`` as shipped in ``conf/gmm/numpy.yaml`` (what ``python -m lfd`` uses)."""
    from omegaconf import OmegaConf

    return int(OmegaConf.load(Path(__file__).resolve().parents[2] / "conf" / "gmm" / "numpy.yaml").n_components)


def learned_task(n_components: int, seed: int = 0):
    recordings = lfd.create("source", "sim", n_teachers=5, seed=seed).load(seed=seed)
    stages = LearningStages(
        dtw=lfd.create("dtw", "numba"),
        compute=lfd.create("compute", "local"),
        selector=lfd.create("selector", "paper"),
        gmm=lfd.create("gmm", "numpy", n_components=n_components, random_state=seed),
    )
    results = learn_arms(recordings, stages, 400)
    seg = lfd.create("segmenter", "gripper").segment(recordings, results)
    return assemble_task("assembly", seg, results, {"recordings": [r.name for r in recordings]})


def scene(displacement_m: float, rotation_deg: float, seed: int) -> tuple[ObjectObservation, ...]:
    """The default boxes, each moved by exactly ``displacement_m`` and turned by ±``rotation_deg``; no overlaps."""
    rng = np.random.default_rng(seed)
    layout = layout_from_params()
    while True:
        boxes = []
        for obj in layout.observations():
            angle = rng.uniform(0, 2 * np.pi)
            yaw = np.radians(rotation_deg) * rng.choice([-1.0, 1.0])
            pose = obj.pose.copy()
            pose[:2] += displacement_m * np.array([np.cos(angle), np.sin(angle)])
            pose[3:] = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
            boxes.append(ObjectObservation(obj.name, pose, obj.size))
        if all(footprint_gap(a, b) > 0.03 for i, a in enumerate(boxes) for b in boxes[i + 1 :]):
            return perceive(boxes, rng, 0.002, 1.0)


def success_rates(task, executor_name: str, n_scenes: int) -> list[dict]:
    executors = {
        mode: lfd.create(
            "executor",
            executor_name,
            adapt=(mode == "adapted"),
            **({"render": False} if executor_name == "pybullet" else {}),
        )
        for mode in ("replay", "adapted")
    }
    rows = []
    print(f"\nsuccess rate of executor={executor_name} over {n_scenes} scenes per condition")
    print(
        f"{'displacement':>12} {'rotation':>8} {'plain replay':>13} {'adapted':>8} {'s/run':>6}   "
        "most failed checks (replay | adapted)"
    )
    for d in DISPLACEMENTS_M:
        for r in ROTATIONS_DEG:
            wins = {"replay": 0, "adapted": 0}
            failed: dict[str, dict[str, int]] = {"replay": {}, "adapted": {}}
            start = time.perf_counter()
            for s in range(n_scenes):
                objects = scene(d, r, seed=1000 + s)
                for mode, ex in executors.items():
                    report = ex.execute(task, objects)
                    wins[mode] += report.success
                    for name in report.failed:
                        failed[mode][name] = failed[mode].get(name, 0) + 1
            per_run = (time.perf_counter() - start) / (2 * n_scenes)
            worst = " | ".join(
                ", ".join(f"{k} x{v}" for k, v in sorted(f.items(), key=lambda kv: -kv[1])[:2]) or "-"
                for f in failed.values()
            )
            print(
                f"{d * 100:>10.0f}cm {r:>7.0f}° {wins['replay'] / n_scenes:>12.0%} {wins['adapted'] / n_scenes:>8.0%}"
                f" {per_run:>6.2f}   {worst}"
            )
            rows.append(
                {
                    "case": f"success {d * 100:.0f} cm {r:.0f} deg",
                    "executor": executor_name,
                    "scenes": n_scenes,
                    "replay_pct": round(100 * wins["replay"] / n_scenes, 1),
                    "adapted_pct": round(100 * wins["adapted"] / n_scenes, 1),
                    "seconds_per_run": round(per_run, 2),
                    "note": worst,
                }
            )
    for ex in executors.values():
        getattr(ex, "close", lambda: None)()
    return rows


def match_timing(task, n_tasks: int = 1000, repeats: int = 20) -> dict:
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "library.sqlite"
        with TaskLibrary(path) as lib:
            start = time.perf_counter()
            lib.add(task)
            for i in range(n_tasks - 1):  # other tasks: the same boxes elsewhere on the table
                angle, dist = rng.uniform(0, 2 * np.pi), rng.uniform(0.15, 0.4)
                shift = np.r_[dist * np.cos(angle), dist * np.sin(angle), np.zeros(5)]
                objs = tuple(dataclasses.replace(o, pose=o.pose + shift) for o in task.objects)
                lib.add(dataclasses.replace(task, name=f"task-{i:04d}", objects=objs))
            fill = time.perf_counter() - start
            seen = scene(0.02, 0.0, seed=7)
        import scipy.optimize  # noqa: F401  (imported once per process; not the library's cost)

        with TaskLibrary(path) as lib:  # a fresh connection: the first match reads the object summary
            t0 = time.perf_counter()
            match(lib, seen)
            cold = time.perf_counter() - t0
            fast = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                result = match(lib, seen)
                fast.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            tasks = [lib.get(s.name, s.version) for s in lib.list()]  # naive: deserialise everything
            naive_result = best_match(
                [Candidate(t.name, t.version, distinct_objects(t.objects, t.labels)) for t in tasks], seen
            )
            naive = time.perf_counter() - t0
    fast_ms = statistics.median(fast) * 1000
    print(
        f"\nlfd.online.matching.match among {n_tasks} tasks: first call {cold * 1000:.1f} ms, "
        f"then median {fast_ms:.1f} ms "
        f"over {repeats} calls "
        f"(best: {result.task!r} score {result.score:.3f}); naive load-all match {naive * 1000:.0f} ms "
        f"(same answer: {naive_result.task == result.task}) -> {naive * 1000 / fast_ms:.0f}x faster; "
        f"filling the library took {fill:.1f} s ({fill / n_tasks * 1000:.1f} ms per add)"
    )
    return {
        "case": f"match among {n_tasks} tasks",
        "seconds": round(fast_ms / 1000, 4),
        "first_call_s": round(cold, 4),
        "naive_s": round(naive, 3),
        "time_vs_naive": round(fast_ms / 1000 / naive, 4),
        "note": f"median of {repeats}; best {result.task!r} score {result.score:.3f}",
    }


def run(quick: bool) -> list[dict]:
    """Suite rows: success rates over 10 scenes per condition (3 when quick), and the 1000-task match."""
    task = learned_task(default_n_components())
    return [*success_rates(task, "pybullet", 3 if quick else 10), match_timing(task)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 scenes per condition instead of 50")
    parser.add_argument("--scenes", type=int, default=None, help="scenes per condition")
    parser.add_argument("--executor", default="pybullet", choices=("pybullet", "dryrun"))
    parser.add_argument(
        "--n-components",
        type=int,
        default=default_n_components(),
        help="GMM components of the learned task (default: conf/gmm/numpy.yaml)",
    )
    args = parser.parse_args()
    n_scenes = args.scenes or (10 if args.quick else 50)
    start = time.perf_counter()
    task = learned_task(args.n_components)
    print(
        f"learned the task from 5 simulated teachers (gmm=numpy, n_components={args.n_components}) "
        f"in {time.perf_counter() - start:.1f} s: "
        + ", ".join(f"{a.arm} {a.kind} {a.object_id}" for a in task.actions if a.kind in ("grasp", "release"))
    )
    success_rates(task, args.executor, n_scenes)
    match_timing(task)


if __name__ == "__main__":
    main()
