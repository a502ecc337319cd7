"""Benchmark of corrective demonstrations: a too-low carry repaired by showing only that carry again.

Run from the repository root::

    python -m tests.bench.bench_correct              # 50 seeds
    python -m tests.bench.bench_correct --seeds 10

1. A task is learned as ``python -m lfd`` learns it (5 simulated teachers, seed 0;
   :func:`tests.bench.bench_online.learned_task`).
2. Per seed ``s``: the simulated teacher puts a known fault into the left arm's
   carry (:func:`lfd_pybullet.faults.low_carry`, a sag of 9-13 cm drawn from the seed, so
   that the carried box A runs into C); the scene is perceived anew (boxes moved by up
   to 2 cm and turned by up to 5 degrees, camera noise). The faulty task is previewed
   (pybullet, no frames); then a fresh simulated teacher (``sim-teacher-<1000 + s>``,
   no mistake) demonstrates the arm once more, its carry is cut out and
   :func:`lfd.learning.correction_fit.correct_task` refits that carry; the corrected
   task is previewed on the same scene. Success before and after are counted.
3. Time: the correction's own computation (``correct_task``) next to a full relearn
   (``learn_arms`` + ``segmenter=gripper`` + ``assemble_task`` on the 5 recordings plus
   the new demonstration), interleaved, median of 5 each; and each with its recording.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

import lfd
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.correction_fit import correct_task
from lfd.learning.task import assemble_task
from lfd_pybullet.faults import low_carry
from tests.bench.bench_online import default_n_components, learned_task


def cpu() -> str:
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def relearn(recordings, n_components: int):
    stages = LearningStages(
        dtw=lfd.create("dtw", "numba"),
        compute=lfd.create("compute", "local"),
        selector=lfd.create("selector", "paper"),
        gmm=lfd.create("gmm", "numpy", n_components=n_components, random_state=0),
    )
    results = learn_arms(recordings, stages, 400)
    seg = lfd.create("segmenter", "gripper").segment(recordings, results)
    return assemble_task("assembly", seg, results, {})


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    args = ap.parse_args(argv)
    k = default_n_components()
    t0 = time.perf_counter()
    task = learned_task(k)
    recordings = lfd.create("source", "sim", n_teachers=5, seed=0).load(seed=0)
    print(f"learned the task from 5 simulated teachers in {time.perf_counter() - t0:.1f} s; CPU: {cpu()}")
    executor = lfd.create("executor", "pybullet", render=False)
    teacher = lfd.create("source", "sim", n_teachers=1, mistake_probability=0.0)
    dtw, gmm = lfd.create("dtw", "numba"), lfd.create("gmm", "numpy", n_components=k, random_state=0)
    before, after, record_s, correct_s, failed_after = [], [], [], [], []
    for s in range(args.seeds):
        rng = np.random.default_rng([s, 13])
        faulty = low_carry(task, "left", depth_m=float(rng.uniform(0.09, 0.13)))
        scene = lfd.create("scene", "sim", displacement_m=0.02, rotation_deg=5.0).perceive(seed=s)
        report = executor.preview(faulty, scene)
        before.append(report.success)
        t1 = time.perf_counter()
        correction = teacher.load(seed=0, start=1000 + s)[0]
        t2 = time.perf_counter()
        fixed, _ = correct_task(faulty, "left", "carry", correction, dtw, gmm)
        t3 = time.perf_counter()
        record_s.append(t2 - t1)
        correct_s.append(t3 - t2)
        report = executor.preview(fixed, scene)
        after.append(report.success)
        if not report.success:
            failed_after.append((s, report.failed))
        print(f"  seed {s:2d}: before {before[-1]!s:5}  after {after[-1]!s:5}", flush=True)
    executor.close()
    # time: the correction's computation next to a full relearn on one more demonstration (interleaved)
    more = [*recordings, teacher.load(seed=0, start=999)[0]]
    fix_times, learn_times = [], []
    faulty = low_carry(task, "left", 0.11)
    for _ in range(5):
        t1 = time.perf_counter()
        correct_task(faulty, "left", "carry", more[-1], dtw, gmm)
        t2 = time.perf_counter()
        relearn(more, k)
        t3 = time.perf_counter()
        fix_times.append(t2 - t1)
        learn_times.append(t3 - t2)
    fix, learn, rec = statistics.median(fix_times), statistics.median(learn_times), statistics.median(record_s)
    n = args.seeds
    print()
    print(f"| {n} seeds (CPU: {cpu()}) | success |")
    print("|---|---|")
    print(f"| faulty task (left carry sagging 9-13 cm) | {sum(before)}/{n} ({100 * sum(before) / n:.0f} %) |")
    print(f"| after one corrective demonstration of that carry | {sum(after)}/{n} ({100 * sum(after) / n:.0f} %) |")
    print()
    print("| time (median) | correction | full relearn (5 + 1 demonstrations) | ratio |")
    print("|---|---|---|---|")
    print(f"| computation | {fix * 1000:.0f} ms | {learn * 1000:.0f} ms | {learn / fix:.0f}x |")
    print(
        f"| with the new recording (one carry / one whole demonstration: {rec:.2f} s) | {fix + rec:.2f} s | "
        f"{learn + rec:.2f} s | {(learn + rec) / (fix + rec):.1f}x |"
    )
    if failed_after:
        print("still failing after the correction:", failed_after)


if __name__ == "__main__":
    main()
