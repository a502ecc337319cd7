"""Learning quality on real demonstrations, leave-one-out: lfd beside seven baselines on the same folds.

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

Methods (:func:`methods`; each row says what it knows of the held-out demonstration: ``none``,
its ``start``, or its ``start and goal``): lfd's learning with ``selector.k=2`` (the paper's pair),
``k=auto`` and ``k=all`` (``gmm=numpy``, ``n_components=auto``; the shipped default,
``conf/selector/paper.yaml``, is marked), with ``--riemannian`` also ``gmm=riemannian``; the
baselines ``time-gmr`` (a GMM over [t, pose] of every training demonstration, each on its own
clock stretched to the mean duration, then GMR), ``aligned-all-gmr`` (every training demonstration
DTW-aligned to the eq. 1-2 reference, then a GMM and GMR: ``selector.k=all`` without the pinned
ends and the time floor), ``aligned-mean`` (the mean of the aligned pair), and, with
movement_primitives installed (the ``bench`` extra; else skipped with a line saying so), ``dmp``
(from the held-out start to the training goal), ``promp mean``, ``promp start`` and ``promp
start+goal`` (conditioned on the held-out start, and on its start and goal;
:mod:`tests.bench.quality_peers`). A new row is one more :class:`Method` in :func:`methods`.

Besides the four errors, ``step`` and ``turn``: the output's largest step between two of its
samples (mm, degrees; 400 samples but for ``aligned-mean``, which keeps the pair's path), its
worst fold.

Printed: per set the median of each metric over its folds, per method; the ratio of the default's
to the best baseline's that uses no held-out information, and to the best baseline's of all; the
share of folds in which the default is at least as good as the best of the former. Position figures
are in mm. ``--summary RUN/bench.json`` prints the table of a finished run again. ``bench.md``
and ``bench.json`` go to ``--out`` (default ``outputs/bench/quality-<time>``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd import quaternion as quat
from lfd.learning.arms import LearningStages, fit_mixture, pairwise_distances, regress, select
from lfd.learning.poses import max_steps, prepare_poses
from lfd.maths.gmr import learned_trajectory
from lfd.types import ArmStream, Recording, Selection
from tests.bench import quality_peers as peers
from tests.bench.bench_compare import cpu_model as cpu

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
N_POINTS = 400
PHASE_POINTS = 200
METRICS = ("warp", "phase", "angle", "final", "step", "turn")
#: the output's own largest step between samples: its worst fold is shown, not its median
WORST = ("step", "turn")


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


@dataclass
class Fold:
    """One fold: the training recordings, their prepared poses and times, the held-out ends, a cache.

    ``start`` and ``goal`` (7,) are the held-out demonstration's first and last poses, their
    quaternions in the training poses' hemisphere. ``cache`` keeps what methods share within the
    fold (the distance matrices, each lfd configuration's selection).
    """

    train: list[Recording]
    poses: list[np.ndarray]
    times: list[np.ndarray]
    start: np.ndarray
    goal: np.ndarray
    cache: dict[str, Any] = field(default_factory=dict)


#: what a method knows of the held-out demonstration (the table's ``uses`` column)
USES = ("none", "start", "start and goal")


@dataclass(frozen=True)
class Method:
    """A row of the benchmark: ``run(fold) -> Output``, what it ``uses`` (one of :data:`USES`), and whether it
    is a ``baseline`` (a peer lfd is compared with) or one of lfd's configurations."""

    name: str
    uses: str
    run: Callable[[Fold], Output]
    baseline: bool


def _stages(selector: dict[str, Any] | None = None, gmm: str = "numpy", **gmm_params: Any) -> LearningStages:
    return LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", **(selector or {})),
        lfd.create("gmm", gmm, random_state=0, **gmm_params),
    )


def _distances(fold: Fold, stages: LearningStages) -> np.ndarray:
    """The fold's (N, N, 7) DTW distance matrices, computed once for every method."""
    if "distances" not in fold.cache:
        fold.cache["distances"] = pairwise_distances(fold.poses, stages, None).distances
    return fold.cache["distances"]


def _selection(fold: Fold, stages: LearningStages, key: str) -> Selection:
    if key not in fold.cache:
        ids = tuple(range(len(fold.train)))
        fold.cache[key] = select(fold.poses, fold.times, _distances(fold, stages), stages, ids).selection
    return fold.cache[key]


def lfd_method(selector: dict[str, Any] | None = None, gmm: str = "numpy") -> Callable[[Fold], Output]:
    """lfd's learning (as ``learn_arm``: selection, GMM, GMR with pinned ends) with a selector and gmm config."""
    stages = _stages(selector, gmm)
    key = f"selection {sorted((selector or {}).items())}"

    def run(fold: Fold) -> Output:
        selection = _selection(fold, stages, key)
        X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
        model = fit_mixture(X, stages.gmm).model
        fold.cache[f"{key} {gmm} model"] = model
        traj = regress(model, selection, N_POINTS).trajectory
        return Output(traj.t, traj.pose)

    return run


PAIR = _stages({"k": 2})
EVERY = _stages({"k": "all"})


def aligned_mean(fold: Fold) -> Output:
    """The mean of the eq. 1-2 pair (``selector.k=2``) aligned on its DTW path."""
    sel = _selection(fold, PAIR, f"selection {sorted({'k': 2}.items())}")
    mean = np.asarray(sel.aligned).mean(axis=0)
    mean[:, 3:] = quat.normalize(mean[:, 3:])
    return Output(sel.t, mean)


def time_gmr(fold: Fold, n_components: int = 20) -> Output:
    """GMR over every training demonstration on its own clock, stretched to the mean duration."""
    duration = float(np.mean([t[-1] for t in fold.times]))
    X = np.concatenate([np.column_stack([t * (duration / t[-1]), p]) for t, p in zip(fold.times, fold.poses)])
    gmm = lfd.create("gmm", "numpy", n_components=n_components, random_state=0).fit(X)
    t = np.linspace(0.0, duration, N_POINTS)
    return Output(t, learned_trajectory(gmm.model_, t).pose)


def aligned_all_gmr(fold: Fold) -> Output:
    """Every training demonstration aligned to the eq. 1-2 reference, then GMM and plain GMR (no pinned ends)."""
    key = f"selection {sorted({'k': 'all'}.items())}"
    selection = _selection(fold, EVERY, key)
    model = fold.cache.get(f"{key} numpy model")  # lfd k=all's GMM: the same data and seed give the same fit
    if model is None:
        X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
        model = fit_mixture(X, EVERY.gmm).model
    t = np.linspace(selection.t[0], selection.t[-1], N_POINTS)
    return Output(t, learned_trajectory(model, t).pose)


def _on_mean_clock(fold: Fold, pose: np.ndarray) -> Output:
    duration = float(np.mean([t[-1] for t in fold.times]))
    return Output(np.linspace(0.0, duration, len(pose)), pose)


def _promp(fold: Fold) -> Any:
    if "promp" not in fold.cache:
        fold.cache["promp"] = peers.promp(peers.on_phase(fold.poses))
    return fold.cache["promp"]


def dmp(fold: Fold) -> Output:
    return _on_mean_clock(fold, peers.dmp(peers.on_phase(fold.poses), fold.start, N_POINTS))


def promp_mean(fold: Fold) -> Output:
    return _on_mean_clock(fold, peers.promp_mean(_promp(fold), N_POINTS))


def promp_start(fold: Fold) -> Output:
    return _on_mean_clock(fold, peers.promp_mean(_promp(fold), N_POINTS, start=fold.start))


def promp_start_goal(fold: Fold) -> Output:
    return _on_mean_clock(fold, peers.promp_mean(_promp(fold), N_POINTS, start=fold.start, goal=fold.goal))


def default_k() -> int | str:
    """The shipped ``selector.k`` (``conf/selector/paper.yaml``): the default's row is that configuration's."""
    from omegaconf import OmegaConf

    return OmegaConf.load(REPO / "conf" / "selector" / "paper.yaml").k


def lfd_label(k: int | str) -> str:
    return f"lfd k={k}"


def methods(riemannian: bool = False) -> list[Method]:
    """The benchmark's rows, lfd's configurations first. Another row is one more :class:`Method` in this list
    (for example lfd's reproduction conditioned on the held-out start, ``uses="start"``)."""
    from tests.bench import quality_conditioned  # it imports this module back only when its rows run

    rows = [Method(lfd_label(k), "none", lfd_method({"k": k}), False) for k in (2, "auto", "all")]
    rows += quality_conditioned.rows(("all",))  # lfd k=all conditioned on the start, tpgmm start frame
    if riemannian:
        rows += [Method(f"lfd k={k} riemannian", "none", lfd_method({"k": k}, "riemannian"), False) for k in (2, "all")]
    rows += [
        Method("time-gmr", "none", time_gmr, True),
        Method("aligned-all-gmr", "none", aligned_all_gmr, True),
        Method("aligned-mean", "none", aligned_mean, True),
    ]
    missing = peers.available()
    if missing:
        print(f"DMP and ProMP rows skipped: {missing}")
    else:
        rows += [
            Method("dmp", "start", dmp, True),
            Method("promp mean", "none", promp_mean, True),
            Method("promp start", "start", promp_start, True),
            Method("promp start+goal", "start and goal", promp_start_goal, True),
        ]
    return rows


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
    step, turn = max_steps(out.pose)
    return {"warp": warp * 1e3, "phase": phase * 1e3, "angle": angle, "final": final * 1e3, "step": step * 1e3} | {
        "turn": turn if oriented else float("nan")
    }


# ---------------------------------------------------------------- the folds
def _fold(recs: list[Recording], h: int) -> tuple[Fold, np.ndarray, np.ndarray]:
    """Fold ``h`` of one task: the :class:`Fold`, the held-out poses (n, 7) and times (n,)."""
    train = [r for i, r in enumerate(recs) if i != h]
    held = prepare_poses([r.arms["left"].pose for r in recs], report=False)[h]
    poses = prepare_poses([r.arms["left"].pose for r in train], report=False)
    ends = []
    for pose in (held[0].copy(), held[-1].copy()):  # the held-out ends in the training poses' hemisphere
        if float(np.dot(pose[3:], np.mean([p[0, 3:] for p in poses], axis=0))) < 0:
            pose[3:] = -pose[3:]
        ends.append(pose)
    times = [r.arms["left"].t - r.arms["left"].t[0] for r in train]
    return Fold(train, poses, times, ends[0], ends[1]), held, recs[h].arms["left"].t


def run_set(name: str, quick: bool, rows: list[Method]) -> dict[str, Any]:
    """Every fold of every task of one set: {"folds": [...], "skipped": reason or None}."""
    found = tasks(name, quick)
    if not found:
        return {"folds": [], "skipped": f"no files in {DATA / name}"}
    if all(len(recs) < 3 for _, recs in found):
        return {"folds": [], "skipped": "one demonstration per task: leave-one-out needs at least 3"}
    folds = []
    default = lfd_label(default_k())
    for task, recs in found:
        oriented = bool(np.ptp(np.concatenate([r.arms["left"].pose[:, 3:] for r in recs]), axis=0).max() > 1e-9)
        held_out = range(len(recs)) if not quick else range(min(3, len(recs)))
        for h in held_out:
            fold, held, t_held = _fold(recs, h)
            outputs: dict[str, Output] = {}
            seconds: dict[str, float] = {}
            for method in rows:
                start = time.perf_counter()
                outputs[method.name] = method.run(fold)
                seconds[method.name] = time.perf_counter() - start
            row: dict[str, Any] = {
                "set": name,
                "task": task,
                "held_out": h,
                "n_train": len(fold.train),
                "oriented": oriented,
                "seconds": seconds,
                "metrics": {m: metrics(o, held, t_held, PAIR.dtw, oriented) for m, o in outputs.items()},
            }
            folds.append(row)
            print(f"  {name}/{task} fold {h}: {default} warp {row['metrics'][default]['warp']:.1f} mm", flush=True)
    return {"folds": folds, "skipped": None}


# ---------------------------------------------------------------- the table
def _aggregate(folds: list[dict[str, Any]], method: str, metric: str) -> float:
    """The median over the folds (the worst fold for :data:`WORST`), NaN where no fold has the figure."""
    values = [f["metrics"][method][metric] for f in folds if np.isfinite(f["metrics"][method][metric])]
    if not values:
        return float("nan")
    return max(values) if metric in WORST else statistics.median(values)


def summarise(results: dict[str, dict[str, Any]], rows: list[Method]) -> tuple[str, dict[str, Any]]:
    """The Markdown table and its JSON form: per set and metric, each method's median over the folds, and the
    default's ratio to the best baseline that uses no held-out information and to the best baseline of all."""
    names = [m.name for m in rows]
    default = lfd_label(default_k())
    blind = [m.name for m in rows if m.baseline and m.uses == "none"]
    every = [m.name for m in rows if m.baseline]
    lines = [
        "| set | folds | metric | "
        + " | ".join(f"{n} (default)" if n == default else n for n in names)
        + " | default / best baseline using none | default / best baseline | default <= best baseline using none |",
        "|---|---|---|" + "---|" * len(names) + "---|---|---|",
        "| | | uses | " + " | ".join(m.uses for m in rows) + " | | | |",
    ]
    table: dict[str, Any] = {
        "default": default,
        "uses": {m.name: m.uses for m in rows},
        "baseline": {m.name: m.baseline for m in rows},
    }
    for name, res in results.items():
        folds = res["folds"]
        if res["skipped"]:
            lines.append(f"| {name} | 0 | - | " + " | ".join("-" for _ in names) + f" | {res['skipped']} | - | - |")
            table[name] = {"skipped": res["skipped"]}
            continue
        table[name] = {}
        for metric in METRICS:
            values = {m: _aggregate(folds, m, metric) for m in names}
            if all(not np.isfinite(v) for v in values.values()):
                continue
            entry: dict[str, Any] = {"values": values}
            cells = " | ".join(f"{values[m]:.2f}" for m in names)
            unit = "deg" if metric in ("angle", "turn") else "mm"
            label = f"{metric} ({unit}, worst fold)" if metric in WORST else f"{metric} ({unit})"
            if metric in WORST:
                lines.append(f"| {name} | {len(folds)} | {label} | {cells} | - | - | - |")
            else:
                best_blind = min(blind, key=lambda b: values[b])
                best = min(every, key=lambda b: values[b])
                wins = sum(
                    f["metrics"][default][metric] <= min(f["metrics"][b][metric] for b in blind) + 1e-9 for f in folds
                )
                ratio_blind = values[default] / values[best_blind] if values[best_blind] > 0 else float("nan")
                ratio = values[default] / values[best] if values[best] > 0 else float("nan")
                entry.update(best_blind=best_blind, ratio_blind=ratio_blind, best=best, ratio=ratio, wins=wins)
                lines.append(
                    f"| {name} | {len(folds)} | {label} | {cells} | {ratio_blind:.2f} ({best_blind}) | "
                    f"{ratio:.2f} ({best}) | {wins}/{len(folds)} |"
                )
            table[name][metric] = entry
    return "\n".join(lines), table


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 tasks per set, 3 folds per task")
    ap.add_argument("--only", default="", help="comma-separated set names")
    ap.add_argument("--riemannian", action="store_true", help="also lfd k=2 and k=all with gmm=riemannian")
    ap.add_argument("--out", default="")
    ap.add_argument("--summary", default="", help="print the table again from a run's bench.json (no learning)")
    args = ap.parse_args(argv)
    if args.summary:
        saved = json.loads(Path(args.summary).read_text())
        rows = [
            Method(n, u, lambda fold: Output(np.zeros(0), np.zeros((0, 7))), not n.startswith("lfd"))
            for n, u in saved["table"]["uses"].items()
        ]
        print(summarise(saved["results"], rows)[0])
        return
    names = [n for n in SETS if not args.only or n in args.only.split(",")]
    rows = methods(args.riemannian)
    start = time.perf_counter()
    results = {}
    for name in names:
        if not (DATA / name).is_dir():
            print(f"{name}: skipped, {DATA / name} is absent")
            results[name] = {"folds": [], "skipped": f"{DATA / name} is absent"}
            continue
        results[name] = run_set(name, args.quick, rows)
    text, table = summarise(results, rows)
    header = (
        f"Leave-one-out on held-out demonstrations, medians over folds (step and turn: the worst fold); "
        f"CPU: {cpu()}; {time.perf_counter() - start:.0f} s in all.\n\n"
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
