"""A synthetic assembly task built in numpy, for the online tests and the benchmark.

The geometry is the simulated cell's (plugins/lfd_pybullet/layout.py): table top
at z = 0.75 m, boxes A (6 cm cube), B (8 x 8 x 6 cm), C (12 x 12 x 6 cm); the
tool tip touches a box's top face when it grasps (vacuum gripper). Each
recording has both arms on one clock: the left arm puts A on C during the
first half while the right arm waits at home, then the right arm puts B next
to C (2 cm gap, on C's -y side). Teachers differ by seeded noise on the
waypoints, the timing and the perceived objects.

The "learned" trajectory here is the mean of the selected recordings resampled
on a common time base: not GMR, but what GMR of well aligned demonstrations
approximates; good enough to test the high-level parts on their own.
"""

from __future__ import annotations

import numpy as np

from lfd.types import (
    Action,
    ArmModel,
    ArmResult,
    ArmStream,
    LearnedTrajectory,
    MixtureModel,
    ObjectObservation,
    Recording,
    Selection,
    Task,
)

TABLE_Z = 0.75
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool z pointing down
SIZES = {"A": (0.06, 0.06, 0.06), "B": (0.08, 0.08, 0.06), "C": (0.12, 0.12, 0.06)}
CENTRES = {"A": (0.65, 0.30), "B": (0.65, -0.30), "C": (0.75, 0.0)}
HOME = {"left": (0.40, 0.55, 1.15), "right": (0.40, -0.55, 1.15)}
HZ = 20.0
HALF_S = 10.0  # each arm's part of the recording


def box(name: str, xy=None, yaw_rad: float = 0.0) -> ObjectObservation:
    x, y = CENTRES[name] if xy is None else xy
    size = np.array(SIZES[name])
    q = np.array([0.0, 0.0, np.sin(yaw_rad / 2), np.cos(yaw_rad / 2)])
    return ObjectObservation(name, np.array([x, y, TABLE_Z + size[2] / 2, *q]), size)


#: Default plan: which box each arm moves and where ("on" C, "beside" C on its -y side, "front" of C at +x).
PLAN = {"left": (("A", "on"),), "right": (("B", "beside"),)}


def _waypoints(plan: tuple, objects: dict[str, ObjectObservation], home: np.ndarray) -> tuple[list, list]:
    """Tool-tip waypoints (time, xyz) of one arm's part and the (grasp, release) waypoint indices."""
    c = objects["C"]
    top = lambda o: o.pose[2] + o.size[2] / 2  # noqa: E731
    up = np.array([0.0, 0.0, 0.15])
    pts, events = [(0.0, home)], []
    step = (HALF_S - 1.5) / (6 * len(plan))
    for name, where in plan:
        pick = objects[name]
        if where == "on":
            goal = np.array([c.pose[0], c.pose[1], top(c) + pick.size[2]])
        elif where == "beside":  # 2 cm gap
            goal = np.array([c.pose[0], c.pose[1] - (c.size[1] / 2 + 0.02 + pick.size[1] / 2), top(pick)])
        else:
            goal = np.array([c.pose[0] + (c.size[0] / 2 + 0.02 + pick.size[0] / 2), c.pose[1], top(pick)])
        grasp = np.array([pick.pose[0], pick.pose[1], top(pick)])
        t = pts[-1][0]
        for k, xyz in enumerate((grasp + up, grasp, grasp + up, goal + up, goal, goal + up), start=1):
            pts.append((t + (k + 0.5 * (k > 1)) * step, xyz))
        events.append((len(pts) - 5, len(pts) - 2))
    pts.append((HALF_S, home))
    return pts, events


def recording(
    seed: int,
    name: str | None = None,
    objects: dict[str, ObjectObservation] | None = None,
    noise_m: float = 0.004,
    time_jitter: float = 0.05,
    skip_grasp: str | None = None,
    plan: dict | None = None,
    order: tuple[str, str] = ("left", "right"),
) -> Recording:
    """One demonstration of both arms with seeded teacher noise.

    ``skip_grasp="left"`` makes that arm's gripper never close (for the error tests);
    ``plan`` replaces :data:`PLAN` for some arms; ``order`` is which arm acts first.
    """
    rng = np.random.default_rng(seed)
    seen = objects or {n: box(n, np.array(CENTRES[n]) + rng.normal(0, 0.002, 2)) for n in SIZES}
    plans = {**PLAN, **(plan or {})}
    t = np.arange(0.0, 2 * HALF_S + 1e-9, 1.0 / HZ)
    arms = {}
    for arm in ("left", "right"):
        k = order.index(arm)
        pts, events = _waypoints(plans[arm], seen, np.array(HOME[arm]))
        scale = 1.0 + rng.uniform(-time_jitter, time_jitter)
        times = np.array([p[0] for p in pts]) * scale
        times[-1] = HALF_S
        xyz = np.array([p[1] for p in pts])
        xyz[1:-1] += rng.normal(0, noise_m, (len(pts) - 2, 3)) * np.array([1, 1, 0.25])
        local = t - k * HALF_S
        pos = np.stack([np.interp(local, times, xyz[:, d]) for d in range(3)], axis=1)
        grip = np.zeros(len(t), bool)
        for g, r in events:
            grip |= (local >= times[g] - 1e-9) & (local < times[r] - 1e-9)
        if skip_grasp == arm:
            grip[:] = False
        arms[arm] = ArmStream(t=t, pose=np.hstack([pos, np.tile(DOWN, (len(t), 1))]), gripper=grip)
    return Recording(
        arms=arms, objects=tuple(seen.values()), teacher=f"synthetic-{seed}", name=name or f"synthetic-{seed}"
    )


def learned(streams: list[ArmStream], n_points: int = 200) -> LearnedTrajectory:
    """The mean of the streams on a common time base of ``n_points`` samples."""
    t = np.linspace(streams[0].t[0], streams[0].t[-1], n_points)
    pose = np.mean([np.stack([np.interp(t, s.t, s.pose[:, d]) for d in range(7)], axis=1) for s in streams], axis=0)
    pose[:, 3:] /= np.linalg.norm(pose[:, 3:], axis=1, keepdims=True)
    cov = np.tile(np.eye(7) * 1e-6, (n_points, 1, 1))
    return LearnedTrajectory(t, pose, cov)


def arm_results(
    recordings: list[Recording], selected: tuple[int, int] = (0, 1), n_points: int = 200
) -> dict[str, ArmResult]:
    """Per arm an ArmResult that selected ``selected`` (indices in ``recordings``)."""
    out = {}
    n = len(recordings)
    for arm in ("left", "right"):
        ids = tuple(i for i, r in enumerate(recordings) if arm in r.arms)
        streams = [recordings[i].arms[arm] for i in selected]
        traj = learned(streams, n_points)
        p = len(traj.t)
        sel = Selection(
            distances=np.zeros((n, n, 7)),
            similarity=np.zeros(n),
            reference=ids.index(selected[0]),
            partners=tuple(ids.index(i) for i in selected[1:]),
            path=np.stack([np.arange(p)] * 2, 1),
            aligned=np.stack([traj.pose] * len(selected)),
            t=traj.t,
        )
        model = MixtureModel(np.ones(1), np.zeros((1, 8)), np.eye(8)[None])
        out[arm] = ArmResult(arm, ids, sel, model, traj, 0.0)
    return out


def task(seed: int = 0, name: str = "assembly", n_points: int = 200) -> Task:
    """The segmented synthetic task (uses the registered segmenter ``gripper``)."""
    import lfd
    from lfd.learning.task import assemble_task

    recs = [recording(seed * 10 + i) for i in range(3)]
    arms = arm_results(recs, (0, 1), n_points)
    seg = lfd.create("segmenter", "gripper").segment(recs, arms)
    return assemble_task(name, seg, arms, {"recordings": [r.name for r in recs]})


def scene(shift_m: float = 0.0, rotate_deg: float = 0.0, seed: int = 0) -> tuple[ObjectObservation, ...]:
    """The three boxes, each moved by ``shift_m`` in a seeded random direction and turned by ±``rotate_deg``."""
    rng = np.random.default_rng(seed)
    out = []
    for n in SIZES:
        angle = rng.uniform(0, 2 * np.pi)
        xy = np.array(CENTRES[n]) + shift_m * np.array([np.cos(angle), np.sin(angle)])
        out.append(box(n, xy, np.radians(rotate_deg) * rng.choice([-1.0, 1.0])))
    return tuple(out)


def simple_task(name: str, objects: list[ObjectObservation], n_points: int = 20) -> Task:
    """A small stored-task stand-in with the given objects (library and matching tests)."""
    t = np.linspace(0.0, 1.0, n_points)
    pose = np.tile([0.5, 0.0, 1.0, *DOWN], (n_points, 1))
    traj = LearnedTrajectory(t, pose, np.tile(np.eye(7) * 1e-4, (n_points, 1, 1)))
    model = MixtureModel(np.ones(1), np.zeros((1, 8)), np.eye(8)[None])
    actions = (Action("grasp", "left", objects[0].name, 5, 6), Action("release", "left", objects[-1].name, 10, 11))
    return Task(name, tuple(objects), {"left": ArmModel(model, traj)}, actions)
