"""The movement-primitive peers of ``bench_quality``: a DMP and a ProMP (movement_primitives 0.9.1).

Both learn from the training demonstrations of one fold, each resampled on ``PHASE_POINTS``
samples of its own normalised time (phase 0..1), and answer on ``N_POINTS`` samples of phase,
stretched to the training demonstrations' mean duration. Poses are 7-D vectors (x, y, z and the
quaternion's four components, in one hemisphere); the output's quaternions are normalised.

- ``dmp``: one DMP (``n_weights_per_dim=DMP_WEIGHTS``) imitating the training demonstrations'
  mean at equal phase, run from the held-out start to the training demonstrations' mean goal: it
  uses the held-out start.
- ``promp``: a ProMP (``n_weights_per_dim=PROMP_WEIGHTS``) whose weight distribution is the mean
  and covariance of the demonstrations' own weights (each by ridge regression on the ProMP's
  basis, as ``ProMP.weights`` does, per dimension; ``ProMP.imitate``'s EM took 2 min per fold on
  100 samples of 7 dimensions); its mean (no held-out information), conditioned on the held-out
  start (``condition_position`` at phase 0), and on the held-out start and goal (phase 0 and 1).

``available()`` says why these peers cannot run (movement_primitives absent) or ``""``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import quaternion as quat

PHASE_POINTS = 100
DMP_WEIGHTS = 50
PROMP_WEIGHTS = 30
#: ridge on the weights' regression, and the covariances added to the weights' and to a condition (m^2)
RIDGE = 1e-6
WEIGHT_JITTER = 1e-8
CONDITION_COV = 1e-8


def available() -> str:
    """``""`` when movement_primitives (and pytransform3d, which it imports) can be imported, else why not."""
    try:
        import movement_primitives.dmp
        import movement_primitives.promp  # noqa: F401
    except ImportError as exc:
        return (
            f"movement_primitives is not importable ({exc}); install the bench extra: "
            "pip install -e '.[bench]' (movement_primitives 0.9.1 and pytransform3d)"
        )
    return ""


def on_phase(poses: list[np.ndarray], n: int = PHASE_POINTS) -> np.ndarray:
    """Each demonstration (n_i, 7) resampled on ``n`` samples of its own normalised time: (N, n, 7).

    The samples are taken uniformly in sample index, i.e. in the demonstration's own time for
    uniformly sampled recordings.
    """
    u = np.linspace(0.0, 1.0, n)
    out = []
    for p in poses:
        s = np.linspace(0.0, 1.0, len(p))
        out.append(np.column_stack([np.interp(u, s, p[:, d]) for d in range(p.shape[1])]))
    return np.stack(out)


def _normalised(pose: np.ndarray) -> np.ndarray:
    out = np.array(pose, dtype=np.float64)
    out[:, 3:] = quat.normalize(out[:, 3:])
    return out


def dmp(demos: np.ndarray, start: np.ndarray, n_points: int) -> np.ndarray:
    """A DMP imitating the mean of ``demos`` (N, n, 7), run from ``start`` (7,) to their mean goal: (n_points, 7)."""
    from movement_primitives.dmp import DMP

    mean = demos.mean(axis=0)
    u = np.linspace(0.0, 1.0, len(mean))
    primitive = DMP(mean.shape[1], execution_time=1.0, dt=1.0 / (n_points - 1), n_weights_per_dim=DMP_WEIGHTS)
    primitive.imitate(u, mean)
    primitive.configure(start_y=np.asarray(start, float), goal_y=mean[-1])
    _, y = primitive.open_loop()
    return _normalised(y[:n_points])


def promp(demos: np.ndarray) -> Any:
    """The ProMP of ``demos`` (N, n, D): its weights' mean and covariance over the demonstrations."""
    from movement_primitives.promp import ProMP

    n_dims = demos.shape[2]
    primitive = ProMP(n_dims, n_weights_per_dim=PROMP_WEIGHTS)
    u = np.linspace(0.0, 1.0, demos.shape[1])
    basis = primitive._rbfs_1d_sequence(u)  # (W, n): the block of ProMP.weights' basis for one dimension
    gram = basis @ basis.T + RIDGE * np.eye(PROMP_WEIGHTS)
    weights = np.stack([np.linalg.solve(gram, basis @ y).T.ravel() for y in demos])  # (N, D * W), dimension-major
    cov = np.cov(weights.T) + WEIGHT_JITTER * np.eye(weights.shape[1])
    primitive.from_weight_distribution(weights.mean(axis=0), cov)
    return primitive


def promp_mean(primitive: Any, n_points: int, start: np.ndarray | None = None, goal: np.ndarray | None = None):
    """The ProMP's mean (n_points, 7), conditioned on ``start`` at phase 0 and on ``goal`` at phase 1 where given."""
    eye = CONDITION_COV * np.eye(primitive.n_dims)
    if start is not None:
        primitive = primitive.condition_position(np.asarray(start, float), eye, t=0.0, t_max=1.0)
    if goal is not None:
        primitive = primitive.condition_position(np.asarray(goal, float), eye, t=1.0, t_max=1.0)
    return _normalised(primitive.mean_trajectory(np.linspace(0.0, 1.0, n_points)))
