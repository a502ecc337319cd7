"""Benchmark of joint-space planning (issue 23): seeded tall posts by the action points, band vs auto.

Run from the repository root::

    python -m tests.bench.bench_plan                       # 50 tall-post scenes, 10 short-post seeds
    python -m tests.bench.bench_plan --seeds 20 --short-seeds 5 --reference-s 5

On two cores, the scenes can be shared by two processes that append their rows to one file, and
the table printed from it afterwards::

    python -m tests.bench.bench_plan --first 0 --seeds 25 --rows /tmp/plan.jsonl &
    python -m tests.bench.bench_plan --first 25 --seeds 25 --short-seeds 0 --rows /tmp/plan.jsonl &
    wait; python -m tests.bench.bench_plan --table /tmp/plan.jsonl

1. A task is learned as ``python -m lfd`` learns it (5 simulated teachers, seed 0).
2. Per seed ``s``: the scene is perceived anew (boxes moved by up to 2 cm, turned by up to 5
   degrees, camera noise) and one tall post (30-40 cm high, 4-6 cm wide) stands 10-20 cm from one
   of the task's action points (:func:`lfd_pybullet.faults.tall_post`), ``clearance_m`` 5 cm.
3. Previewed on the pybullet cell with ``executor.planner=band``, ``auto`` (the default tilt
   limit, 30 degrees) and ``auto`` with ``max_tilt_deg=180``; and a reference run with a longer
   budget (``planner=auto``, ``planning_time_s=--reference-s``) that says which scenes are
   solvable within the default limits. Counted: success (every check), collision (a contact in
   the run), refused before moving; the closest approach (pybullet's closest points of every
   link and the held box to the post), the held box's largest tilt, planning time per planned
   arm and the deviation from the learned path.
4. The short-post scenes of :mod:`tests.bench.bench_avoid` (a post under each arm's carry):
   ``band`` against ``auto``.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd_pybullet.faults import obstacle_on_path, tall_post
from tests.bench.bench_correct import cpu
from tests.bench.bench_online import learned_task

CONFIGS: dict[str, dict[str, Any]] = {
    "band": {"planner": "band"},
    "auto": {"planner": "auto"},
    "auto, max_tilt_deg=180": {"planner": "auto", "max_tilt_deg": 180.0},
}


def _row(rep: lfd.types.ExecutionReport, arm: str) -> dict:
    av = rep.details.get("avoidance", {})
    planned = [a for a in av.values() if a.get("planner") == "ompl"]
    refused = bool(rep.details.get("infeasible"))
    return {
        "success": rep.success,
        "collision": not refused and bool(rep.details.get("collisions")),
        "refused": refused,
        "closest": rep.details.get("obstacle_clearance_m", {}).get(arm),
        "tilt": max([a.get("max_tilt_deg", 0.0) for a in av.values()] or [0.0]),
        "planning": [a["planning_s"] for a in planned],
        "deviation": max([a.get("max_deviation_m", 0.0) for a in av.values()] or [0.0]),
        "why": rep.details.get("infeasible", ""),
    }


def _median(xs: list[float], scale: float = 1.0, unit: str = "") -> str:
    return f"{statistics.median(xs) * scale:.2f}{unit}" if xs else "-"


def _table(rows: dict[str, list[dict]], solvable: list[bool], title: str) -> None:
    n = len(solvable)
    print(
        f"| {title} | success | success over the {sum(solvable)} solvable | collision | refused before moving "
        "| closest to the post (median, min) | largest tilt (max) | planning s per planned arm (median, max) "
        "| deviation m (median) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for label, got in rows.items():
        near = [r["closest"] for r in got if r["closest"] is not None]
        closest = f"{statistics.median(near) * 1000:.0f} mm, {min(near) * 1000:.0f} mm" if near else "-"
        plans = [p for r in got if not r["refused"] for p in r["planning"]]  # the plans that were played
        refusing = [p for r in got if r["refused"] for p in r["planning"]]
        moved = [r for r in got if not r["refused"]]
        ok_solvable = sum(r["success"] for r, s in zip(got, solvable) if s)
        planning = f"{_median(plans)}, {max(plans):.2f}" if plans else "-"
        planning += f" ({_median(refusing)} to refuse)" if refusing else ""
        print(
            f"| {label} | {sum(r['success'] for r in got)}/{n} | {ok_solvable}/{sum(solvable)} | "
            f"{sum(r['collision'] for r in got)}/{n} | {sum(r['refused'] for r in got)}/{n} | {closest} | "
            f"{max([r['tilt'] for r in moved] or [0.0]):.0f} deg | {planning} | "
            f"{_median([r['deviation'] for r in moved])} |"
        )


def _save(path: str | None, kind: str, seed: int, arm: str, label: str, row: dict, reference_s: float) -> None:
    if path:
        with open(path, "a") as f:
            f.write(
                json.dumps({"kind": kind, "seed": seed, "arm": arm, "label": label, "reference_s": reference_s, **row})
                + "\n"
            )


def print_tables(path: str) -> None:
    """The tables of the rows a run (or several) appended to ``path``."""
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    by = {(r["kind"], r["seed"], r["arm"], r["label"]): r for r in rows}
    labels = [*CONFIGS]
    # the scenes every configuration and the reference ran on (a run stopped part-way leaves the rest out)
    tall = sorted(
        {(r["seed"], r["arm"]) for r in rows if r["kind"] == "tall"}
        - {(s, a) for _, s, a, _ in by for lb in [*labels, "reference"] if ("tall", s, a, lb) not in by}
    )
    solvable = [bool(by.get(("tall", s, a, "reference"), {}).get("success")) for s, a in tall]
    ref = next((r["reference_s"] for r in rows if r["label"] == "reference"), float("nan"))
    table = {lb: [by[("tall", s, a, lb)] for s, a in tall if ("tall", s, a, lb) in by] for lb in labels}
    print()
    _table(table, solvable, f"{len(tall)} scenes, a tall post by an action point (CPU: {cpu()}; reference {ref:g} s)")
    short = sorted(
        (s, a)
        for s, a in {(r["seed"], r["arm"]) for r in rows if r["kind"] == "short"}
        if all(("short", s, a, lb) in by for lb in ("band", "auto"))
    )
    if short:
        print()
        got = {lb: [by[("short", s, a, lb)] for s, a in short] for lb in ("band", "auto")}
        _table(got, [True] * len(short), f"{len(short)} short-post scenes (bench_avoid's)")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=0, help="the first tall-post seed")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--short-seeds", type=int, default=10)
    ap.add_argument("--reference-s", type=float, default=10.0)
    ap.add_argument("--rows", help="append every row to this JSON-lines file (and print the tables from it)")
    ap.add_argument("--table", help="only print the tables of this JSON-lines file")
    args = ap.parse_args(argv)
    if args.table:
        print_tables(args.table)
        return
    rows_path = args.rows or f"/tmp/bench_plan_{args.first}_{args.seeds}.jsonl"
    Path(rows_path).touch()
    task = learned_task("auto")  # type: ignore[arg-type]  # conf/gmm/numpy.yaml's n_components (bench_online's
    # default_n_components() reads it as an int, and it is "auto" since K fits the motion)
    configs = {**CONFIGS, "reference": {"planner": "auto", "planning_time_s": args.reference_s}}
    executors = {k: lfd.create("executor", "pybullet", render=False, **v) for k, v in configs.items()}
    for s in range(args.first, args.first + args.seeds):
        scene = lfd.create("scene", "sim", displacement_m=0.02, rotation_deg=5.0).perceive(seed=s)
        post, arm, k = tall_post(task, scene, np.random.default_rng([s, 23]))
        got = {}
        for label, ex in executors.items():
            got[label] = _row(ex.preview(task, scene, obstacles=[post]), arm)
            _save(rows_path, "tall", s, arm, label, got[label], args.reference_s)
        print(
            f"  seed {s:2d} {arm:5} (sample {k}): "
            + "  ".join(f"{lb} {'refused' if r['refused'] else r['success']}" for lb, r in got.items())
            + (f"  | auto: {got['auto']['why'][:200]}" if got["auto"]["refused"] else ""),
            flush=True,
        )
    for s, arm in ((s, arm) for s in range(args.short_seeds) for arm in ("left", "right")):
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
        line = []
        for label in ("band", "auto"):
            row = _row(executors[label].preview(task, scene, obstacles=[post]), arm)
            _save(rows_path, "short", s, arm, label, row, args.reference_s)
            line.append(f"{label} {row['success']}")
        print(f"  short post, seed {s:2d} {arm:5}: " + "  ".join(line), flush=True)
    for ex in executors.values():
        ex.close()
    print_tables(rows_path)


if __name__ == "__main__":
    main()
