"""Benchmark: GMM fit per backend and GMR prediction, side by side in one run.

Run from the repository root::

    python -m tests.bench.bench_gmm            # full
    python -m tests.bench.bench_gmm --quick    # smaller, for a smoke run

Data: two aligned demonstrations stacked as [t, x, y, z, qx, qy, qz, qw], about
2000 x 8: the RoboTasks9 "pouring" demos when ../shared/data is present,
otherwise a synthetic pair of the same shape. Figures are wall-clock seconds,
best of ``repeats``; one process, so the backends share the same machine state.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import lfd
from lfd.maths.gmr import gmr
from tests.bench.measure import best_of

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "robottasks9" / "pouring.npy"


def demo_data(seed: int = 0, n: int = 1000) -> tuple[np.ndarray, str]:
    """(2n, 8) data like two aligned demonstrations, and where it came from."""
    if DATA.exists():
        from lfd.quaternion import make_continuous, to_hemisphere, wxyz_to_xyzw

        raw = np.load(DATA, allow_pickle=False)[:2]  # (2, 1000, 7): cm, scalar-first quaternions
        t = np.arange(raw.shape[1]) / 60.0
        quats = [make_continuous(wxyz_to_xyzw(d[:, 3:])) for d in raw]
        rows = [np.column_stack([t, d[:, :3] / 100.0, to_hemisphere(q, quats[0][0])]) for d, q in zip(raw, quats)]
        return np.vstack(rows), "robottasks9/pouring.npy, demos 0-1"
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 10.0, n)
    pos = np.column_stack([0.3 * np.sin(t / 3), 0.2 * np.cos(t / 2), 0.05 * t])
    angle = 0.3 * np.sin(t / 4)
    quat = np.column_stack([np.zeros(n), np.zeros(n), np.sin(angle / 2), np.cos(angle / 2)])
    rows = [np.column_stack([t, pos + 0.003 * rng.standard_normal(pos.shape), quat]) for _ in range(2)]
    return np.vstack(rows), "synthetic (no ../shared/data)"


def run(quick: bool = False) -> list[dict]:
    """Time every case; return one dict per case (``case``, ``backend``, ``K``/``m``, ``seconds``, ...)."""
    X, source = demo_data()
    repeats = 1 if quick else 3
    results: list[dict] = []
    for backend in ("numpy", "sklearn"):  # warm-up: the first sklearn fit pays for importing sklearn
        lfd.create("gmm", backend, n_components=2, max_iter=2).fit(X)
    for k in (3, 5) if quick else (3, 5, 8):
        for backend in ("numpy", "sklearn"):
            gmm = lfd.create("gmm", backend, n_components=k, random_state=0)
            seconds = best_of(lambda gmm=gmm: gmm.fit(X), repeats)
            row = {
                "case": "gmm.fit",
                "backend": backend,
                "K": k,
                "n": X.shape[0],
                "seconds": seconds,
                "n_iter": gmm.n_iter_,
                "log_likelihood": gmm.log_likelihood_,
                "data": source,
            }
            if backend == "sklearn":  # ratio to the numpy row of the same K, same run
                row["time_vs_numpy"] = round(seconds / results[-1]["seconds"], 2)
            results.append(row)
    model = lfd.create("gmm", "numpy", n_components=8).fit(X).model_
    for m in (1000, 10000) if quick else (1000, 100000):
        t = np.linspace(X[:, 0].min(), X[:, 0].max(), m)
        seconds = best_of(lambda t=t: gmr(model, t), repeats)
        results.append({"case": "gmr", "backend": "lfd.maths.gmr", "K": 8, "m": m, "seconds": seconds, "data": source})
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer cases, one repeat")
    results = run(quick=parser.parse_args().quick)
    print(f"data: {results[0]['data']}, n = {results[0]['n']} x 8")
    print(
        f"{'case':8} {'K':>3} {'numpy s':>9} {'iter':>5} {'sklearn s':>10} {'iter':>5} {'sk/np':>6}  "
        "mean loglik np | sk"
    )
    fits = [r for r in results if r["case"] == "gmm.fit"]
    for k in sorted({r["K"] for r in fits}):
        a, b = (next(r for r in fits if r["K"] == k and r["backend"] == be) for be in ("numpy", "sklearn"))
        print(
            f"{'gmm.fit':8} {k:>3} {a['seconds']:9.4f} {a['n_iter']:>5} {b['seconds']:10.4f} {b['n_iter']:>5} "
            f"{b['seconds'] / a['seconds']:6.2f}  {a['log_likelihood']:.3f} | {b['log_likelihood']:.3f}"
        )
    for r in (r for r in results if r["case"] == "gmr"):
        print(f"gmr      K=8 m={r['m']:>6}: {r['seconds']:.4f} s  ({r['seconds'] / r['m'] * 1e6:.2f} us per point)")


if __name__ == "__main__":
    main()
