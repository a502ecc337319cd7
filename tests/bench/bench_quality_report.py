"""How well the demonstration quality report finds the mistakes the simulated teachers were told to make.

Run from the repository root::

    python -m tests.bench.bench_quality_report              # 100 seeds
    python -m tests.bench.bench_quality_report --seeds 10

Per seed, 5 simulated teachers demonstrate the assembly (``mistake_probability`` 0.3: a teacher
makes one mistake, detour, regrasp, overshoot or jerky, on one arm; the recording's metadata
names the kind and the arm). The task is learned as ``python -m lfd`` learns it and the report is
made. A (recording, arm) is *flagged* when the report suggests showing a part of it again; it is
*faulty* when the teacher made the mistake on that arm. Precision and recall are counted over
every (recording, arm), and per kind of mistake.
"""

from __future__ import annotations

import argparse
import time

import lfd
from lfd.app.flow import LearningStages, learn_arms
from lfd.learning.quality import assess
from tests.bench.bench_correct import cpu


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args(argv)
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy", random_state=0),
    )
    tp = fp = fn = tn = 0
    by_kind: dict[str, list[int]] = {}
    start = time.perf_counter()
    for seed in range(args.seeds):
        recs = lfd.create("source", "sim", n_teachers=5, seed=seed).load(seed=seed)
        results = learn_arms(recs, stages, 400)
        report = assess(recs, results, stages.dtw).report
        for rec in recs:
            for arm in results:
                flagged = str(report[rec.name][arm]["suggestion"]).startswith("show")
                faulty = rec.meta.get("mistake") is not None and rec.meta.get("mistake_arm") == arm
                tp += flagged and faulty
                fp += flagged and not faulty
                fn += faulty and not flagged
                tn += not flagged and not faulty
                if faulty:
                    by_kind.setdefault(rec.meta["mistake"], [0, 0])[0 if flagged else 1] += 1
        print(f"  seed {seed:3d}: tp {tp} fp {fp} fn {fn} tn {tn} ({time.perf_counter() - start:.0f} s)", flush=True)
    precision = tp / max(tp + fp, 1)
    recall = tp / max(tp + fn, 1)
    print()
    print(f"| {args.seeds} seeds x 5 teachers x 2 arms (CPU: {cpu()}) | value |")
    print("|---|---|")
    print(f"| faulty (recording, arm) | {tp + fn} |")
    print(f"| flagged | {tp + fp} |")
    print(f"| precision | {precision:.2f} ({tp}/{tp + fp}) |")
    print(f"| recall | {recall:.2f} ({tp}/{tp + fn}) |")
    for kind, (found, missed) in sorted(by_kind.items()):
        print(f"| recall on {kind} | {found / max(found + missed, 1):.2f} ({found}/{found + missed}) |")


if __name__ == "__main__":
    main()
