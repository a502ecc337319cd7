"""Benchmark: does the selector avoid the simulated teachers' mistakes?

Run from the repository root::

    python -m tests.bench.bench_selection            # seeds 0..99
    python -m tests.bench.bench_selection --quick    # seeds 0..9
    python -m tests.bench.bench_selection --seeds 30 # seeds 0..29

For each seed, the ``sim`` source (its defaults from ``conf/source/sim.yaml``:
5 teachers, ``mistake_probability`` 0.3, ur10) records one demonstration per
teacher, and :func:`lfd.learning.arms.learn_arms` learns both arms with ``dtw=numba``,
``compute=local``, ``selector=paper`` and ``gmm=numpy``. The paper's selector
(eq. 1-2) picks two recordings per arm: the reference and its most similar partner.

Definitions (per seed and arm):

- A teacher is *clean on an arm* when they made no mistake on that arm. A
  simulated teacher makes at most one mistake, on one arm
  (``Recording.meta["mistake"]``, ``["mistake_arm"]``); a mistake on the other arm
  does not appear in this arm's stream (that arm holds still meanwhile), so no
  selector working on this arm's stream can see it.
- *Success* on an arm: both selected recordings are by teachers clean on that arm.
  ``both`` = success on both arms in the same seed (the issue's criterion: at
  least 95 of 100 seeds).
- *Strict* success: both selected recordings, on both arms, are by teachers with
  no mistake at all (a stricter, per-teacher reading).
- *Infeasible*: fewer than two clean teachers existed (for the arm; for ``both``:
  on either arm; for ``strict``: fewer than two teachers without any mistake), so
  success was impossible. ``*_feasible`` rates are over the feasible seeds only.
- ``mistakes``: the mistakes the teachers made, by kind, over all seeds.
  ``slipped``: the kinds found among the selected recordings of an arm whose
  selection failed (each selected mistaken recording counted once).

Rows, from the same recordings in the same run: ``dims=all`` (the paper's
7-D sum with ``k=2``, the paper's pair; this row runs the whole :func:`~lfd.learning.arms.learn_arms`),
``dims=position`` (x, y, z only, the original method), ``k=auto`` and ``k=all`` (7-D; the
recordings kept by ``selector.k=auto`` and ``k=all``: success means none of them has a mistake on
the arm); the same distance matrices, only the selection step repeated. ``seconds`` is the run's wall time
(acquisition + learning); each seed builds a fresh pybullet world, because
``SimSource.load`` owns its world.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any, cast

from omegaconf import OmegaConf

import lfd
from lfd.checks import streams_for_arm
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.poses import prepare_poses
from lfd.types import ARMS, Recording

CONF = Path(__file__).resolve().parents[2] / "conf"
SIM_YAML = CONF / "source" / "sim.yaml"
DIMS = ("all", "position")
#: further rows: selector parameters beside dims=all (the same distance matrices)
ROWS: dict[str, dict[str, Any]] = {"position": {"dims": "position"}, "k=auto": {"k": "auto"}, "k=all": {"k": "all"}}
TARGET = 95  # of 100 seeds (the figure)


def sim_params() -> dict[str, Any]:
    """The ``sim`` source's shipped defaults (``conf/source/sim.yaml``), without ``name`` and ``seed``.

    ``sim.yaml`` takes the robot, the table and the boxes from the top-level ``cell``
    of ``conf/config.yaml`` (``${cell.robot}``, ...), its ``camera``, and the default
    ``perception`` (``conf/perception/truth.yaml``): they are resolved against them here.
    """
    top = OmegaConf.load(CONF / "config.yaml")
    root = OmegaConf.create(
        {
            "cell": top.cell,
            "camera": top.camera,
            "perception": OmegaConf.load(CONF / "perception" / "truth.yaml"),
            "seed": 0,
            "source": OmegaConf.load(SIM_YAML),
        }
    )
    params = cast(dict[str, Any], OmegaConf.to_container(root.source, resolve=True))
    return {k: v for k, v in params.items() if k not in ("name", "seed")}


def _stages(dims: str) -> LearningStages:
    return LearningStages(
        dtw=lfd.create("dtw", "numba"),
        compute=lfd.create("compute", "local"),
        selector=lfd.create("selector", "paper", dims=dims),
        gmm=lfd.create("gmm", "numpy"),
    )


def _mistake_on(recording: Recording, arm: str) -> str | None:
    """The kind of mistake this teacher made on ``arm`` (None: clean on that arm)."""
    return recording.meta["mistake"] if recording.meta.get("mistake_arm") == arm else None


def seed_outcome(
    seed: int, stages: LearningStages, alternatives: dict[str, Any], params: dict[str, Any]
) -> dict[str, Any]:
    """Acquire and learn one seed; which recordings each selector picked and what their teachers did.

    Parameters
    ----------
    stages : LearningStages
        Run whole (``learn_arms``); its selector gives the row ``dims=all``.
    alternatives : dict of row name to Selector
        Re-run on the same distance matrices.
    params : dict
        The sim source's parameters (:func:`sim_params`).

    Returns
    -------
    dict
        ``mistakes``: per recording (kind or None); ``arms[arm]``: ``on_arm`` (per recording, the
        kind made on this arm or None) and ``selected[row]`` (load-order indices).
    """
    recordings = lfd.create("source", "sim", **params, seed=seed).load(seed=seed, start=0)
    results = learn_arms(recordings, stages)
    out: dict[str, Any] = {"seed": seed, "mistakes": [r.meta["mistake"] for r in recordings], "arms": {}}
    for arm, result in results.items():
        selected = {"all": [result.recording_of(i) for i in result.selection.selected]}
        if alternatives:  # exactly the poses and times learn_arm() gave its selector
            streams = streams_for_arm(recordings, arm)
            poses = prepare_poses([s.pose for s in streams])
            times = [s.t - s.t[0] for s in streams]
            for row, selector in alternatives.items():
                sel = selector.select(poses, times, result.selection.distances, stages.dtw)
                selected[row] = [result.recording_of(i) for i in sel.selected]
        out["arms"][arm] = {"on_arm": [_mistake_on(r, arm) for r in recordings], "selected": selected}
    return out


def _rate(hits: int, total: int) -> float | None:
    return round(100.0 * hits / total, 1) if total else None


def summarise(outcomes: list[dict[str, Any]], row: str) -> dict[str, Any]:
    """One benchmark row: success rates (percent) and counts for selector ``row`` over all seeds."""
    n = len(outcomes)
    ok = {arm: 0 for arm in ARMS}
    infeasible = {arm: 0 for arm in ARMS}
    both = both_infeasible = strict = strict_infeasible = 0
    mistakes: Counter[str] = Counter()
    slipped: Counter[str] = Counter()
    failures = []
    for o in outcomes:
        mistakes.update(k for k in o["mistakes"] if k is not None)
        seed_ok, seed_feasible = True, True
        for arm in ARMS:
            on_arm, chosen = o["arms"][arm]["on_arm"], o["arms"][arm]["selected"][row]
            feasible = sum(k is None for k in on_arm) >= 2
            infeasible[arm] += not feasible
            seed_feasible &= feasible
            bad = [on_arm[i] for i in chosen if on_arm[i] is not None]
            ok[arm] += not bad
            seed_ok &= not bad
            slipped.update(bad)
            if bad:
                failures.append(f"seed {o['seed']} {arm}: {'+'.join(bad)}" + ("" if feasible else " (infeasible)"))
        both += seed_ok
        both_infeasible += not seed_feasible
        strict_infeasible += sum(k is None for k in o["mistakes"]) < 2
        strict += all(o["mistakes"][i] is None for arm in ARMS for i in o["arms"][arm]["selected"][row])
    return {
        "case": f"selector {row}" if row.startswith("k=") else f"selector dims={row}",
        "seeds": n,
        **{f"success_{arm}_pct": _rate(ok[arm], n) for arm in ARMS},
        "success_both_pct": _rate(both, n),
        "success_both_seeds": both,
        "success_both_feasible_pct": _rate(both, n - both_infeasible),
        **{f"infeasible_{arm}": infeasible[arm] for arm in ARMS},
        "infeasible_both": both_infeasible,
        "strict_pct": _rate(strict, n),
        "strict_feasible_pct": _rate(strict, n - strict_infeasible),
        "infeasible_strict": strict_infeasible,
        "target_met": both >= round(TARGET * n / 100),
        "mistakes": _counts(mistakes),
        "slipped": _counts(slipped),
        "failures": "; ".join(failures),
        "kept_per_arm": round(sum(len(o["arms"][a]["selected"][row]) for o in outcomes for a in ARMS) / (2 * n), 2),
    }


def _counts(counter: Counter[str]) -> str:
    return " ".join(f"{kind}:{count}" for kind, count in sorted(counter.items())) or "-"


def run(quick: bool, n_seeds: int | None = None, verbose: bool = False, first: int = 0) -> list[dict]:
    """The benchmark rows (see the module docstring), over seeds ``first .. first + n_seeds - 1``."""
    n_seeds = n_seeds or (10 if quick else 100)
    stages = _stages(DIMS[0])
    alternatives = {row: lfd.create("selector", "paper", **params) for row, params in ROWS.items()}
    params = sim_params()
    start = time.perf_counter()
    outcomes = []
    for seed in range(first, first + n_seeds):
        outcomes.append(seed_outcome(seed, stages, alternatives, params))
        if verbose:  # each row's cumulative count of seeds clean on both arms, so that a cut-short run still says
            clean = {row: summarise(outcomes, row)["success_both_seeds"] for row in (DIMS[0], *ROWS)}
            said = ", ".join(f"{row} {n}/{len(outcomes)}" for row, n in clean.items())
            print(
                f"seed {seed}: {time.perf_counter() - start:.0f} s; clean on both arms: {said}",
                file=sys.stderr,
                flush=True,
            )
    seconds = round(time.perf_counter() - start, 1)
    rows = [summarise(outcomes, row) for row in (DIMS[0], *ROWS)]
    for row in rows:
        row["seconds"] = seconds
        row["seconds_per_seed"] = round(seconds / n_seeds, 2)
    for row in rows[1:]:
        row["note"] = "same recordings and distance matrices as dims=all; seconds are the shared run"
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="seeds 0..9 instead of 0..99")
    parser.add_argument("--seeds", type=int, default=None, help="number of seeds (0..N-1)")
    parser.add_argument("--first", type=int, default=0, help="the first seed (seeds FIRST..FIRST+N-1)")
    args = parser.parse_args()
    rows = run(args.quick, args.seeds, verbose=True, first=args.first)
    print(
        f"{rows[0]['seeds']} seeds, 5 teachers each, {rows[0]['seconds']} s "
        f"({rows[0]['seconds_per_seed']} s per seed: acquisition + learning)"
    )
    print(f"mistakes made: {rows[0]['mistakes']}")
    print(
        f"{'selector':22} {'left%':>6} {'right%':>6} {'both%':>6} {'both/feas%':>10} {'strict%':>7} "
        f"{'str/feas%':>9} {'infeas L/R/both/strict':>22} {'kept':>5}  slipped"
    )
    for r in rows:
        infeasible = f"{r['infeasible_left']}/{r['infeasible_right']}/{r['infeasible_both']}/{r['infeasible_strict']}"
        print(
            f"{r['case']:22} {r['success_left_pct']:6.1f} {r['success_right_pct']:6.1f} "
            f"{r['success_both_pct']:6.1f} {r['success_both_feasible_pct']:10.1f} {r['strict_pct']:7.1f} "
            f"{r['strict_feasible_pct']:9.1f} {infeasible:>22} {r['kept_per_arm']:5.2f}  {r['slipped']}"
        )
    for r in rows:
        print(
            f"{r['case']}: {r['success_both_seeds']} of {r['seeds']} seeds clean on both arms "
            f"(target {TARGET}%: {'met' if r['target_met'] else 'NOT met'}); failures: {r['failures'] or '-'}"
        )


if __name__ == "__main__":
    main()
