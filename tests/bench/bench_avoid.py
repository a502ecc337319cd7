"""Benchmark of obstacle avoidance: 50 seeded scenes with a post standing on the learned path.

Run from the repository root::

    python -m tests.bench.bench_avoid              # 50 scenes
    python -m tests.bench.bench_avoid --seeds 10

1. A task is learned as ``python -m lfd`` learns it (5 simulated teachers, seed 0;
   :func:`tests.bench.bench_online.learned_task`).
2. Per seed ``s`` and arm: the scene is perceived anew (boxes moved by up to 2 cm, turned
   by up to 5 degrees, camera noise); a post (4-6 cm square) is stood on the table under
   the arm's carry, its top 2-5 cm above the carried box's bottom
   (:func:`lfd_pybullet.faults.obstacle_on_path`, at a seeded place among the carry samples
   farthest from the grasp and the release). The left carry (A onto C, about 32 cm) leaves
   room to go over the post; the right one (B next to C, about 19 cm with an 8 cm box) does
   not: the post stands within 10 cm of the release, closer than the box's half width plus
   the clearance, so the expected outcome there is a refusal before anything moves.
3. The task is previewed on the pybullet cell with ``executor.avoid=false`` (played as
   learned) and ``true`` (bent around the post, ``clearance_m`` 5 cm). Counted: success
   (every check, ``no_collision`` included), collisions, runs refused before moving (no
   collision-free path within the limits), and the closest the arm and its box came to
   the post (pybullet's closest points), per arm.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import lfd
from lfd_pybullet.faults import obstacle_on_path
from tests.bench.bench_correct import cpu
from tests.bench.bench_online import default_n_components, learned_task


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    args = ap.parse_args(argv)
    task = learned_task(default_n_components())
    executors = {avoid: lfd.create("executor", "pybullet", render=False, avoid=avoid) for avoid in (False, True)}
    rows: dict[tuple[str, bool], list[dict]] = {}
    for s, arm in ((s, arm) for s in range(args.seeds) for arm in ("left", "right")):
        rng = np.random.default_rng([s, 29])
        scene = lfd.create("scene", "sim", displacement_m=0.02, rotation_deg=5.0).perceive(seed=s)
        post = obstacle_on_path(
            task,
            scene,
            arm,
            width_m=float(rng.uniform(0.04, 0.06)),
            overlap_m=float(rng.uniform(0.02, 0.05)),
            share=float(rng.uniform(0.0, 1.0)),
        )
        for avoid, ex in executors.items():
            rep = ex.preview(task, scene, obstacles=[post])
            row = {
                "success": rep.success,
                "collision": not rep.checks.get("no_collision", True) and not rep.details.get("infeasible"),
                "refused": bool(rep.details.get("infeasible")),
                "clearance": rep.details.get("obstacle_clearance_m", {}).get(arm),
                "failed": rep.failed,
            }
            rows.setdefault((arm, avoid), []).append(row)
        a, b = rows[(arm, False)][-1], rows[(arm, True)][-1]
        print(
            f"  seed {s:2d} {arm:5}: as learned {a['success']!s:5} ({a['clearance']:.3f} m)  avoided "
            f"{b['success']!s:5} " + ("refused" if b["refused"] else f"({b['clearance']:.3f} m)"),
            flush=True,
        )
    for ex in executors.values():
        ex.close()
    print()
    print(
        f"| {args.seeds} scenes, post on the carry (CPU: {cpu()}) | success | collision | refused before moving "
        "| closest to the post (median, min) |"
    )
    print("|---|---|---|---|---|")
    for arm in ("left", "right"):
        for avoid in (False, True):
            got = rows.get((arm, avoid), [])
            if not got:
                continue
            n = len(got)
            near = [r["clearance"] for r in got if r["clearance"] is not None]
            closest = f"{statistics.median(near) * 1000:.0f} mm, {min(near) * 1000:.0f} mm" if near else "-"
            label = f"{arm} arm, {'avoid=true' if avoid else 'avoid=false (as learned)'}"
            print(
                f"| {label} | {sum(r['success'] for r in got)}/{n} | {sum(r['collision'] for r in got)}/{n} | "
                f"{sum(r['refused'] for r in got)}/{n} | {closest} |"
            )


if __name__ == "__main__":
    main()
