"""bench_quality's rows that know the held-out start (issue 25): lfd conditioned on it, and gmm=tpgmm.

- ``lfd k=<k> conditioned on the start``: lfd's learning with ``selector.k=<k>`` (the same fit as that
  row), then :func:`lfd.learning.conditioning.condition_on_start` from the held-out start, with every
  training demonstration warped onto the learned trajectory (:func:`~lfd.learning.conditioning.align_to_trajectory`).
  Where it falls back (too few demonstrations), the row is the unconditioned reproduction; the
  notes are counted in :data:`NOTES`.
- ``tpgmm start frame``: ``gmm=tpgmm`` on every training demonstration aligned (``selector.k=all``), each
  seen from its start and the world (the real sets have no perceived objects, so no object frames),
  reproduced by :func:`lfd.learning.tp.reproduce_in_scene` with the held-out start as the start frame.

``python -m tests.bench.quality_conditioned`` runs bench_quality's rows and these side by side;
``--demos 4`` keeps 4 demonstrations per task (3 to train on, as wiping), where conditioning falls back.

Each row is a :class:`tests.bench.bench_quality.Method` (``uses="start"``); see :func:`rows`.
``bench_quality.methods()`` includes ``rows(("all",))``.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

import lfd
from lfd.learning.conditioning import align_to_trajectory, condition_on_start
from lfd.learning.frames import selection_frames
from lfd.learning.tp import reproduce_in_scene
from lfd.types import ArmResult

#: why conditioned rows fell back, counted over the run (the note's text up to its first colon and count)
NOTES: Counter[str] = Counter()


def _learned(fold: Any, k: int | str) -> ArmResult:
    """lfd k=<k>'s learning of the fold (the selection and GMM that row cached, else computed alike)."""
    from tests.bench import bench_quality as bq

    stages = bq._stages({"k": k})
    key = f"selection {sorted({'k': k}.items())}"
    selection = bq._selection(fold, stages, key)
    model = fold.cache.get(f"{key} numpy model")
    if model is None:
        X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
        model = bq.fit_mixture(X, stages.gmm).model
        fold.cache[f"{key} numpy model"] = model
    traj = bq.regress(model, selection, bq.N_POINTS).trajectory
    return ArmResult("left", tuple(range(len(fold.train))), selection, model, traj, float("nan"))


def conditioned(k: int | str) -> Any:
    """The row ``lfd k=<k> conditioned on the start``: run(fold) -> Output."""

    def run(fold: Any) -> Any:
        from tests.bench import bench_quality as bq

        result = _learned(fold, k)
        aligned = align_to_trajectory(result, fold.poses, bq.PAIR.dtw)
        got = condition_on_start(result, aligned, fold.start)
        NOTES[f"k={k}: " + ("conditioned" if got.note is None else got.note.split(";")[0])] += 1
        return bq.Output(result.trajectory.t, got.pose)

    return run


def tpgmm_start(fold: Any) -> Any:
    """The row ``tpgmm start frame``: run(fold) -> Output."""
    from tests.bench import bench_quality as bq

    stages = bq._stages({"k": "all"})
    selection = bq._selection(fold, stages, f"selection {sorted({'k': 'all'}.items())}")
    lengths, frames, names = selection_frames(fold.train, "left", tuple(range(len(fold.train))), selection)
    X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
    gmm = lfd.create("gmm", "tpgmm", random_state=0).fit_frames(X, lengths, frames, names)
    t = np.linspace(selection.t[0], selection.t[-1], bq.N_POINTS)
    return bq.Output(t, reproduce_in_scene(gmm.model_, t, fold.start, {}).pose)


def rows(ks: tuple[int | str, ...] = ("all",)) -> list[Any]:
    """bench_quality's Methods for these rows (lfd configurations, not baselines)."""
    from tests.bench.bench_quality import Method

    out = [Method(f"lfd k={k} conditioned on the start", "start", conditioned(k), False) for k in ks]
    return [*out, Method("tpgmm start frame", "start", tpgmm_start, False)]


def main(argv: list[str] | None = None) -> None:
    """``python -m tests.bench.quality_conditioned [--quick] [--only sets] [--k 2,all]``: bench_quality's rows
    and these, side by side in one run (the table printed as bench_quality prints it)."""
    import argparse
    import time

    from tests.bench import bench_quality as bq

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("--k", default="2,all", help="the selector.k of the conditioned rows")
    ap.add_argument("--demos", type=int, default=0, help="keep the first N demonstrations of each task (4: wiping's)")
    ap.add_argument(
        "--rows",
        default="",
        help="only these of bench_quality's rows (comma-separated; with a baseline that uses none)",
    )
    args = ap.parse_args(argv)
    if args.demos:
        tasks = bq.tasks
        bq.tasks = lambda name, quick: [(t, recs[: args.demos]) for t, recs in tasks(name, quick)]
    ks = tuple(int(k) if k.isdigit() else k for k in args.k.split(","))
    keep = set(args.rows.split(",")) | {bq.lfd_label(bq.default_k())} if args.rows else None
    extra = [m for m in rows(ks) if m.name not in {b.name for b in bq.methods()}]  # bench_quality has k=all's
    methods = [*(m for m in bq.methods() if keep is None or m.name in keep or m.uses == "start"), *extra]
    start = time.perf_counter()
    names = [n for n in bq.SETS if not args.only or n in args.only.split(",")]
    results = {n: bq.run_set(n, args.quick, methods) for n in names if (bq.DATA / n).is_dir()}
    import json
    from pathlib import Path

    out = Path(bq.REPO / "outputs" / "bench" / f"quality-conditioned-{time.strftime('%Y%m%d-%H%M%S')}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"results": results, "notes": dict(NOTES)}, default=float))
    print(f"written: {out}")
    text, _ = bq.summarise(results, methods)
    print(f"\nCPU: {bq.cpu()}; {time.perf_counter() - start:.0f} s in all\n\n{text}\n\nnotes: {dict(NOTES)}")


if __name__ == "__main__":
    main()
