"""Benchmark: simulated kinesthetic teaching (``source=sim``), side by side in one run.

Run from the repository root::

    python -m tests.bench.bench_sim            # 5 teachers; 250 vs 500 Hz physics; ur10 vs kuka
    python -m tests.bench.bench_sim --quick    # 2 teachers, default settings only

Each case builds a fresh DIRECT-mode world (URDF loading included in ``seconds``)
and records ``n_teachers`` whole tasks (both arms, 125 Hz). Figures are
wall-clock seconds of ``SimSource.load``; ``realtime_x`` is simulated seconds
per wall second; ``tasks_done`` counts recordings whose final box poses pass the
assembly checks (A on C, B next to C), ``mistakes`` the teachers who erred;
``time_vs_default`` is the ratio to the first acquire row of this run.
"""

from __future__ import annotations

import argparse
import time

from lfd_pybullet.source import SimSource


def _case(label: str, n_teachers: int, **params) -> dict:
    source = SimSource(n_teachers=n_teachers, seed=0, **params)
    start = time.perf_counter()
    recordings = source.load()
    seconds = time.perf_counter() - start
    samples = [len(r.arms["left"]) for r in recordings]
    simulated = sum(float(r.arms["left"].t[-1]) for r in recordings)
    done = sum(all(r.meta["checks"].values()) for r in recordings)
    return {
        "case": label,
        "n_teachers": n_teachers,
        "robot": recordings[0].meta["robot"],
        "physics_hz": source.rate_hz * source.physics_substeps,
        "seconds": round(seconds, 3),
        "seconds_per_teacher": round(seconds / n_teachers, 3),
        "simulated_s": round(simulated, 1),
        "realtime_x": round(simulated / seconds, 1),
        "samples_min": min(samples),
        "samples_max": max(samples),
        "tasks_done": done,
        "mistakes": sum(r.meta["mistake"] is not None for r in recordings),
    }


def _build_only() -> dict:
    from lfd_pybullet.world import World

    start = time.perf_counter()
    World().close()
    return {"case": "world build (2 x ur10, boxes)", "seconds": round(time.perf_counter() - start, 3)}


def run(quick: bool) -> list[dict]:
    """The benchmark rows (see the module docstring)."""
    n = 2 if quick else 5
    rows = [_build_only(), _case("acquire default (250 Hz physics)", n)]
    if not quick:
        rows.append(_case("acquire 500 Hz physics", n, physics_substeps=4))
        rows.append(_case("acquire kuka_iiwa", n, robot="kuka_iiwa"))
    base = rows[1]["seconds"]
    for row in rows[1:]:
        row["time_vs_default"] = round(row["seconds"] / base, 2)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 teachers, default settings only")
    rows = run(quick=parser.parse_args().quick)
    print(f"{rows[0]['case']}: {rows[0]['seconds']:.2f} s")
    print(
        f"{'case':34} {'robot':>9} {'phys Hz':>7} {'teachers':>8} {'seconds':>8} {'s/teacher':>9} "
        f"{'sim s':>6} {'x real':>6} {'samples':>11} {'done':>4} {'erred':>5} {'vs def':>6}"
    )
    for r in rows[1:]:
        print(
            f"{r['case']:34} {r['robot']:>9} {r['physics_hz']:7.0f} {r['n_teachers']:8d} {r['seconds']:8.2f} "
            f"{r['seconds_per_teacher']:9.2f} {r['simulated_s']:6.1f} {r['realtime_x']:6.1f} "
            f"{r['samples_min']:>5}-{r['samples_max']:<5} {r['tasks_done']:>4} {r['mistakes']:>5} "
            f"{r['time_vs_default']:6.2f}"
        )


if __name__ == "__main__":
    main()
