"""Precision and recall of the quality report's flags per class, on real recordings with injected mistakes and on
the simulated teachers with theirs.

Run from the repository root::

    python -m tests.bench.bench_quality_report                  # real sets and simulated seeds 30-59
    python -m tests.bench.bench_quality_report --seeds 0        # real sets only
    python -m tests.bench.bench_quality_report --only none --first-seed 0 --seeds 5

Real (``../shared/data``; a set that is absent is named and skipped): every task of ``robottasks9`` (9 Franka
tasks x 9 demonstrations, 7-D, 60 Hz) and ``helloworld_franka`` (7 letters x 8, 2-D). Per task, each class is
injected into one demonstration (seeded: which one and where along the motion) at two sizes a person would
notice (:data:`SIZES`; :mod:`tests.bench.quality_inject`), and :func:`lfd.learning.quality_flags.arm_flags`
judges the task's demonstrations. These sets have no gripper stream: every demonstration of a task is given
one that grips over the middle half, so that a regrasp (an opening inside it) can be injected.

Simulated: per seed, 5 teachers (``mistake_probability`` 0.3: detour, regrasp, overshoot or jerky, named
in the recording's metadata; jerky is the ``wobble`` class), both arms; teachers make no pause mistakes, so
a pause is injected into one mistake-free (recording, arm) per seed.

Counting: a flag is *right* when its kind is the injected (or the teacher's) mistake on that (recording, arm)
and, for injections, its window overlaps the injected one (0.5 s of slack); every other flag is false. Recall
per class = mistakes with a right flag / mistakes; precision = right flags / flags of that class. The flags on
the clean recordings (no injection; the mistake-free simulated teachers) are counted apart.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd.learning.quality_flags import KINDS, arm_flags
from tests.bench.bench_correct import cpu
from tests.bench.quality_inject import inject

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
SIZES = {"detour": (0.04, 0.06), "pause": (1.0, 1.5), "wobble": (0.006, 0.01), "overshoot": (0.03, 0.05)}
SIZES["regrasp"] = (0.4, 0.8)
UNITS = {"detour": "m", "pause": "s", "wobble": "m", "overshoot": "m", "regrasp": "s"}
SLACK_S = 0.5

Stream = tuple[np.ndarray, np.ndarray, np.ndarray]


def real_tasks(only: set[str] | None) -> list[tuple[str, list[Stream]]]:
    """``(task, streams)`` of every real set present: (t, pose (n, 7) m, gripper) per demonstration."""
    out = []
    for name in ("robottasks9", "helloworld_franka"):
        folder = DATA / name
        if only and name not in only:
            continue
        if not folder.is_dir():
            print(f"  {name}: skipped, {folder} is absent")
            continue
        for f in sorted(folder.glob("*.npy")):
            if name == "robottasks9":
                arms = [r.arms["left"] for r in lfd.create("source", "files", path=str(f)).load()]
                demos = [(a.t, a.pose) for a in arms]
            else:  # (8, 1000, 2) cm at 60 Hz: planar, z = 0, identity orientation
                demos = []
                for xy in np.load(f) / 100.0:
                    n = len(xy)
                    demos.append((np.arange(n) / 60.0, np.column_stack([xy, np.zeros((n, 4)), np.ones(n)])))
            streams = []
            for t, pose in demos:
                grip = np.zeros(len(t), bool)
                grip[len(t) // 4 : 3 * len(t) // 4] = True
                streams.append((t, pose, grip))
            out.append((f"{name}/{f.stem}", streams))
    return out


def flags_of(streams: list[Stream], dtw: Any) -> list[list[dict[str, Any]]]:
    return arm_flags([s[0] for s in streams], [s[1] for s in streams], [s[2] for s in streams], dtw)


class Tally:
    """Right, false and missed flags per class."""

    def __init__(self) -> None:
        self.right: Counter[str] = Counter()
        self.false: Counter[str] = Counter()
        self.mistakes: Counter[str] = Counter()
        self.clean_false: Counter[str] = Counter()
        self.clean_demos = 0

    def count(self, flags: list[list[dict]], truth: Mapping[int, tuple[str, tuple | None]], clean: bool) -> None:
        """``truth``: demonstration index -> (kind, window or None) of its mistake."""
        for mistake, _ in truth.values():
            self.mistakes[mistake] += 1
        for i, demo_flags in enumerate(flags):
            kind, window = truth.get(i, ("", None))
            hit = False
            for f in demo_flags:
                near = window is None or (f["start_s"] <= window[1] + SLACK_S and window[0] - SLACK_S <= f["end_s"])
                if f["kind"] == kind and near and not hit:
                    self.right[kind] += 1
                    hit = True
                else:
                    self.false[f["kind"]] += 1
                    if clean and i not in truth:
                        self.clean_false[f["kind"]] += 1
            self.clean_demos += clean and i not in truth

    def row(self, kind: str) -> str:
        r, f, m = self.right[kind], self.false[kind], self.mistakes[kind]
        recall = f"{r / m:.2f} ({r}/{m})" if m else "-"
        precision = f"{r / (r + f):.2f} ({r}/{r + f})" if r + f else "-"
        return f"{recall} | {precision}"


def run_real(only: set[str] | None, dtw: Any, seed: int = 0) -> Tally:
    tally = Tally()
    rng = np.random.default_rng(seed)
    for task, streams in real_tasks(only):
        clean = flags_of(streams, dtw)
        tally.count(clean, {}, clean=True)
        for kind in KINDS:
            for size in SIZES[kind]:
                i, where = int(rng.integers(len(streams))), float(rng.uniform(0.25, 0.75))
                changed, window = inject(streams[i], kind, size, where, rng)
                trial = list(streams)
                trial[i] = changed
                tally.count(flags_of(trial, dtw), {i: (kind, window)}, clean=False)
        print(f"  {task}: clean flags {sum(map(len, clean))}", flush=True)
    return tally


def run_sim(seeds: range, dtw: Any) -> Tally:
    tally = Tally()
    rng = np.random.default_rng(1)
    for seed in seeds:
        recs = lfd.create("source", "sim", n_teachers=5, seed=seed).load(seed=seed)
        for arm in ("left", "right"):
            streams = [(r.arms[arm].t, r.arms[arm].pose, r.arms[arm].gripper) for r in recs]
            truth = {
                i: ({"jerky": "wobble"}.get(r.meta["mistake"], r.meta["mistake"]), None)
                for i, r in enumerate(recs)
                if r.meta.get("mistake") and r.meta.get("mistake_arm") == arm
            }
            tally.count(flags_of(streams, dtw), truth, clean=True)
            free = [i for i in range(len(recs)) if i not in truth]
            i = int(rng.choice(free))
            changed, window = inject(streams[i], "pause", SIZES["pause"][seed % 2], float(rng.uniform(0.25, 0.75)), rng)
            trial = list(streams)
            trial[i] = changed
            pauses = [[f for f in demo if f["kind"] == "pause"] for demo in flags_of(trial, dtw)]
            tally.count(pauses, {i: ("pause", window)}, clean=False)
        print(f"  seed {seed}: mistakes {sum(tally.mistakes.values())}", flush=True)
    return tally


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30, help="simulated seeds (0: real sets only)")
    ap.add_argument("--first-seed", type=int, default=30, help="the first simulated seed (0-29 tuned the limits)")
    ap.add_argument("--only", default="", help="comma-separated real sets (default: both; none: skip them)")
    args = ap.parse_args(argv)
    dtw = lfd.create("dtw", "numba")
    start = time.perf_counter()
    real = run_real(set(args.only.split(",")) - {""} or None, dtw)
    real_s = time.perf_counter() - start
    sim = run_sim(range(args.first_seed, args.first_seed + args.seeds), dtw)
    sim_s = time.perf_counter() - start - real_s
    print()
    seeds = f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}"
    print(f"CPU: {cpu()}; real {real_s:.0f} s, simulated {seeds} {sim_s:.0f} s")
    print()
    print("| class | injected sizes (real) | real recall | real precision | simulated recall | simulated precision |")
    print("|---|---|---|---|---|---|")
    for kind in KINDS:
        sizes = ", ".join(
            f"{s * 100:.0f} cm"
            if UNITS[kind] == "m" and s >= 0.01
            else f"{s * 1000:.0f} mm"
            if UNITS[kind] == "m"
            else f"{s:.1f} s"
            for s in SIZES[kind]
        )
        print(f"| {kind} | {sizes} | {real.row(kind)} | {sim.row(kind)} |")
    for label, tally in (("real", real), ("simulated", sim)):
        false = ", ".join(f"{k} {tally.clean_false[k]}" for k in KINDS if tally.clean_false[k]) or "none"
        total = sum(tally.clean_false.values())
        print(f"\n{label}: false flags on the {tally.clean_demos} clean (recording, arm): {total} ({false})")


if __name__ == "__main__":
    main()
