"""Worker of the concurrency test: one process adding tasks to a shared library file.

Imported by name in spawned processes (the test puts this folder on sys.path).
"""

from __future__ import annotations

import numpy as np


def add_tasks(path: str, worker: int, n: int) -> list[tuple[str, int]]:
    from lfd.io.library import TaskLibrary
    from lfd.types import ArmModel, LearnedTrajectory, MixtureModel, ObjectObservation, Task

    rng = np.random.default_rng(worker)
    done = []
    with TaskLibrary(path) as lib:
        for i in range(n):
            traj = LearnedTrajectory(
                np.linspace(0, 1, 50), np.tile([0.5, 0, 1, 0, 0, 0, 1.0], (50, 1)), np.tile(np.eye(7), (50, 1, 1))
            )
            model = MixtureModel(np.ones(2) / 2, rng.normal(size=(2, 8)), np.tile(np.eye(8), (2, 1, 1)))
            obj = ObjectObservation("left_pick_1", [rng.uniform(), 0, 0, 0, 0, 0, 1], [0.05, 0.05, 0.05])
            for name in (f"worker-{worker}", "shared"):
                task = Task(name, (obj,), {"left": ArmModel(model, traj)}, (), provenance={"worker": worker, "i": i})
                done.append((name, lib.add(task)))
    return done
