"""Learning quality on real demonstrations, leave-one-out: lfd beside three baselines on the same folds.

Run from the repository root::

    python -m tests.bench.bench_quality                 # every set in ../shared/data
    python -m tests.bench.bench_quality --quick         # 2 tasks per set, 3 folds per task
    python -m tests.bench.bench_quality --only robottasks9,baxter_valve --out /tmp/quality

Every real set in ``../shared/data`` (a set that is absent is named and skipped):

- ``robottasks9``: 9 Franka tasks x 9 demonstrations (7-D, ~60 Hz, 1000 samples);
- ``baxter_valve``: 8 Baxter valve openings (7-D, 10 Hz, 200 samples);
- ``helloworld_franka``: 7 Franka letters x 8 (2-D positions in cm, 60 Hz, 1000 samples);
- ``pbdlib_2Dletters``: 26 handwritten letters x 10-16 (2-D, drawing-pad units read as cm, 200
  samples at pbdlib's dt = 0.01 s);
- ``tud_franka_single_demos``: one demonstration per task, so no fold can hold one out (reported as such).

For each task, each demonstration in turn is held out; every method learns from the others and is
compared with the held-out one:

- ``warp``: position RMSE after a DTW warp of the held-out demonstration onto the output (each
  output sample against the mean of the held-out samples the path matches to it);
- ``phase``: position RMSE at equal phase (both resampled on 200 points of normalised time);
- ``angle``: orientation RMS angle along the same warp, degrees (7-D sets only);
- ``final``: the distance between the two last positions.

Methods: ``lfd`` (the default: ``selector.k=2``, ``gmm=numpy``, ``n_components=auto``), lfd
configurations (``selector.k=all``, ``gmm=riemannian``, both), and the baselines
``time-gmr`` (a GMM over [t, pose] of every training demonstration, each on its own clock
stretched to the mean duration, then GMR), ``aligned-all-gmr`` (every training demonstration
DTW-aligned to the eq. 1-2 reference, then a GMM and GMR: ``selector.k=all`` without the
pinned ends) and ``aligned-mean`` (the mean of the aligned selected pair).

Printed: per set the median of each metric over its folds, per method; the ratio of lfd's to
the best baseline's; the share of folds in which lfd is at least as good. Position figures
are in mm. ``bench.md`` and ``bench.json`` go to ``--out`` (default ``outputs/bench/quality-<time>``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd import quaternion as quat
from lfd.app.flow import LearningStages, learn_arm
from lfd.learning.poses import prepare_poses
from lfd.maths.gmr import learned_trajectory
from lfd.types import ArmStream, Recording
from tests.bench.bench_correct import cpu

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
N_POINTS = 400
PHASE_POINTS = 200
BASELINES = ("time-gmr", "aligned-all-gmr", "aligned-mean")
METRICS = ("warp", "phase", "angle", "final")


# ---------------------------------------------------------------- the data sets
def _planar(xy: np.ndarray, dt: float, name: str) -> Recording:
    """A recording of 2-D positions (n, 2) in metres: z = 0, identity orientation."""
    n = len(xy)
    pose = np.column_stack([xy, np.zeros(n), np.zeros((n, 3)), np.ones(n)])
    return Recording(arms={"left": ArmStream(t=np.arange(n) * dt, pose=pose, gripper=np.zeros(n, bool))}, name=name)


def _files(path: Path) -> list[Recording]:
    return lfd.create("source", "files", path=str(path)).load()


def _helloworld(path: Path) -> list[Recording]:
    demos = np.load(path)  # (8, 1000, 2), cm, 60 Hz
    return [_planar(d / 100.0, 1.0 / 60.0, f"{path.stem}{i}") for i, d in enumerate(demos)]


def _letters(path: Path) -> list[Recording]:
    import scipy.io as sio

    demos = sio.loadmat(path)["demos"][0]
    return [_planar(d["pos"][0, 0].T / 100.0, 0.01, f"{path.stem}{i}") for i, d in enumerate(demos)]


SETS: dict[str, tuple[str, Callable[[Path], list[Recording]]]] = {
    "robottasks9": ("*.npy", _files),
    "baxter_valve": ("*.mat", _files),
    "helloworld_franka": ("*.npy", _helloworld),
    "pbdlib_2Dletters": ("*.mat", _letters),
    "tud_franka_single_demos": ("*.npz", _files),
}


def tasks(name: str, quick: bool) -> list[tuple[str, list[Recording]]]:
    pattern, reader = SETS[name]
    files = sorted((DATA / name).glob(pattern))
    if quick:
        files = files[:2]
    return [(f.stem, reader(f)) for f in files]


# ---------------------------------------------------------------- the methods
@dataclass
class Output:
    """A method's reproduction: times (m,) and poses (m, 7)."""

    t: np.ndarray
    pose: np.ndarray


def _stages(selector: dict[str, Any] | None = None, gmm: str = "numpy", **gmm_params: Any) -> LearningStages:
    return LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", **(selector or {})),
        lfd.create("gmm", gmm, random_state=0, **gmm_params),
    )


def lfd_method(**config: Any) -> Callable[[list[Recording]], dict[str, Output]]:
    """lfd's learn_arm with ``config`` (selector and gmm parameters); also yields the aligned-mean baseline."""
    selector = config.pop("selector", None)
    stages = _stages(selector, **config)

    def run(train: list[Recording]) -> dict[str, Output]:
        result = learn_arm("left", train, stages, N_POINTS)
        sel = result.selection
        mean = np.asarray(sel.aligned).mean(axis=0)
        mean[:, 3:] = quat.normalize(mean[:, 3:])
        return {"lfd": Output(result.trajectory.t, result.trajectory.pose), "aligned-mean": Output(sel.t, mean)}

    return run


def time_gmr(train: list[Recording], n_components: int = 20) -> Output:
    """GMR over every training demonstration on its own clock, stretched to the mean duration."""
    poses = prepare_poses([r.arms["left"].pose for r in train], report=False)
    times = [r.arms["left"].t - r.arms["left"].t[0] for r in train]
    duration = float(np.mean([t[-1] for t in times]))
    X = np.concatenate([np.column_stack([t * (duration / t[-1]), p]) for t, p in zip(times, poses)])
    gmm = lfd.create("gmm", "numpy", n_components=n_components, random_state=0).fit(X)
    t = np.linspace(0.0, duration, N_POINTS)
    return Output(t, learned_trajectory(gmm.model_, t).pose)


def aligned_all_gmr(train: list[Recording], stages: LearningStages) -> Output:
    """Every training demonstration aligned to the eq. 1-2 reference, then GMM and plain GMR (no pinned ends)."""
    from lfd.app.steps import fit_mixture, select

    poses = prepare_poses([r.arms["left"].pose for r in train], report=False)
    times = [r.arms["left"].t - r.arms["left"].t[0] for r in train]
    distances = stages.compute.pairwise(stages.dtw, poses, None)
    selection = select("left", poses, times, distances, stages, tuple(range(len(train)))).selection
    X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
    model = fit_mixture("left", X, stages.gmm).model
    t = np.linspace(selection.t[0], selection.t[-1], N_POINTS)
    return Output(t, learned_trajectory(model, t).pose)


# ---------------------------------------------------------------- the metrics
def metrics(out: Output, held: np.ndarray, t_held: np.ndarray, dtw: Any, oriented: bool) -> dict[str, float]:
    """The four figures of one reproduction against one held-out demonstration (n, 7), positions in mm."""
    path = np.asarray(dtw.path(out.pose[:, :3], held[:, :3]))
    sums = np.zeros((len(out.pose), 3))
    np.add.at(sums, path[:, 0], held[path[:, 1], :3])
    counts = np.bincount(path[:, 0], minlength=len(out.pose))[:, None]
    warped = sums / counts
    warp = float(np.sqrt(np.mean(np.sum((warped - out.pose[:, :3]) ** 2, axis=1))))
    u_out = (out.t - out.t[0]) / (out.t[-1] - out.t[0])
    u_held = (t_held - t_held[0]) / (t_held[-1] - t_held[0])
    u = np.linspace(0.0, 1.0, PHASE_POINTS)
    a = np.column_stack([np.interp(u, u_out, out.pose[:, d]) for d in range(3)])
    b = np.column_stack([np.interp(u, u_held, held[:, d]) for d in range(3)])
    phase = float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))
    angle = float("nan")
    if oriented:
        ang = quat.angle_deg(out.pose[path[:, 0], 3:], held[path[:, 1], 3:])
        per = np.bincount(path[:, 0], weights=ang**2, minlength=len(out.pose)) / counts[:, 0]
        angle = float(np.sqrt(per.mean()))
    final = float(np.linalg.norm(out.pose[-1, :3] - held[-1, :3]))
    return {"warp": warp * 1e3, "phase": phase * 1e3, "angle": angle, "final": final * 1e3}


# ---------------------------------------------------------------- the folds
CONFIGS: dict[str, dict[str, Any]] = {
    "lfd": {},
    "lfd k=all": {"selector": {"k": "all"}},
    "lfd riemannian": {"gmm": "riemannian"},
    "lfd k=all riemannian": {"selector": {"k": "all"}, "gmm": "riemannian"},
}


def run_set(name: str, quick: bool, configs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Every fold of every task of one set: {"folds": [...], "skipped": reason or None}."""
    found = tasks(name, quick)
    if not found:
        return {"folds": [], "skipped": f"no files in {DATA / name}"}
    if all(len(recs) < 3 for _, recs in found):
        return {"folds": [], "skipped": "one demonstration per task: leave-one-out needs at least 3"}
    runners = {label: lfd_method(**dict(cfg)) for label, cfg in configs.items()}
    base_stages = _stages({"k": "all"})
    folds = []
    for task, recs in found:
        oriented = bool(np.ptp(np.concatenate([r.arms["left"].pose[:, 3:] for r in recs]), axis=0).max() > 1e-9)
        held_out = range(len(recs)) if not quick else range(min(3, len(recs)))
        for h in held_out:
            train = [r for i, r in enumerate(recs) if i != h]
            held = prepare_poses([r.arms["left"].pose for r in recs], report=False)[h]
            t_held = recs[h].arms["left"].t
            outputs: dict[str, Output] = {}
            seconds: dict[str, float] = {}
            for label, runner in runners.items():
                start = time.perf_counter()
                got = runner(train)
                seconds[label] = time.perf_counter() - start
                outputs[label] = got["lfd"]
                if label == "lfd":
                    outputs["aligned-mean"] = got["aligned-mean"]
            outputs["time-gmr"] = time_gmr(train)
            outputs["aligned-all-gmr"] = aligned_all_gmr(train, base_stages)
            row = {
                "set": name,
                "task": task,
                "held_out": h,
                "n_train": len(train),
                "oriented": oriented,
                "seconds": seconds,
                "metrics": {m: metrics(o, held, t_held, base_stages.dtw, oriented) for m, o in outputs.items()},
            }
            folds.append(row)
            print(f"  {name}/{task} fold {h}: lfd warp {row['metrics']['lfd']['warp']:.1f} mm", flush=True)
    return {"folds": folds, "skipped": None}


# ---------------------------------------------------------------- the table
def _median(folds: list[dict[str, Any]], method: str, metric: str) -> float:
    values = [f["metrics"][method][metric] for f in folds if np.isfinite(f["metrics"][method][metric])]
    return statistics.median(values) if values else float("nan")


def summarise(results: dict[str, dict[str, Any]], methods: list[str]) -> tuple[str, dict[str, Any]]:
    lines = [
        "| set | folds | metric | " + " | ".join(methods) + " | lfd / best baseline | lfd <= best baseline |",
        "|---|---|---|" + "---|" * len(methods) + "---|---|",
    ]
    table: dict[str, Any] = {}
    for name, res in results.items():
        folds = res["folds"]
        if res["skipped"]:
            lines.append(f"| {name} | 0 | - | " + " | ".join("-" for _ in methods) + f" | {res['skipped']} | - |")
            table[name] = {"skipped": res["skipped"]}
            continue
        table[name] = {}
        for metric in METRICS:
            medians = {m: _median(folds, m, metric) for m in methods}
            if all(not np.isfinite(v) for v in medians.values()):
                continue
            best_base = min(BASELINES, key=lambda b: medians[b])
            ratio = medians["lfd"] / medians[best_base] if medians[best_base] > 0 else float("nan")
            wins = sum(
                f["metrics"]["lfd"][metric] <= min(f["metrics"][b][metric] for b in BASELINES) + 1e-9 for f in folds
            )
            table[name][metric] = {"medians": medians, "best_baseline": best_base, "ratio": ratio, "wins": wins}
            unit = "deg" if metric == "angle" else "mm"
            cells = " | ".join(f"{medians[m]:.2f}" for m in methods)
            lines.append(
                f"| {name} | {len(folds)} | {metric} ({unit}) | {cells} | {ratio:.2f} ({best_base}) | "
                f"{wins}/{len(folds)} |"
            )
    return "\n".join(lines), table


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 tasks per set, 3 folds per task")
    ap.add_argument("--only", default="", help="comma-separated set names")
    ap.add_argument("--out", default="")
    args = ap.parse_args(argv)
    names = [n for n in SETS if not args.only or n in args.only.split(",")]
    start = time.perf_counter()
    results = {}
    for name in names:
        if not (DATA / name).is_dir():
            print(f"{name}: skipped, {DATA / name} is absent")
            results[name] = {"folds": [], "skipped": f"{DATA / name} is absent"}
            continue
        results[name] = run_set(name, args.quick, CONFIGS)
    methods = [*CONFIGS, *BASELINES]
    text, table = summarise(results, methods)
    header = (
        f"Leave-one-out on held-out demonstrations, medians over folds; CPU: {cpu()}; "
        f"{time.perf_counter() - start:.0f} s in all.\n\n"
    )
    print()
    print(header + text)
    out = Path(args.out or REPO / "outputs" / "bench" / f"quality-{datetime.now():%Y%m%d-%H%M%S}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.md").write_text(header + text + "\n")
    (out / "bench.json").write_text(json.dumps({"table": table, "results": results}, indent=1, default=float))
    print(f"\nwritten: {out / 'bench.md'}, {out / 'bench.json'}")


if __name__ == "__main__":
    main()
